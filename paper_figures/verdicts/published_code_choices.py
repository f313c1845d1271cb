"""Which of MP-DQN's code choices explains a gap between our MP-DQN and MP-DQN's published
number under MP-DQN's protocol. Experiment ``standard_mpdqn_code_choices`` is
``standard_mpdqn``'s MP-DQN on Platform with one choice of MP-DQN's code at a time where ours
differs (``variants/mpdqn_code.py``; docs/experiments.md, "Which of MP-DQN's choices matters
on Platform"), then the first two together.

Each row sets ours (role ``standard.mpdqn`` of ``standard_mpdqn``) beside the run with one
choice (a ``code_choices.*`` role), both measured as the published rows of MP-DQN's protocol
on that env are (:func:`published_comparison.measured`), with the difference with the choice
- ours and its 95% bootstrap CI (each side resampled on its own), each side's verdict by the
published rule, and what the pair shows (:func:`one_change.change_finding`).
"""

from __future__ import annotations

from dataclasses import dataclass

from paper_figures.data.load import Results
from paper_figures.data.roles import CODE_CHOICE_ROLES, STANDARD_MPDQN, Role
from paper_figures.verdicts.one_change import change_finding
from paper_figures.verdicts.published_comparison import (
    Ours,
    Published,
    difference,
    protocol_pairs,
)

PROTOCOL = "standard_mpdqn"
EXPERIMENT = "standard_mpdqn_code_choices"
CHOICES: tuple[tuple[str, Role], ...] = tuple(
    zip(
        (
            "storing unclipped parameters",
            "the terminal time limit",
            "the OU parameter noise",
            "the first two together",
        ),
        CODE_CHOICE_ROLES,
        strict=True,
    )
)
"""``(the choice in words, the role of its run in EXPERIMENT)``, in the table's order."""


@dataclass(frozen=True)
class ChoiceRow:
    env: str
    algorithm: str
    choice: str
    published: Published | None
    ours: Ours | str
    with_choice: Ours | str
    difference: tuple[float, float, float] | None
    """With the choice - ours: the difference of the per-seed means, its 95% CI."""
    verdict_ours: str
    verdict_with: str

    def finding(self) -> str:
        return change_finding(
            self.choice,
            self.difference,
            self.published is not None,
            self.verdict_with,
            self.verdict_ours,
        )


def choice_rows(results: Results) -> list[ChoiceRow]:
    """One row per env and choice that ``standard_mpdqn_code_choices`` has a run of; []
    without any."""
    rows = []
    for choice, role in CHOICES:
        for pair in protocol_pairs(
            results, PROTOCOL, EXPERIMENT, (("MP-DQN", STANDARD_MPDQN, role),)
        ):
            verdict_ours, verdict_with = pair.verdicts("the run")
            rows.append(
                ChoiceRow(
                    pair.env,
                    pair.algorithm,
                    choice,
                    pair.published,
                    pair.base,
                    pair.other,
                    difference(pair.other, pair.base),
                    verdict_ours,
                    verdict_with,
                )
            )
    return rows
