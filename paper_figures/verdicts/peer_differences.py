"""Which difference from the public HER + P-DQN code matters on its simple task: experiment
``peer_her`` trains our HER-MP-DQN on ``PAMDP/PeerMoving-v0`` with one of that code's choices
at a time (then all five), and each run is set beside ours (the same job as peer_moving's
HER-MP-DQN) and beside theirs (its committed HER-MP-DQN results), by the comparison's own
measure and rule (:mod:`paper_figures.verdicts.peer_comparison`): the final greedy success,
the difference of the per-seed means with its 95% bootstrap CI, agree when it covers 0. A
second group checks one of the choices on HER-PDQN, against peer_moving's HER-PDQN and their
HER-PDQN, a third on MP-DQN without HER (:data:`GROUPS`).

A difference *explains* the gap to theirs when its run agrees with theirs while ours does
not (:func:`finding`); peer.md's sections and the why section state it."""

from __future__ import annotations

from dataclasses import dataclass

from paper_figures.data.formatting import fmt_difference
from paper_figures.data.load import Results
from paper_figures.data.roles import (
    PEER_HER_MPDQN,
    PEER_HER_NO_HER_ROLES,
    PEER_HER_PDQN,
    PEER_HER_PDQN_ROLES,
    PEER_HER_ROLES,
    PEER_MPDQN,
    Role,
)
from paper_figures.verdicts.peer_comparison import (
    AGREE,
    TASKS,
    THEIRS,
    Side,
    difference,
    side,
    verdict_of,
)

EXPERIMENT = "peer_her"
TASK = TASKS[0]
"""The simple task (PAMDP/PeerMoving-v0), its final greedy success."""


@dataclass(frozen=True)
class DifferenceRow:
    role: Role
    """Its ``what`` says what the run changes from ours."""
    run: Side | str
    """The run's side, or why there is none."""
    versus_ours: tuple[float, float, float] | None
    """This run - ours: the difference of the per-seed means and its 95% CI."""
    versus_theirs: tuple[float, float, float] | None
    verdict: str
    """Against theirs, by the comparison's rule ("-" without both sides)."""


@dataclass(frozen=True)
class DifferenceGroup:
    algorithm: str
    theirs: Role
    """Their runs of this algorithm (experiment peer_results)."""
    roles: tuple[Role, ...]
    """Ours first (the copied peer_moving job), then each change from it."""


GROUPS = (
    DifferenceGroup("HER-MP-DQN", PEER_HER_MPDQN, PEER_HER_ROLES),
    DifferenceGroup("HER-PDQN", PEER_HER_PDQN, PEER_HER_PDQN_ROLES),
    DifferenceGroup("MP-DQN", PEER_MPDQN, PEER_HER_NO_HER_ROLES),
)
"""The sections of peer.md's last part: the full search on HER-MP-DQN (the public code's best
algorithm on this task), then its finding checked on HER-PDQN and on MP-DQN without HER."""


def difference_rows(results: Results, group: DifferenceGroup = GROUPS[0]) -> list[DifferenceRow]:
    """One row per run of ``group`` in ``peer_her``, in the file's order, a missing run named
    as such; [] when the store has none of the group's runs."""
    sides = {role: side(results, role, EXPERIMENT, TASK) for role in group.roles}
    if all(isinstance(s, str) for s in sides.values()):
        return []
    ours = sides[group.roles[0]]
    theirs = side(results, group.theirs, THEIRS, TASK)
    rows = []
    for role, run in sides.items():
        versus_theirs = difference(run, theirs)
        verdict = "-" if versus_theirs is None else verdict_of(versus_theirs[1], versus_theirs[2])
        versus_ours = None if role is group.roles[0] else difference(run, ours)
        rows.append(DifferenceRow(role, run, versus_ours, versus_theirs, verdict))
    return rows


@dataclass(frozen=True)
class Finding:
    """What one group's runs say about the gap between ours and theirs."""

    group: DifferenceGroup
    ours: DifferenceRow
    explains: tuple[DifferenceRow, ...]
    """The runs that agree with theirs while ours does not (none when ours agrees)."""
    nearest: DifferenceRow | None
    """Of the other runs compared with theirs, the one whose difference is nearest 0."""


def finding(rows: list[DifferenceRow], group: DifferenceGroup) -> Finding | None:
    """The finding of ``difference_rows(results, group)``; None without a verdict for ours."""
    if not rows or rows[0].verdict == "-":
        return None
    ours = rows[0]
    if ours.verdict == AGREE:
        return Finding(group, ours, (), None)  # no gap to explain
    others = [r for r in rows[1:] if r.versus_theirs is not None]
    explains = tuple(r for r in others if r.verdict == AGREE)
    nearest = min(others, key=lambda r: abs(r.versus_theirs[0]), default=None)  # type: ignore[index]
    return Finding(group, ours, explains, nearest)


def run_label(row: DifferenceRow) -> str:
    """The run's label, or its role's name when the run is missing."""
    return row.role.name if isinstance(row.run, str) else row.run.ref.label


def describe(f: Finding) -> str:
    """One sentence: ours against theirs, then which run explains the gap (or the nearest)."""
    ours = f"our {f.group.algorithm}: {f.ours.verdict} ({fmt_difference(f.ours.versus_theirs)})"
    if f.ours.verdict == AGREE:
        return f"{ours}, no gap to explain"
    if f.explains:
        runs = "; ".join(
            f"{run_label(r)} ({fmt_difference(r.versus_theirs)}; against ours "
            f"{fmt_difference(r.versus_ours)})"
            for r in f.explains
        )
        return f"{ours}; agreeing with theirs where ours does not: {runs}"
    if f.nearest is None:
        return f"{ours}; none of the runs with the public code's choices is finished"
    r = f.nearest
    return (
        f"{ours}; no run with one of the public code's choices agrees with theirs, the "
        f"nearest is {run_label(r)}: {r.verdict} ({fmt_difference(r.versus_theirs)}; against "
        f"ours {fmt_difference(r.versus_ours)})"
    )
