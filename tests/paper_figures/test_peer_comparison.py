"""The comparison with the public HER-MPDQN code on its tasks: the agreement rule at its
threshold, the training-success curve of our runs computed as that code logs its own, and
the table and figure from a store with its imported results and synthetic runs of ours."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from benchmark import outside
from paper_figures.data.load import load_results
from paper_figures.data.roles import PEER_HER_PDQN
from paper_figures.data.runs import role_run
from paper_figures.data.training_success import training_success
from paper_figures.figures import all_figures as figures
from paper_figures.tables.all_tables import write_tables
from paper_figures.verdicts.peer_comparison import (
    AGREE,
    HIGHER,
    LOWER,
    peer_rows,
    rule_agree,
    verdict_of,
)
from tests.helpers.synthetic_store import write_job

ROOT = Path(__file__).resolve().parents[2]
MOVING = "PAMDP/PeerMoving-v0"


def test_the_rule_at_its_threshold() -> None:
    assert rule_agree(0.0, 0.2) and rule_agree(-0.2, 0.0)  # a CI that touches 0 covers it
    assert rule_agree(-0.1, -1e-10) and rule_agree(1e-10, 0.1)  # within the one tolerance
    assert not rule_agree(-0.1, -2e-9) and not rule_agree(2e-9, 0.1)  # beyond it
    assert not rule_agree(0.001, 0.2) and not rule_agree(-0.2, -0.001)
    assert verdict_of(0.001, 0.2) == HIGHER and verdict_of(-0.2, -0.001) == LOWER
    assert verdict_of(-0.1, 0.1) == AGREE


def ours(root: Path, final: float, seeds=range(10)) -> None:
    """Our HER-PDQN on the simple task: success 1 from training episode 300 on (a return of
    -10, else -100), final greedy success ``final - 0.01 (seed - 4.5)``."""
    write_job(
        root, "peer_moving", MOVING, "HER-PDQN", list(seeds),
        success=lambda s, e: 0.0 if e < 2000 else round(final - 0.01 * (s - 4.5), 3),
        returns=lambda s, e: -10.0 if e >= 300 else -100.0,
        episodes=2000, eval_every=500, her=("future", 4, "store"), roles=["peer.her_pdqn"],
    )  # fmt: skip


@pytest.fixture(scope="module")
def theirs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("peer") / "results"
    outside.import_runs(ROOT / "data" / "outside" / "her_mpdqn.csv", root)
    return root


def test_our_training_success_is_computed_as_theirs_is_logged(tmp_path: Path) -> None:
    ours(tmp_path, 0.7, seeds=(0, 1))
    results = load_results(tmp_path)
    ref = role_run(results, PEER_HER_PDQN, "peer_moving", MOVING)
    assert ref is not None
    curve = training_success(results, ref, 10)
    seed0 = curve[curve["seed"] == 0].set_index("episode")["success"]
    # episodes 0-299 fail, 300 on succeed: the window ending at episode 300 is the last zero
    assert seed0.loc[300] == 0.0 and seed0.loc[310] == 1.0 and len(seed0) == 200


@pytest.mark.parametrize(("final", "verdict"), [(0.725, AGREE), (0.95, HIGHER), (0.4, LOWER)])
def test_table_rows_against_the_imported_results(
    tmp_path: Path, theirs: Path, final: float, verdict: str
) -> None:
    results_root = tmp_path / "store"
    shutil.copytree(theirs, results_root)
    ours(results_root, final)
    rows = {(r.task.name, r.name): r for r in peer_rows(load_results(results_root))}
    row = rows[("simple", "HER-PDQN")]
    assert not isinstance(row.theirs, str) and not isinstance(row.ours, str)
    assert row.theirs.values.size == 7 and row.ours.values.size == 10
    assert row.ours.mean == pytest.approx(final)
    assert row.verdict == verdict
    assert row.theirs.converged == 990.0 and row.ours.converged == 310.0
    assert isinstance(rows[("complex", "HER-PDQN")].ours, str)  # no run of ours there


def test_table_and_figure_are_written(tmp_path: Path, theirs: Path) -> None:
    shutil.copytree(theirs, tmp_path / "store")
    ours(tmp_path / "store", 0.725)
    results = load_results(tmp_path / "store")
    written = {p.name for p in write_tables(results)}
    assert {"peer.md", "peer.csv"} <= written
    md = (tmp_path / "store" / "tables" / "peer.md").read_text()
    assert "| simple | HER-PDQN | 7, 0.725," in md and "**agree**" in md
    claims = (tmp_path / "store" / "tables" / "claims.md").read_text()
    assert "HER-MPDQN's task, its results" in claims and "HER-MPDQN's task, our code" in claims
    why = (tmp_path / "store" / "tables" / "why.md").read_text()
    assert (
        "- Together, training return (paper): its results give 'not reproduced' too: the code "
        "does not change it." in why
    )  # ours converges at 300 > 100, theirs at 1591
    assert "our code against its results" not in why  # no peer_her run in this store
    log = figures.build_figures(results, tmp_path / "figs", verbose=False)
    made = {f["name"] for f in log.made}
    assert "peer_tasks" in made
