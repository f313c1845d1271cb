"""The experiment that locates a disagreement with the public HER-MPDQN code one difference at
a time (paper_figures/verdicts/peer_differences.py): each run of peer_her against ours and
against theirs by the comparison's rule, the section of peer.md and its CSV, and nothing of it
in a store without those runs."""

from __future__ import annotations

import shutil
from pathlib import Path

import pandas as pd
import pytest

from benchmark import experiments, outside
from paper_figures.data.load import load_results
from paper_figures.data.roles import (
    PEER_HER_NO_HER_ROLES,
    PEER_HER_PDQN_ROLES,
    PEER_HER_ROLES,
    Role,
)
from paper_figures.tables.peer_table import write_peer
from paper_figures.verdicts.peer_comparison import AGREE, LOWER
from paper_figures.verdicts.peer_differences import (
    GROUPS,
    DifferenceRow,
    describe,
    difference_rows,
    finding,
)
from tests.helpers.synthetic_store import write_job

ROOT = Path(__file__).resolve().parents[2]
MOVING = "PAMDP/PeerMoving-v0"


@pytest.fixture(scope="module")
def theirs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("peer_her") / "results"
    outside.import_runs(ROOT / "data" / "outside" / "her_mpdqn.csv", root)
    return root


def _run(root: Path, label: str, role: str, final: float, her=("future", 4, "store")) -> None:
    """A peer_her run: final greedy success ``final - 0.01 (seed - 4.5)`` after 2000."""
    write_job(
        root, "peer_her", MOVING, label, list(range(10)),
        success=lambda s, e: 0.0 if e < 2000 else round(final - 0.01 * (s - 4.5), 3),
        episodes=2000, eval_every=500, algo="mpdqn", her=her, roles=[role],
    )  # fmt: skip


def test_the_roles_are_the_experiment_files_runs_in_order() -> None:
    exp = experiments.load("peer_her")
    roles = [*PEER_HER_ROLES, *PEER_HER_PDQN_ROLES, *PEER_HER_NO_HER_ROLES]
    assert [list(r.roles) for r in exp.runs] == [[role.name] for role in roles]
    hashes = {j.label: j.hash for j in exp.jobs()}
    moving = {j.label: j.hash for j in experiments.load("peer_moving").jobs()}
    assert hashes["ours"] == moving["HER-MP-DQN"]  # copied from peer_moving, not retrained
    assert hashes["HER-PDQN"] == moving["HER-PDQN"]
    assert hashes["MP-DQN"] == moving["MP-DQN"]
    assert len(set(hashes.values())) == len(hashes)


def test_each_run_against_ours_and_theirs(tmp_path: Path, theirs: Path) -> None:
    root = tmp_path / "store"
    shutil.copytree(theirs, root)
    labels = [r.label for r in experiments.load("peer_her").runs][: len(PEER_HER_ROLES)]
    finals = dict(zip(labels, (0.60, 0.62, 0.60, 0.81, 0.58, 0.79, 0.80), strict=True))
    for label, role in zip(labels, PEER_HER_ROLES, strict=True):
        _run(root, label, role.name, finals[label])
    rows = {r.role.name: r for r in difference_rows(load_results(root))}
    assert list(rows) == [r.name for r in PEER_HER_ROLES]
    assert rows["peer_her.ours"].verdict == LOWER and rows["peer_her.ours"].versus_ours is None
    clamp = rows["peer_her.clamp"]
    assert clamp.verdict == AGREE  # 0.81 against their 0.810
    assert clamp.versus_ours is not None and clamp.versus_ours[1] > 0.15  # CI above 0
    assert rows["peer_her.inverting"].verdict == LOWER
    assert rows["peer_her.crash"].verdict == AGREE  # 0.79 against their 0.810
    assert rows["peer_her.final_goal"].versus_ours[0] == pytest.approx(0.0, abs=1e-12)
    out = write_peer(load_results(root), tmp_path / "tables")
    assert {p.name for p in out} == {"peer.md", "peer.csv", "peer_differences.csv"}
    md = (tmp_path / "tables" / "peer.md").read_text()
    section = md.split("## Which difference matters (HER-MP-DQN, simple task)")[1]
    assert "| TD clamp | ... with critic targets clamped to [-100, 0] |" in section
    assert section.count("**agree**") == 3  # the clamp, the crashes and all five
    csv = pd.read_csv(tmp_path / "tables" / "peer_differences.csv")
    assert list(csv["role"]) == [r.name for r in PEER_HER_ROLES]
    assert csv.set_index("label").loc["TD clamp", "verdict"] == AGREE
    assert "(HER-PDQN, simple task)" not in md  # none of its runs in this store
    assert (
        "Here, our HER-MP-DQN: disagree: ours lower (-0.210 [" in section
        and "agreeing with theirs where ours does not: TD clamp (" in section
        and "; bootstrapped crashes (" in section and "; all five (" in section
    )  # fmt: skip
    assert difference_rows(load_results(root), GROUPS[1]) == []


def test_the_her_pdqn_check_is_against_their_her_pdqn(tmp_path: Path, theirs: Path) -> None:
    """Their HER-PDQN's final greedy success is 0.717 (7 seeds): a run at 0.72 agrees, ours at
    0.08 does not; the HER-MP-DQN section, none of whose runs is in the store, is left out."""
    root = tmp_path / "store"
    shutil.copytree(theirs, root)
    n = len(PEER_HER_ROLES)
    labels = [r.label for r in experiments.load("peer_her").runs][n : n + 2]
    for label, role, final in zip(labels, PEER_HER_PDQN_ROLES, (0.08, 0.72), strict=True):
        _run(root, label, role.name, final)
    rows = {r.role.name: r for r in difference_rows(load_results(root), GROUPS[1])}
    assert list(rows) == [r.name for r in PEER_HER_PDQN_ROLES]
    assert rows["peer_her.pdqn_ours"].verdict == LOWER
    crash = rows["peer_her.pdqn_crash"]
    assert crash.verdict == AGREE and crash.versus_ours[0] == pytest.approx(0.64, abs=1e-9)
    assert difference_rows(load_results(root), GROUPS[0]) == []
    md = write_peer(load_results(root), tmp_path / "tables")[0].read_text()
    assert "## Which difference matters (HER-PDQN, simple task)" in md
    assert "(its HER-PDQN, 7 seeds)" in md and "(HER-MP-DQN, simple task)" not in md
    assert "agreeing with theirs where ours does not: HER-PDQN bootstrapped crashes (" in md


def test_the_mpdqn_check_is_against_their_mpdqn(tmp_path: Path, theirs: Path) -> None:
    """Their MP-DQN's final greedy success is 0.412 (7 seeds, 0.16-0.67): a run at 0.40
    agrees, ours at 0.02 does not; the section names their MP-DQN."""
    root = tmp_path / "store"
    shutil.copytree(theirs, root)
    n = len(PEER_HER_ROLES) + len(PEER_HER_PDQN_ROLES)
    labels = [r.label for r in experiments.load("peer_her").runs][n:]
    for label, role, final in zip(labels, PEER_HER_NO_HER_ROLES, (0.02, 0.40), strict=True):
        _run(root, label, role.name, final, her=None)
    rows = difference_rows(load_results(root), GROUPS[2])
    assert [r.role for r in rows] == list(PEER_HER_NO_HER_ROLES)
    assert [r.verdict for r in rows] == [LOWER, AGREE]
    md = write_peer(load_results(root), tmp_path / "tables")[0].read_text()
    section = md.split("## Which difference matters (MP-DQN, simple task)")[1]
    assert "(its MP-DQN, 7 seeds)" in section
    assert "agreeing with theirs where ours does not: MP-DQN bootstrapped crashes (" in section


def _ci(x: float | None) -> tuple[float, float, float] | None:
    return None if x is None else (x, x - 0.05, x + 0.05)


def _row(role: Role, verdict: str, theirs: float | None, ours: float | None = None):
    """A row whose difference to theirs is ``theirs`` (CI +-0.05), to ours ``ours``."""
    return DifferenceRow(role, "a run", _ci(ours), _ci(theirs), verdict)


def test_the_finding_names_the_runs_that_agree_where_ours_does_not() -> None:
    ours, *others = PEER_HER_ROLES
    group = GROUPS[0]
    assert finding([], group) is None
    assert finding([_row(ours, "-", None)], group) is None  # no verdict for ours
    agree = finding([_row(ours, AGREE, -0.02), _row(others[0], AGREE, 0.0, 0.02)], group)
    assert agree is not None and agree.explains == () and agree.nearest is None
    assert describe(agree) == "our HER-MP-DQN: agree (-0.020 [-0.070, 0.030]), no gap to explain"
    rows = [
        _row(ours, LOWER, -0.5),
        _row(others[0], LOWER, -0.3, 0.2),
        _row(others[1], AGREE, -0.04, 0.46),  # its CI covers 0
        _row(others[2], LOWER, -0.06, 0.44),  # its CI [-0.11, -0.01] does not
        _row(others[3], "-", None),  # not finished: no difference to theirs
    ]
    found = finding(rows, group)
    assert found is not None and found.explains == (rows[2],) and found.nearest is rows[2]
    assert describe(found).endswith(
        "where ours does not: peer_her.final_goal (-0.040 [-0.090, 0.010]; against ours "
        "+0.460 [0.410, 0.510])"
    )
    none = finding([rows[0], rows[1], rows[3]], group)
    assert none is not None and none.explains == () and none.nearest is rows[3]  # |-0.06| < |-0.3|
    assert "no run with one of the public code's choices agrees with theirs, the nearest is " \
        "peer_her.clamp: disagree: ours lower (-0.060" in describe(none)  # fmt: skip
    alone = finding([rows[0], rows[4]], group)
    assert alone is not None and alone.nearest is None
    assert describe(alone).endswith("none of the runs with the public code's choices is finished")


def test_no_section_without_the_experiments_runs(tmp_path: Path, theirs: Path) -> None:
    out = write_peer(load_results(theirs), tmp_path)
    assert {p.name for p in out} == {"peer.md", "peer.csv"}
    assert "Which difference matters" not in (tmp_path / "peer.md").read_text()
    assert difference_rows(load_results(theirs)) == []
