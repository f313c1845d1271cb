"""docs/adding_an_algorithm.md stays true: its example algorithm, saved outside the repository,
runs through the documented command."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "adding_an_algorithm.md"


def test_documented_outside_algorithm_runs_through_the_cli(tmp_path: Path) -> None:
    code = re.search(r"```python\n(.*?)```", DOC.read_text(), re.S)
    assert code is not None, "the worked example's code block is missing"
    package = tmp_path / "my_algos"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "huber_pdqn.py").write_text(code.group(1))
    env = {**os.environ, "PYTHONPATH": f"{tmp_path}{os.pathsep}{ROOT}"}
    command = [
        sys.executable,
        "-m",
        "benchmark",
        "train",
        "--env",
        "PAMDP/UAVNav-v0",
        "--algo",
        "my_algos.huber_pdqn:HuberPDQN",
        "--her",
        "future:4",
        "--seeds",
        "0-1",
        "--episodes",
        "2",
        "--updates",
        "3",
        "--eval-goals",
        "3",
        "--set",
        "huber_delta=2.0",
    ]
    done = subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "HuberPDQN" in done.stdout or "my_algos.huber_pdqn:HuberPDQN" in done.stdout
    assert "mean over 2 non-diverged seeds" in done.stdout

    bad = subprocess.run(
        [*command[:-1], "huber=2.0"], cwd=tmp_path, env=env, capture_output=True, text=True
    )
    assert bad.returncode == 2 and "huber_delta" in bad.stderr


def test_documented_comparison_experiment_runs_and_reaches_the_tables(tmp_path: Path) -> None:
    text = DOC.read_text()
    code = re.search(r"```python\n(.*?)```", text, re.S)
    toml = re.search(r"```toml\n(.*?)```", text, re.S)
    assert code is not None and toml is not None
    package = tmp_path / "my_algos"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "huber_pdqn.py").write_text(code.group(1))
    (tmp_path / "my_comparison.toml").write_text(toml.group(1))
    env = {**os.environ, "PYTHONPATH": f"{tmp_path}{os.pathsep}{ROOT}"}
    run = subprocess.run(
        [
            *(sys.executable, "-m", "benchmark", "run", "my_comparison.toml"),
            *("--results", "results", "--seeds", "1", "--episodes", "2", "--workers", "1"),
            "--no-progress",
        ],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr[-3000:]
    assert "ran 8" in run.stdout
    tables = subprocess.run(
        [sys.executable, "-m", "paper_figures", "tables", "--results", "results"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
    )
    assert tables.returncode == 0, tables.stderr[-3000:]
    summary = (tmp_path / "results" / "tables" / "summary.md").read_text()
    assert summary.count("HER-Huber-PDQN") == 4  # one row per env
