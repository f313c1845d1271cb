"""Our runs against published tables (data/published/hybrid_benchmarks.csv): every number
names its paper and table, the agreement rule holds at its thresholds, and the table names
what is missing instead of inventing a number."""

from __future__ import annotations

from pathlib import Path

import pytest

from paper_figures.data.load import load_results
from paper_figures.tables.all_tables import write_tables
from paper_figures.verdicts.published_comparison import (
    agrees,
    published_rows,
    read_published,
    unpublished_rows,
)
from tests.helpers.synthetic_store import write_job

PLATFORM = "PAMDP/Platform-v0"
GOAL = "PAMDP/Goal-v0"


def test_every_published_number_names_its_source() -> None:
    entries = read_published()
    assert entries and all(e.source and e.locator for e in entries)
    assert all(e.runs is None or e.runs >= 1 for e in entries)
    pdqn = next(e for e in entries if e.env == PLATFORM and e.algorithm == "P-DQN")
    assert (pdqn.mean, pdqn.std, pdqn.runs, pdqn.env_steps) == (0.93, 0.05, 5, 200_000)
    assert pdqn.source == "HyAR (Li et al., ICLR 2022), Table 2"


def test_numbers_published_without_their_spread_keep_the_cells_empty() -> None:
    """MP-DQN's numbers come without std, run count or a step budget: None, not zero."""
    mpdqn = [e for e in read_published() if e.source.startswith("MP-DQN")]
    assert {(e.env, e.mean) for e in mpdqn} == {(PLATFORM, 0.987), (GOAL, 0.789)}
    assert all(e.std is None and e.runs is None and e.env_steps is None for e in mpdqn)
    assert all(e.train_episodes == 20_000 for e in mpdqn)  # the run scripts' default


def test_the_rule_at_its_thresholds() -> None:
    # inside our CI (touching counts)
    assert agrees(0.93, 0.0, 0.80, 0.70, 0.93) and agrees(0.93, 0.0, 1.0, 0.93, 1.0)
    assert not agrees(0.93, 0.0, 0.80, 0.70, 0.929)  # the published mean above our CI
    assert not agrees(0.93, 0.0, 1.0, 0.931, 1.0)  # ... and below it
    # or within one published std of our mean (touching counts)
    assert agrees(0.93, 0.05, 0.88, 0.88, 0.88) and agrees(0.93, 0.05, 0.98, 0.98, 0.98)
    assert not agrees(0.93, 0.05, 0.879, 0.879, 0.879)  # ours one std and 0.001 below
    assert not agrees(0.93, 0.05, 0.981, 0.981, 0.981)  # ... and above
    # without a published std only the CI decides: the same miss by 0.001 disagrees
    assert agrees(0.93, None, 0.80, 0.70, 0.93) and not agrees(0.93, None, 0.929, 0.929, 0.929)


def ours(root: Path, value: float, steps: int = 10_000) -> None:
    """Our P-DQN on Platform, 20 episodes of ``steps`` env steps each for seed 0 and 10,000
    for the others (the synthetic train.csv's length is -return): 200,000 per seed by
    default, HyAR's budget."""
    write_job(
        root, "standard_hyar", PLATFORM, "P-DQN", list(range(5)),
        success=lambda s, e: 1.0 if e else 0.0,
        returns=lambda s, e: -float(steps if s == 0 else 10_000),
        episodes=20, eval_every=10, her=None, roles=["standard.pdqn"],
    )  # fmt: skip
    # the synthetic eval.csv's mean_return is -100 (1 - success): set the final one to value
    (job,) = (root / "runs" / "standard_hyar" / "Platform-v0" / "P-DQN").glob("*/eval.csv")
    lines = job.read_text().splitlines()
    header = lines[0].split(",")
    i = header.index("mean_return")
    out = [lines[0]]
    for line in lines[1:]:
        cells = line.split(",")
        if cells[2] == "20":
            cells[i] = repr(value)
        out.append(",".join(cells))
    job.write_text("\n".join(out) + "\n")


@pytest.mark.parametrize(
    ("value", "verdict"),
    [(0.88, "agrees"), (0.87, "disagrees: ours lower"), (0.99, "disagrees: ours higher")],
)
def test_table_rows(tmp_path: Path, value: float, verdict: str) -> None:
    ours(tmp_path, value)
    rows = published_rows(load_results(tmp_path))
    pdqn = next(r for r in rows if r.published.env == PLATFORM and r.published.algorithm == "P-DQN")
    assert pdqn.verdict == verdict
    hyar = next(r for r in rows if r.published.algorithm == "HyAR-TD3")
    assert hyar.ours == "not implemented here" and hyar.verdict == "-"
    written = {p.name for p in write_tables(load_results(tmp_path))}
    assert {"published.md", "published.csv"} <= written
    md = (tmp_path / "tables" / "published.md").read_text()
    assert "0.93 ± 0.05 (5; HyAR (Li et al., ICLR 2022), Table 2)" in md
    assert "MP-DQN's own results table" in md


def test_a_run_short_of_the_published_budget_gets_no_verdict(tmp_path: Path) -> None:
    """A shrunk run (199,980 env steps on one seed, 200,000 on the others, HyAR's budget) is
    not judged: its shortest seed decides."""
    ours(tmp_path, 0.93, steps=9_999)
    rows = published_rows(load_results(tmp_path))
    pdqn = next(r for r in rows if r.published.env == PLATFORM and r.published.algorithm == "P-DQN")
    assert pdqn.verdict == "-" and isinstance(pdqn.ours, str)
    assert "trained 199,980 env steps on its shortest seed, short of the published 200,000" in (
        pdqn.ours
    )


MPDQN_VERDICTS = [(0.789, "agrees"), (0.788, "disagrees: ours lower")]


@pytest.mark.parametrize(("final", "verdict"), MPDQN_VERDICTS)
def test_a_number_without_std_is_judged_by_our_ci_on_its_own_protocol(
    tmp_path: Path, final: float, verdict: str
) -> None:
    """MP-DQN's Goal number meets our MP-DQN run of standard_mpdqn: every seed at ``final``
    gives the CI [final, final], and no std widens it; a run of standard_hyar would not do."""
    write_job(
        tmp_path, "standard_mpdqn", GOAL, "MP-DQN", list(range(5)), algo="mpdqn",
        success=lambda s, e: final if e == 20_000 else 0.0, episodes=20_000, eval_every=10_000,
        her=None, roles=["standard.mpdqn"],
    )  # fmt: skip
    # the same role in the other protocol's experiment, at 0: not the one judged
    write_job(
        tmp_path, "standard_hyar", GOAL, "MP-DQN (Goal)", list(range(5)), algo="mpdqn",
        success=lambda s, e: 0.0, episodes=20_000, eval_every=10_000, her=None,
        roles=["standard.mpdqn"],
    )  # fmt: skip
    rows = published_rows(load_results(tmp_path))
    (row,) = [
        r for r in rows if r.published.source.startswith("MP-DQN") and r.published.env == GOAL
    ]
    assert row.verdict == verdict
    (platform,) = [r for r in rows if r.published.source.startswith("MP-DQN") and r is not row]
    assert platform.ours == "no run with role 'standard.mpdqn' on PAMDP/Platform-v0 in " + (
        "experiment standard_mpdqn"
    )
    write_tables(load_results(tmp_path))
    md = (tmp_path / "tables" / "published.md").read_text()
    assert "0.789 (runs not given; MP-DQN (Bester, James and Konidaris 2019), via Papers" in md
    csv_line = next(
        line
        for line in (tmp_path / "tables" / "published.csv").read_text().splitlines()
        if line.startswith("PAMDP/Goal-v0,MP-DQN,")
    )
    assert ",,0.789,," in csv_line  # runs and std empty, not 0


# ------------------------------------------------------------------ learning curves vs env steps
def test_each_evaluation_sits_at_the_env_steps_collected_before_it(tmp_path: Path) -> None:
    """Seed s's episodes last s + 1 steps (synthetic length = -return), so the evaluation
    after episode n is at n (s + 1) env steps; the curve holds between evaluations and is
    NaN past a seed's last one."""
    import numpy as np

    from paper_figures.data.roles import STANDARD_PDQN
    from paper_figures.data.runs import role_run
    from paper_figures.figures.published_figures import on_grid, seed_curves

    write_job(
        tmp_path, "standard_hyar", GOAL, "P-DQN (Goal)", [0, 2], her=None,
        roles=["standard.pdqn"], returns=lambda s, e: -(s + 1.0),
        success=lambda s, e: e / 20, episodes=20, eval_every=10,
    )  # fmt: skip
    ref = role_run(load_results(tmp_path), STANDARD_PDQN, "standard_hyar", GOAL)
    assert ref is not None
    curves = seed_curves(ref, "success_rate")
    assert [x.tolist() for x, _ in curves] == [[0.0, 10.0, 20.0], [0.0, 30.0, 60.0]]
    assert [y.tolist() for _, y in curves] == [[0.0, 0.5, 1.0]] * 2
    grid = np.array([0.0, 9.0, 10.0, 25.0, 60.0, 61.0])
    values = on_grid(curves, grid)
    assert np.array_equal(values[0], [0.0, 0.0, 0.5, np.nan, np.nan, np.nan], equal_nan=True)
    assert np.array_equal(values[1], [0.0, 0.0, 0.0, 0.0, 1.0, np.nan], equal_nan=True)


def test_the_published_curves_figure_is_drawn_per_protocol(tmp_path: Path) -> None:
    from paper_figures.figures import all_figures

    write_job(
        tmp_path, "standard_hyar", GOAL, "P-DQN (Goal)", [0, 1], her=None,
        roles=["standard.pdqn"], success=lambda s, e: e / 20,
    )  # fmt: skip
    log = all_figures.build_figures(load_results(tmp_path), tmp_path / "figs", verbose=False)
    made = {f["name"]: f["caption"] for f in log.made}
    assert "published_standard_hyar" in made and "published_standard_mpdqn" not in made
    assert "P-DQN (Goal) (2 seeds)" in made["published_standard_hyar"]
    assert (tmp_path / "figs" / "published_standard_hyar.png").is_file()


def test_our_runs_without_a_published_number_get_their_own_rows(tmp_path: Path) -> None:
    """P-DQN under MP-DQN's protocol (its paper's P-DQN row could not be read) and MP-DQN under
    HyAR's (not a HyAR baseline) are listed with our numbers and no verdict; a run that has
    a published number (P-DQN under HyAR's) is not listed again."""
    ours(tmp_path, 0.88)  # standard_hyar P-DQN on Platform: published, so not listed
    for experiment, label, role in (
        ("standard_mpdqn", "P-DQN", "standard.pdqn"),
        ("standard_hyar", "MP-DQN", "standard.mpdqn"),
    ):
        write_job(
            tmp_path, experiment, PLATFORM, label, [0, 1],
            success=lambda s, e: 1.0 if e else 0.0, returns=lambda s, e: -10_000.0,
            episodes=20_000 if experiment == "standard_mpdqn" else 20, eval_every=10_000,
            her=None, roles=[role],
        )  # fmt: skip
    rows = unpublished_rows(load_results(tmp_path))
    assert [(r.experiment, r.env, r.algorithm) for r in rows] == [
        ("standard_hyar", PLATFORM, "MP-DQN"),
        ("standard_mpdqn", PLATFORM, "P-DQN"),
    ]
    assert all(not isinstance(r.ours, str) and r.ours.values.size == 2 for r in rows)
    write_tables(load_results(tmp_path))
    md = (tmp_path / "tables" / "published.md").read_text()
    section = md.split("## Ours under a published protocol, with no published number")[1]
    assert "| `standard_mpdqn` | Platform-v0 | P-DQN | 2, " in section
    assert "| `standard_hyar` | Platform-v0 | MP-DQN | 2, " in section
    assert "| `standard_hyar` | Platform-v0 | P-DQN |" not in section
