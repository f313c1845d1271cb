"""Parts of the docs that mirror a file stay equal to it: docs/ci.md's table of the current
regression thresholds (rendered from benchmark/thresholds.toml by tools/thresholds_table.py)
and docs/experiments.md's schema block (exactly the keys the experiment loader accepts, and
a file the loader accepts as it stands) with its example error line. A failure says which
command brings the doc up to date."""

from __future__ import annotations

import doctest
import re
import tomllib
from pathlib import Path

import pytest

import tools.sections
from benchmark import experiments
from benchmark.config import ConfigError
from tools import thresholds_table
from tools.sections import replace, section

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENTS_DOC = ROOT / "docs" / "experiments.md"


def test_ci_thresholds_table_equals_the_thresholds_file() -> None:
    doc = section(thresholds_table.DOC.read_text(), thresholds_table.SECTION)
    assert doc == thresholds_table.render(), (
        "docs/ci.md's thresholds table differs from benchmark/thresholds.toml: run "
        "`.venv/bin/python -m tools.thresholds_table --write`"
    )


def test_thresholds_table_has_a_row_per_threshold(tmp_path: Path) -> None:
    path = tmp_path / "thresholds.toml"
    path.write_text(
        '[[threshold]]\nenv = "E"\nlabel = "A"\nmin_success = 0.5\nderivation = "x | y"\n'
        '[[threshold]]\nenv = "E"\nlabel = "B"\nmax_success = 0.125\nderivation = "z"\n'
    )
    rows = thresholds_table.render(path).splitlines()[2:]
    assert rows == ["| `E` | A | 0.5 | - | x \\| y |", "| `E` | B | - | 0.125 | z |"]


def test_sections_doctests_and_errors() -> None:
    assert doctest.testmod(tools.sections).failed == 0
    with pytest.raises(ValueError, match="expected one"):
        section("no markers", "t")
    with pytest.raises(ValueError, match="comes before"):
        replace("<!-- t:end -->\n<!-- t:start -->\n", "t", "x")


def _schema_block() -> str:
    after = EXPERIMENTS_DOC.read_text().split("\n## Schema\n", 1)[1]
    match = re.search(r"```toml\n(.*?)```", after, re.S)
    assert match, "docs/experiments.md: no ```toml block under '## Schema'"
    return match.group(1)


def test_experiments_schema_names_every_key_the_loader_accepts() -> None:
    schema = tomllib.loads(_schema_block())
    (run,) = schema["runs"]
    for where, shown, accepted in (
        ("top level", schema, experiments.TOP_KEYS),
        ("[loop]", schema["loop"], experiments.LOOP_KEYS),
        ("[[runs]]", run, experiments.RUN_KEYS),
    ):
        missing = sorted(set(accepted) - set(shown))
        unknown = sorted(set(shown) - set(accepted))
        assert not missing and not unknown, (
            f"docs/experiments.md's schema, {where}: add {missing}, drop {unknown} "
            "(benchmark/experiments.py accepts exactly these keys)"
        )


def test_experiments_schema_block_is_a_valid_experiment(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "schema.toml"
    path.write_text(_schema_block())
    (tmp_path / "myenvs").mkdir()  # the module the block's imports names
    (tmp_path / "myenvs" / "__init__.py").write_text("")
    monkeypatch.syspath_prepend(str(tmp_path))
    run = next(r for r in experiments.load(str(path)).runs if r.label == "HER-PDQN")
    assert run.env_imports == ("myenvs",)
    assert run.style == {"color": "#0072B2", "linestyle": "--"}
    assert (run.episodes, run.seeds_per_job, run.loop["eval_every"]) == (1000, 5, 20)
    assert run.env_options == {"crash_reward": -1.0}


def test_experiments_error_example_is_the_loader_message(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    lines = EXPERIMENTS_DOC.read_text().splitlines()
    (shown,) = [line for line in lines if line.startswith("error: bad.toml: ")]
    (tmp_path / "bad.toml").write_text('[[runs]]\nlabel = "x"\nalgo = "pdqn"\nlr = 0.1\n')
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError) as error:
        experiments.load("bad.toml")
    assert shown == f"error: {error.value}"


def _experiment_rows() -> dict[str, tuple[str, str]]:
    """docs/experiments.md's table of experiments: name -> (jobs cell, seed-episodes cell)."""
    rows = {}
    for line in EXPERIMENTS_DOC.read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 4 and re.fullmatch(r"`\w+`", cells[0]):
            rows[cells[0].strip("`")] = (cells[2], cells[3])
    return rows


def test_experiments_table_counts_are_the_loaders() -> None:
    """Each row's jobs and leading seed-episode number are what `benchmark list` prints for
    the experiment file (``commands._budget``), and every shipped experiment has a row."""
    from benchmark.commands import _budget

    rows = _experiment_rows()
    assert set(rows) == set(experiments.available())
    for name, (jobs, budget) in rows.items():
        loaded = experiments.load(name).jobs()
        assert int(jobs) == len(loaded), (name, jobs)
        leading = re.match(r"[\d ]+", budget)
        assert leading is not None, (name, budget)
        doc = int(leading.group().replace(" ", ""))
        listed = int(re.match(r"[\d,]+", _budget(loaded)).group().replace(",", ""))
        assert doc == listed, (
            f"docs/experiments.md, {name}: {doc:,} seed-episodes, list says {listed:,}"
        )
