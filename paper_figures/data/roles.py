"""Roles: what a run stands for in a claim, figure or table, declared by the experiment file
(``roles = ["paper.pdqn"]`` in a ``[[runs]]`` entry, written beside the run's job folders as
``roles.json`` and read into the runs frame's ``roles``), so that nothing finds a run by its
label. Labels are display text and can be renamed freely. A run may have several roles (fig3's
HER-PDQN is the paper's HER-PDQN and the reference of its aggregate figure); a role belongs to
one run of an experiment per env.

A role is looked up among the runs of one experiment's view (:mod:`paper_figures.data.views`,
so an including experiment such as ``quick`` provides it through its ``fig3/...`` runs).
A store that lacks a role says which role and which experiment file provides it
(:meth:`Role.missing`).

Every role a shipped experiment file declares is listed in :data:`ROLES`, and every role of
:data:`ROLES` with an ``experiment`` is declared by that file
(``tests/paper_figures/test_roles.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd


@dataclass(frozen=True)
class Role:
    name: str
    """As written in the experiment file, e.g. ``"paper.pdqn"``."""
    experiment: str
    """The shipped experiment that declares it (``benchmark/experiments/<experiment>.toml``),
    or "" for a role any experiment may give one of its runs."""
    what: str
    """What the run is, in words."""

    def missing(self) -> str:
        """Why a claim, figure or table that needs this role has no data (a sentence)."""
        where = (
            f"experiment {self.experiment} (benchmark/experiments/{self.experiment}.toml) "
            "provides it"
            if self.experiment
            else "an experiment file gives it to one of its runs"
        )
        return f"a finished run with role '{self.name}' ({self.what}) needed: {where}"


PAPER_HER_PDQN = Role("paper.her_pdqn", "fig3", "HER-PDQN, m = 4 at sample time, 200 episodes")
PAPER_PDQN = Role("paper.pdqn", "fig3", "P-DQN without HER, 200 episodes")
PAPER_PDQN_1000 = Role("paper.pdqn_1000", "fig3", "P-DQN without HER, 1000 episodes")
STORE_M4 = Role(
    "readings.store_m4", "her_readings", "HER-PDQN, m = 4 at store time, a 50,000-row buffer"
)
ABLATIONS_DEFAULTS = Role(
    "ablations.defaults", "ablations", "HER-PDQN at its defaults, which the ablations change"
)
AGGREGATE_REFERENCE = Role(
    "aggregate.reference",
    "",
    "the algorithm whose probability of improvement over the others an aggregate figure shows",
)
PEER_HER_PDQN = Role("peer.her_pdqn", "", "HER-PDQN on a public HER-MPDQN task")
PEER_HER_MPDQN = Role("peer.her_mpdqn", "", "HER-MP-DQN on a public HER-MPDQN task")
PEER_MPDQN = Role("peer.mpdqn", "", "MP-DQN without HER on a public HER-MPDQN task")
PEER_PDQN = Role("peer.pdqn", "", "P-DQN without HER on a public HER-MPDQN task")
PEER_RANDOM = Role("peer.random", "", "the random policy on a public HER-MPDQN task")
PEER_ROLES = (PEER_HER_PDQN, PEER_HER_MPDQN, PEER_MPDQN, PEER_PDQN, PEER_RANDOM)
"""One per algorithm of the comparison with the public HER-MPDQN code: our runs (experiments
peer_moving and peer_catching) and its imported results (experiment peer_results) share them,
so the two are paired by role and env, never by label."""
PEER_HER_ROLES = (
    Role("peer_her.ours", "peer_her", "our HER-MP-DQN on the simple task (peer_moving's)"),
    Role("peer_her.terminal", "peer_her", "... with relabelled copies keeping the real flag"),
    Role("peer_her.final_goal", "peer_her", "... with future goals that skip the final state"),
    Role("peer_her.clamp", "peer_her", "... with critic targets clamped to [-100, 0]"),
    Role("peer_her.inverting", "peer_her", "... with inverting gradients instead of tanh"),
    Role("peer_her.crash", "peer_her", "... with critic targets bootstrapped through crashes"),
    Role("peer_her.all", "peer_her", "... with all five of the public code's choices"),
)
"""The runs of the experiment that locates a disagreement with the public code on its simple
task, one difference at a time (:mod:`paper_figures.verdicts.peer_differences`)."""
PEER_HER_PDQN_ROLES = (
    Role("peer_her.pdqn_ours", "peer_her", "our HER-PDQN on the simple task (peer_moving's)"),
    Role("peer_her.pdqn_crash", "peer_her", "... with critic targets bootstrapped through crashes"),
)
"""The same experiment's check on HER-PDQN of the difference that matters for HER-MP-DQN."""
PEER_HER_NO_HER_ROLES = (
    Role("peer_her.mpdqn_ours", "peer_her", "our MP-DQN on the simple task (peer_moving's)"),
    Role(
        "peer_her.mpdqn_crash", "peer_her", "... with critic targets bootstrapped through crashes"
    ),
)
"""... and on MP-DQN without HER, the public code's third algorithm on that task."""
STANDARD_PDQN = Role("standard.pdqn", "", "P-DQN on Platform or Goal")
STANDARD_MPDQN = Role("standard.mpdqn", "", "MP-DQN on Platform or Goal")
STANDARD_PADDPG = Role("standard.paddpg", "", "PA-DDPG on Platform or Goal")
STANDARD_HPPO = Role("standard.hppo", "", "H-PPO on Platform or Goal")
STANDARD_RANDOM = Role("standard.random", "", "the random policy on Platform or Goal")
STANDARD_ROLES = (STANDARD_PDQN, STANDARD_MPDQN, STANDARD_PADDPG, STANDARD_HPPO, STANDARD_RANDOM)
"""One per algorithm of the comparison with the published tables on Platform and Goal."""
STANDARD_START_ROLES = (
    Role("standard_start.pdqn", "", "P-DQN, MP-DQN's protocol, no start policy (standard_start)"),
    Role("standard_start.mpdqn", "", "MP-DQN, MP-DQN's protocol, no start policy (standard_start)"),
)
"""standard_mpdqn's P-DQN and MP-DQN without the parameter actor's start policy (the one
change of experiment standard_start), one run per env, beside the runs with it in the
published comparison."""
CODE_CHOICE_ROLES = (
    Role("code_choices.unclipped", "", "MP-DQN on Platform storing unclipped parameters"),
    Role("code_choices.terminal_limit", "", "MP-DQN on Platform, the time limit terminal"),
    Role("code_choices.ou_noise", "", "MP-DQN on Platform with OU parameter noise"),
    Role("code_choices.both", "", "MP-DQN on Platform, unclipped and the time limit terminal"),
)
"""standard_mpdqn's MP-DQN on Platform with one of MP-DQN's code choices each, then the first
two (experiment standard_mpdqn_code_choices), beside standard_mpdqn's run in the published
comparison."""
REFERENCE_MPDQN = Role("reference.mpdqn", "", "MP-DQN's own code on Goal or Platform, run here")
REFERENCE_PDQN = Role(
    "reference.pdqn", "", "MP-DQN's own code's P-DQN on Goal or Platform, run here"
)
REFERENCE_MPDQN_ON_OURS = Role(
    "reference.mpdqn_on_ours", "", "MP-DQN's own code on our Goal or Platform, run here"
)
REFERENCE_PDQN_ON_OURS = Role(
    "reference.pdqn_on_ours", "", "MP-DQN's own code's P-DQN on our port, run here"
)
REFERENCE_ROLES = (
    REFERENCE_MPDQN,
    REFERENCE_PDQN,
    REFERENCE_MPDQN_ON_OURS,
    REFERENCE_PDQN_ON_OURS,
)
"""The runs of MP-DQN's own code, beside ours of standard_mpdqn in the published comparison:
on gym-goal (``benchmark import mp-dqn``, experiment ``standard_mpdqn_code``) and on our port
(``benchmark import mp-dqn-on-ours``, experiment ``standard_mpdqn_code_on_ours``)."""
COMPARE_ROLES = (
    Role("compare.her_pdqn", "", "HER-PDQN (future:4) in the suite's comparison"),
    Role("compare.pdqn", "", "P-DQN without HER in the suite's comparison"),
    Role("compare.her_mpdqn", "", "HER-MP-DQN (future:4) in the suite's comparison"),
    Role("compare.mpdqn", "", "MP-DQN without HER in the suite's comparison"),
    Role("compare.her_dqn", "", "HER-DQN over discretised actions in the suite's comparison"),
    Role("compare.dqn", "", "DQN over discretised actions in the suite's comparison"),
    Role("compare.her_paddpg", "", "HER-PA-DDPG (future:4) in the suite's comparison"),
    Role("compare.paddpg", "", "PA-DDPG without HER in the suite's comparison"),
    Role("compare.hppo", "", "H-PPO in the suite's comparison"),
    Role("compare.random", "", "the random policy in the suite's comparison"),
)
"""One per row of the suite's comparison table (every algorithm x every current env,
:mod:`paper_figures.tables.comparison_table`), in its row order; the experiment of each env's
column provides them (``baselines``, ``baselines_v1``, ``standard_hyar``)."""
ROLES: tuple[Role, ...] = (
    PAPER_HER_PDQN,
    PAPER_PDQN,
    PAPER_PDQN_1000,
    STORE_M4,
    ABLATIONS_DEFAULTS,
    AGGREGATE_REFERENCE,
    *PEER_ROLES,
    *PEER_HER_ROLES,
    *PEER_HER_PDQN_ROLES,
    *PEER_HER_NO_HER_ROLES,
    *STANDARD_ROLES,
    *STANDARD_START_ROLES,
    *CODE_CHOICE_ROLES,
    *REFERENCE_ROLES,
    *COMPARE_ROLES,
)
"""Every role the claims, figures and tables look up."""


def has_role(roles: pd.Series, role: Role) -> pd.Series:
    """Which entries of a runs frame's ``roles`` column (space-separated names) hold ``role``."""
    return roles.map(lambda text: role.name in str(text).split())


def role_runs(runs: pd.DataFrame, role: Role) -> list[tuple[str, str]]:
    """``(env, label)`` of every run of a runs frame with ``role``, sorted."""
    rows = runs[has_role(runs["roles"], role)]
    return sorted({(str(e), str(lab)) for e, lab in zip(rows["env"], rows["label"], strict=True)})


def labels_with(runs: pd.DataFrame, role: Role, env: str | None = None) -> list[str]:
    """The labels of the runs with ``role`` (on ``env`` if given), sorted."""
    return sorted({lab for e, lab in role_runs(runs, role) if env is None or e == env})
