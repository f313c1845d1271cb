"""The performance log and its tools: docs/performance.md's generated entries equal what
tools/perf/perf_log.py renders from the committed records; the renderer turns a
pytest-benchmark JSON file and rows of results/run_log.jsonl into dated entries (never a time
of day); ``make bench``'s summary still runs from tools/perf/; and the profiling scripts
import and parse their arguments."""

from __future__ import annotations

import importlib
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from tools.perf import perf_log
from tools.perf.summarise import summarise
from tools.sections import section

ROOT = Path(__file__).resolve().parents[2]
TIME_OF_DAY = re.compile(r"\b\d{2}:\d{2}\b")


def test_committed_log_equals_the_records() -> None:
    assert section(perf_log.DOC.read_text(), perf_log.SECTION) == perf_log.render(), (
        "docs/performance.md's generated entries differ from tools/perf/records/: run "
        "`.venv/bin/python -m tools.perf.perf_log --write`"
    )


def test_no_time_of_day_in_the_log() -> None:
    assert not TIME_OF_DAY.findall(perf_log.DOC.read_text())


def _bench_json(path: Path, stamp: str = "2026-12-20T13:45:07.123456") -> Path:
    """A minimal pytest-benchmark file: two env-step rows and a training episode at
    populations 1 and 10."""

    def bench(name: str, group: str, median: float, **extra: int) -> dict:
        return {
            "group": group,
            "name": name,
            "fullname": f"tests/benchmarks/test_x.py::{name}",
            "extra_info": extra,
            "stats": {"median": median, "iqr": median / 10, "rounds": 5},
        }

    data = {
        "datetime": stamp,
        "commit_info": {"id": "0123456789abcdef", "dirty": False},
        "machine_info": {
            "cpu": {"brand_raw": "Test CPU", "count": 2},
            "system": "Linux",
            "release": "6.1",
            "python_version": "3.11.7",
        },
        "benchmarks": [
            bench("test_single_env", "env-step", 1e-4, env_steps_per_call=1),
            bench("test_vector_1024", "env-step", 4e-4, env_steps_per_call=1024),
            bench("test_episode[1]", "train-episode HER-PDQN", 0.09, seeds=1),
            bench("test_episode[10]", "train-episode HER-PDQN", 0.28, seeds=10),
        ],
    }
    path.write_text(json.dumps(data))
    return path


def _run_log(path: Path) -> Path:
    rows = [
        {
            "command": "run",
            "experiments": "fig3+fig4",
            "started": "2026-12-18T07:49:56+00:00",
            "wall_s": 291.2,
            "workers": 2,
            "utilisation": 0.994,
            "seed_episodes_trained": 20000,
            "ran": 6,
            "copied": 1,
            "skipped": 0,
            "cpu_model": "Test CPU",
            "cpu_count": 2,
            "platform": "Linux-test",
            "git": {"commit": "aaaa111122223333", "dirty": False},
        },
        {
            "command": "rollouts",
            "experiments": "rollouts",
            "started": "2026-12-18T07:54:49+00:00",
            "wall_s": 5.1,
            "cpu_model": "Test CPU",
            "cpu_count": 2,
            "platform": "Linux-test",
            "git": {"commit": "aaaa111122223333", "dirty": False},
        },
        {
            "command": "run",
            "experiments": "ci",
            "started": "2026-12-19T10:00:00+00:00",
            "wall_s": 60.0,
            "workers": 2,
            "utilisation": 0.9,
            "seed_episodes_trained": 3000,
            "ran": 3,
            "copied": 0,
            "skipped": 0,
            "git": {"commit": "bbbb111122223333", "dirty": True},
        },
    ]
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))
    return path


def test_benchmark_entry(tmp_path: Path) -> None:
    records = tmp_path / "records"
    source = _bench_json(tmp_path / "latest.json")
    toml = perf_log.add(
        source, "make bench", True, "nothing else ran", ["make bench"], folder=records
    )
    assert toml.name == "2026-12-20-0123456-make-bench.toml"
    out = perf_log.render(records)
    assert "### 2026-12-20: make bench" in out
    assert "- commit: `0123456789ab`" in out
    assert "- machine: Test CPU, 2 CPUs, Linux 6.1, Python 3.11.7" in out
    assert "- idle: yes (nothing else ran)" in out
    assert "| `tests/benchmarks/test_x.py::test_single_env` | 100.0 µs | 10.0 µs | 5 |" in out
    assert "| `tests/benchmarks/test_x.py::test_episode[10]` | 280.00 ms | 28.00 ms | 5 |" in out
    # The tables make bench prints, from the same file: 1024 / 4e-4 against 1 / 1e-4 steps/s.
    assert "| 256.0x |" in out
    printed = summarise(source).splitlines()  # its first line names the file it read
    assert "\n".join(printed[2:]) in out
    assert not TIME_OF_DAY.findall(out)


def test_run_log_entry_keeps_the_rows_of_one_commit(tmp_path: Path) -> None:
    records = tmp_path / "records"
    log = _run_log(tmp_path / "run_log.jsonl")
    perf_log.add(
        log, "full run", False, "a job ran beside it", ["make x"], "A note.", ["aaaa"], records
    )
    (data,) = records.glob("*.jsonl")
    assert len(data.read_text().splitlines()) == 2
    out = perf_log.render(records)
    assert "### 2026-12-18: full run" in out
    assert "- idle: no (a job ran beside it)" in out
    assert (
        "| `python -m benchmark run fig3 fig4 --workers 2` | 4.9 min (291.2 s) | 2 | 99.4% " in out
    )
    assert "| `python -m benchmark rollouts` | 0.1 min (5.1 s) | 1 | - | - | - |" in out
    assert "| all rows (their sum) | 4.9 min (296.3 s) |" in out
    assert out.endswith("\n\nA note.")
    assert not TIME_OF_DAY.findall(out)
    with pytest.raises(ValueError, match="no rows of commit cccc or dddd"):
        perf_log.add(log, "none", True, "x", ["x"], commits=["cccc", "dddd"], folder=records)


def test_run_log_entry_keeps_the_rows_of_several_commits(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A run that spans commits of one training code is one entry of all their rows; the
    command line's repeated ``--commit`` reaches ``add`` as that list."""
    records = tmp_path / "records"
    log = _run_log(tmp_path / "run_log.jsonl")
    perf_log.add(log, "both", False, "x", ["make x"], commits=["aaaa", "bbbb"], folder=records)
    (data,) = records.glob("*.jsonl")
    assert len(data.read_text().splitlines()) == 3  # both aaaa rows and the bbbb one
    assert "`aaaa11112222`, `bbbb11112222` (dirty tree)" in perf_log.render(records)
    seen: list[tuple] = []
    monkeypatch.setattr(perf_log, "add", lambda *a: seen.append(a) or records / "x.toml")
    perf_log.main(
        ["add", str(log), "--title", "t", "--idle", "no", "--idle-source", "x", "--typed", "y",
         "--commit", "aaaa", "--commit", "bbbb"]
    )  # fmt: skip
    assert seen[0][-1] == ["aaaa", "bbbb"]


def test_entries_run_newest_first_and_dirty_trees_show(tmp_path: Path) -> None:
    records = tmp_path / "records"
    log = _run_log(tmp_path / "run_log.jsonl")
    perf_log.add(log, "older", True, "x", ["x"], commits=["aaaa"], folder=records)
    perf_log.add(log, "newer", True, "x", ["x"], commits=["bbbb"], folder=records)
    out = perf_log.render(records)
    assert out.index("### 2026-12-19: newer") < out.index("### 2026-12-18: older")
    assert "- commit: `bbbb11112222` (dirty tree)" in out


def test_bad_records_are_refused(tmp_path: Path) -> None:
    records = tmp_path / "records"
    toml = perf_log.add(_bench_json(tmp_path / "b.json"), "t", True, "x", ["x"], folder=records)
    with pytest.raises(ValueError, match="already exists"):
        perf_log.add(_bench_json(tmp_path / "b.json"), "t", True, "x", ["x"], folder=records)
    text = toml.read_text()
    toml.write_text(text + 'extra = "x"\n')
    with pytest.raises(ValueError, match="unknown key"):
        perf_log.load_record(toml)
    toml.write_text(text.replace("idle = true\n", ""))
    with pytest.raises(ValueError, match="missing key 'idle'"):
        perf_log.load_record(toml)
    toml.write_text(text.replace("idle = true", 'idle = "yes"'))
    with pytest.raises(ValueError, match="idle must be a bool"):
        perf_log.load_record(toml)


def test_make_bench_summary_runs_from_tools(tmp_path: Path) -> None:
    """``make bench``'s second step, as the Makefile calls it."""
    out = subprocess.run(
        [sys.executable, "tools/perf/summarise.py", str(_bench_json(tmp_path / "l.json"))],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert "Env throughput from" in out and "Training episode cost" in out


@pytest.mark.parametrize("name", ["paired", "step_floor", "kernels_alone", "profile_episode"])
def test_profiling_scripts_import_and_parse_arguments(
    name: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    module = importlib.import_module(f"tools.perf.{name}")
    monkeypatch.setattr(sys, "argv", [f"{name}.py", "--help"])
    with pytest.raises(SystemExit) as done:
        module.main()
    assert done.value.code == 0
    assert "usage:" in capsys.readouterr().out
