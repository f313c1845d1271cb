"""What the parameter actor's start is worth under MP-DQN's protocol. Both MP-DQN's scripts
and HyAR's P-DQN start the parameter actor at a hand-made policy (a frozen passthrough layer;
docs/hyperparameters.md, "The parameter actor's start"). Experiment ``standard_start`` is
``standard_mpdqn``'s P-DQN and MP-DQN with that one change: no start policy
(``benchmark/experiments/standard_start.toml``).

Each row sets the run with the start (role ``standard.pdqn`` / ``standard.mpdqn`` of
``standard_mpdqn``) beside the run without it (``standard_start.*``), both measured as the
published rows of MP-DQN's protocol on that env are (:func:`published_comparison.measured`:
Platform's return, Goal's success, no verdict short of the budget), with the difference of
their per-seed means and its 95% bootstrap CI (each side resampled on its own). Where
MP-DQN's paper gives a number, each side gets its verdict by the published rule, and
:func:`finding` says what the pair shows about the start.
"""

from __future__ import annotations

from dataclasses import dataclass

from paper_figures.data.load import Results
from paper_figures.data.roles import STANDARD_MPDQN, STANDARD_PDQN, STANDARD_START_ROLES, Role
from paper_figures.verdicts.one_change import change_finding
from paper_figures.verdicts.published_comparison import Ours, Published, protocol_pairs

PROTOCOL = "standard_mpdqn"
EXPERIMENT = "standard_start"
ALGORITHMS: tuple[tuple[str, Role, Role], ...] = (
    ("P-DQN", STANDARD_PDQN, STANDARD_START_ROLES[0]),
    ("MP-DQN", STANDARD_MPDQN, STANDARD_START_ROLES[1]),
)
"""``(algorithm, role with the start in PROTOCOL, role without it in EXPERIMENT)``."""


@dataclass(frozen=True)
class StartRow:
    env: str
    algorithm: str
    published: Published | None
    """MP-DQN's number for this algorithm and env, None where its paper gives none here."""
    with_start: Ours | str
    without_start: Ours | str
    difference: tuple[float, float, float] | None
    """With - without: the difference of the per-seed means, its 95% CI; None without both."""
    verdict_with: str
    verdict_without: str


def finding(row: StartRow) -> str:
    """What the pair says about the start, in words (:func:`one_change.change_finding`)."""
    return change_finding(
        "the start",
        row.difference,
        row.published is not None,
        row.verdict_with,
        row.verdict_without,
    )


def start_rows(results: Results) -> list[StartRow]:
    """One row per env and algorithm that ``standard_start`` has a run of; [] without any."""
    rows = []
    for pair in protocol_pairs(results, PROTOCOL, EXPERIMENT, ALGORITHMS):
        with_verdict, without_verdict = pair.verdicts()
        rows.append(
            StartRow(
                pair.env,
                pair.algorithm,
                pair.published,
                pair.base,
                pair.other,
                pair.difference,
                with_verdict,
                without_verdict,
            )
        )
    return rows
