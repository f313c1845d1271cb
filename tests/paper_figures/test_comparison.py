"""The suite's comparison table (paper_figures/tables/comparison_table.py): every comparison
role x every current env, each cell from the experiment that trains that env, the published
value beside ours only where the same algorithm, env and protocol was published, and every
empty cell saying why."""

from __future__ import annotations

import shutil
from pathlib import Path

import pandas as pd
import pytest

from benchmark import experiments
from paper_figures.data.load import load_results
from paper_figures.data.roles import COMPARE_ROLES
from paper_figures.report.readme import _from_readme, summary_section
from paper_figures.tables.all_tables import write_tables
from paper_figures.tables.comparison_table import COLUMNS, comparison_cells
from tests.helpers.synthetic_store import write_job

UAV = "PAMDP/UAVNav-v0"
GOAL = "PAMDP/Goal-v0"


def _store(root: Path, short_by: int = 0) -> None:
    """HER-PDQN on UAVNav-v0 in baselines (200 episodes; seed s ends at 0.5 + 0.1 s), P-DQN on
    Goal in standard_hyar (20 episodes of 15,000 steps, 300,000 in all, seed 0's first
    ``short_by`` shorter; every seed at 0.70, HyAR's published P-DQN mean on Goal), and a
    P-DQN run on UAVNav-v0 in another experiment, which must not be read."""
    write_job(
        root, "baselines", UAV, "HER-PDQN renamed", [0, 1], roles=["compare.her_pdqn"],
        success=lambda s, e: 0.5 + 0.1 * s if e == 200 else 0.0, episodes=200, eval_every=100,
    )  # fmt: skip
    write_job(
        root, "standard_hyar", GOAL, "P-DQN (Goal)", [0, 1, 2], her=None,
        roles=["standard.pdqn", "compare.pdqn"], success=lambda s, e: 0.70 if e == 20 else 0.0,
        returns=lambda s, e: -15_000.0 + (short_by if (s, e) == (0, 0) else 0),
    )  # fmt: skip
    write_job(
        root, "sweep", UAV, "P-DQN", [0, 1], her=None, roles=["compare.pdqn"],
        success=lambda s, e: 1.0,
    )  # fmt: skip


def _cell(rows: list, role: str, env: str):
    (row,) = [r for r in rows if r[0].role.name == role]
    (cell,) = [c for c in row if c.column.env == env]
    return cell


def test_cells_come_from_the_column_experiment_with_published_values_beside(
    tmp_path: Path,
) -> None:
    _store(tmp_path)
    rows = comparison_cells(load_results(tmp_path))
    assert [r[0].role for r in rows] == list(COMPARE_ROLES)
    assert all(len(r) == len(COLUMNS) for r in rows)
    her = _cell(rows, "compare.her_pdqn", UAV)
    assert her.values.tolist() == pytest.approx([0.5, 0.6]) and her.published is None
    pdqn_goal = _cell(rows, "compare.pdqn", GOAL)
    assert pdqn_goal.values.tolist() == pytest.approx([0.7, 0.7, 0.7])
    assert pdqn_goal.published is not None
    assert (pdqn_goal.published.mean, pdqn_goal.published.std) == (0.70, 0.07)
    assert pdqn_goal.published.source.startswith("HyAR")
    # the sweep's P-DQN on UAVNav-v0 is not baselines' run
    pdqn_uav = _cell(rows, "compare.pdqn", UAV)
    assert pdqn_uav.values is None
    assert pdqn_uav.missing == "no run: experiment baselines provides it"
    # HER on a plain env is not a missing run
    assert _cell(rows, "compare.her_pdqn", GOAL).missing.startswith("HER does not apply")
    assert _cell(rows, "compare.dqn", GOAL).missing.startswith("not run: not in the published")
    # MP-DQN's own number is of MP-DQN's protocol (standard_mpdqn), not of standard_hyar's
    assert _cell(rows, "compare.mpdqn", GOAL).published is None


def test_the_table_and_the_readme_summary(tmp_path: Path) -> None:
    _store(tmp_path)
    written = {p.name for p in write_tables(load_results(tmp_path))}
    assert {"comparison.md", "comparison.csv"} <= written
    md = (tmp_path / "tables" / "comparison.md").read_text()
    her_row = next(line for line in md.splitlines() if line.startswith("| HER-PDQN |"))
    cells = [c.strip() for c in her_row.strip("|").split("|")]
    assert cells[1] == "0.55 ± 0.05"  # UAVNav-v0
    assert cells[5:] == ["n/a", "n/a"]  # Platform, Goal
    pdqn_row = next(line for line in md.splitlines() if line.startswith("| P-DQN |"))
    assert pdqn_row.rstrip().endswith("| 0.70 ± 0.00 (published 0.70 ± 0.07) |")
    assert "`baselines_v1`" in md and "`standard_hyar`" in md  # what provides the gaps
    assert "non-diverged seeds (per cell in comparison.csv)" in md  # 2 and 3 seeds here
    dqn_row = next(line for line in md.splitlines() if line.startswith("| DQN (discretised) |"))
    assert [c.strip() for c in dqn_row.strip("|").split("|")][1:] == ["-"] * 4 + ["n/a"] * 2
    summary = summary_section(tmp_path)
    assert summary.startswith("| algorithm |")  # the comparison leads the summary
    link = "As a file: [results/tables/comparison.md](results/tables/comparison.md)."
    assert f"{link} Every run, experiment by experiment:" in summary
    # the table's link to the verdicts holds from results/tables/ and, in the README, from the
    # root; the file it names is written
    assert "the verdicts are in [published.md](published.md)." in md
    assert "the verdicts are in [published.md](results/tables/published.md)." in summary
    assert (tmp_path / "tables" / "published.md").is_file()


def test_no_link_to_verdicts_when_no_published_cell_has_our_number(tmp_path: Path) -> None:
    _store(tmp_path)
    shutil.rmtree(tmp_path / "runs" / "standard_hyar")
    write_tables(load_results(tmp_path))
    md = (tmp_path / "tables" / "comparison.md").read_text()
    assert "Published: HyAR" in md and "at the same protocol." in md
    assert "published.md" not in md


def test_readme_links_are_rewritten_from_the_tables_folder() -> None:
    text = (
        "[a](published.md) [b](../../docs/x.md) [c](../../paper_figures/output/f.png) "
        "[d](https://example.org/p.md) [e](#anchor) [f](/abs.md)"
    )
    assert _from_readme(text) == (
        "[a](results/tables/published.md) [b](docs/x.md) [c](paper_figures/output/f.png) "
        "[d](https://example.org/p.md) [e](#anchor) [f](/abs.md)"
    )


def test_a_run_short_of_the_budget_is_marked_and_not_set_beside_the_published(
    tmp_path: Path,
) -> None:
    """One env step short of Goal's 300,000 on one seed (the others at the budget) is short;
    the budget itself is not."""
    _store(tmp_path, short_by=1)
    cell = _cell(comparison_cells(load_results(tmp_path)), "compare.pdqn", GOAL)
    assert cell.short == "299,999 env steps of 300,000" and cell.values is not None
    write_tables(load_results(tmp_path))
    md = (tmp_path / "tables" / "comparison.md").read_text()
    pdqn_row = next(line for line in md.splitlines() if line.startswith("| P-DQN |"))
    assert pdqn_row.rstrip().endswith("| 0.70 ± 0.00 (short: 299,999 env steps of 300,000) |")
    assert "short: the run trained less than the column's budget" in md
    csv = pd.read_csv(tmp_path / "tables" / "comparison.csv").set_index(["role", "env"])
    assert csv.loc[("compare.pdqn", GOAL), "short"] == "299,999 env steps of 300,000"
    full = tmp_path / "full"
    _store(full)
    assert _cell(comparison_cells(load_results(full)), "compare.pdqn", GOAL).short == ""
    write_tables(load_results(full))
    assert "short" not in (full / "tables" / "comparison.md").read_text()


def test_no_table_without_a_comparison_role(tmp_path: Path) -> None:
    write_job(tmp_path, "fig3", UAV, "HER-PDQN", [0, 1], success=lambda s, e: 1.0)
    written = {p.name for p in write_tables(load_results(tmp_path))}
    assert "comparison.md" not in written


def test_every_column_experiment_gives_every_role_it_can() -> None:
    """The shipped files behind the columns declare each comparison role on each column env
    (the HER roles only on goal envs, and none a column leaves out of its published protocol),
    so no cell stays empty for want of a run."""
    for column in COLUMNS:
        exp = experiments.load(column.experiment)
        roles = {r for run in exp.runs if column.env in run.envs for r in run.roles}
        expected = {
            r.name
            for r in COMPARE_ROLES
            if (column.goal_env or not r.name.startswith("compare.her_"))
            and r.name not in column.outside_protocol
        }
        assert expected <= roles, (column.env, sorted(expected - roles))
