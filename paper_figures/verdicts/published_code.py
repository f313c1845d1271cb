"""Ours against the published number's own code, run here: MP-DQN's scripts
(cycraig/MP-DQN, imported by ``benchmark import mp-dqn`` as experiment
``standard_mpdqn_code``) beside our runs of its protocol (``standard_mpdqn``).

Two questions per algorithm, each with its stated rule:

- does their code, run here, give the published number? The published rule
  (:data:`published_comparison.RULE`), their 10 seeds in place of ours;
- do ours and theirs agree? The rule of the peer comparison (:data:`peer_comparison.RULE`:
  the 95% bootstrap CI of ours - theirs, the difference of the per-seed means, covers 0).

Together they place a disagreement with the published number (:func:`finding`): their code
meets it and ours does not (the gap is ours), their code misses it as ours does (the number
is not what the code gives here), or something between. Both sides are measured as the
published rows of MP-DQN's protocol are (over 1000 greedy episodes: Goal's final success,
Platform's mean final return), on each env their code has runs of. Their code on our port
(:func:`env_rows`) splits ours - theirs on each env into the env change and the agent change.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from paper_figures.data import metrics
from paper_figures.data.load import Results
from paper_figures.data.roles import (
    REFERENCE_MPDQN,
    REFERENCE_MPDQN_ON_OURS,
    REFERENCE_PDQN,
    REFERENCE_PDQN_ON_OURS,
    STANDARD_MPDQN,
    STANDARD_PDQN,
    Role,
)
from paper_figures.data.runs import RunRef
from paper_figures.verdicts import peer_comparison
from paper_figures.verdicts.published_comparison import Ours, Published, no_run, protocol_pairs

PROTOCOL = "standard_mpdqn"
EXPERIMENT = "standard_mpdqn_code"
"""The experiment of the imported runs (``benchmark.outside.MP_DQN.experiment``)."""
SOURCE = "MP-DQN eec13eb"
ALGORITHMS: tuple[tuple[str, Role, Role], ...] = (
    ("MP-DQN", STANDARD_MPDQN, REFERENCE_MPDQN),
    ("P-DQN", STANDARD_PDQN, REFERENCE_PDQN),
)
"""``(algorithm, our role in PROTOCOL, their code's role in EXPERIMENT)``."""
ON_OURS = "standard_mpdqn_code_on_ours"
"""The experiment of their code's runs on our env (``benchmark.outside.MP_DQN_ON_OURS``)."""
ON_OURS_ROLES: dict[str, Role] = {
    "MP-DQN": REFERENCE_MPDQN_ON_OURS,
    "P-DQN": REFERENCE_PDQN_ON_OURS,
}


@dataclass(frozen=True)
class CodeRow:
    env: str
    algorithm: str
    published: Published | None
    """MP-DQN's number for this algorithm and env, None where its paper gives none here."""
    theirs: Ours | str
    """Their code's 10 seeds, measured as ours, or why there are none."""
    ours: Ours | str
    difference: tuple[float, float, float] | None
    """Ours - theirs: the difference of the per-seed means and its 95% CI."""
    theirs_vs_published: str
    ours_vs_published: str
    ours_vs_theirs: str


def finding(row: CodeRow) -> str:
    """What the row says about a gap to the published number, in words."""
    if row.difference is None:
        return "-"
    same = row.ours_vs_theirs == peer_comparison.AGREE
    if row.published is None:
        if same:
            return "ours agrees with their code; no published number"
        return f"ours and their code {row.ours_vs_theirs}; no published number"
    theirs_ok = row.theirs_vs_published == "agrees"
    ours_ok = row.ours_vs_published == "agrees"
    if theirs_ok and ours_ok:
        return "both agree with the published number"
    if theirs_ok and not same:
        return "their code gives the published number and ours does not: the gap is ours"
    if theirs_ok:
        return "their code agrees with the published number; ours agrees with their code"
    if same:
        return (
            "their code, run here, misses the published number too, and ours agrees with it: "
            "no gap between our implementation and theirs is shown"
        )
    return "their code, run here, misses the published number too, and ours differs from it"


def outside_of(ref: RunRef) -> dict[str, Any]:
    """The ``outside`` entry of an imported run's config: repository, commit, the env it ran
    on, the data file ({} for a run of ours)."""
    runs = metrics.run_rows(ref.view.runs, ref.env, ref.label)
    return dict(json.loads(runs["config"].iloc[0]).get("outside", {})) if len(runs) else {}


def refs(sides: Iterable[Ours | str]) -> list[RunRef]:
    """The runs of the sides that have one."""
    return [side.ref for side in sides if not isinstance(side, str)]


def sources_text(runs: Iterable[RunRef]) -> str:
    """Where imported runs come from, in words: each env repository and commit they ran on
    (or our port) and each data file, in order of appearance."""
    envs: list[str] = []
    data: list[str] = []
    for o in map(outside_of, runs):
        if not o:
            continue
        repo = o.get("env_repository")
        env = f"{repo} {o['env_commit'][:7]}" if repo else "our port"
        envs += [env] if env not in envs else []
        data += [f"`{o['data']}`"] if f"`{o['data']}`" not in data else []
    if not envs:
        return "(no imported run has a final evaluation)"
    return f"on {', '.join(envs)}; the data: {', '.join(data)}, each with its `.source.json`"


def launchers_text(runs: Iterable[RunRef]) -> str:
    """The launchers that ran imported runs on our port, in order of appearance."""
    found: list[str] = []
    for o in map(outside_of, runs):
        launcher = f"`{o['launcher']}`" if o.get("launcher") else ""
        found += [launcher] if launcher and launcher not in found else []
    return ", ".join(found) or "no launcher named"


def code_rows(results: Results) -> list[CodeRow]:
    """One row per env and algorithm that their code has a run of; [] without any. Their
    runs have no per-episode training rows; the importer refused any seed short of the
    script's 20,000 episodes, so their budget is not checked again here."""
    rows = []
    for pair in protocol_pairs(results, PROTOCOL, EXPERIMENT, ALGORITHMS, False):
        ours_verdict, theirs_verdict = pair.verdicts("theirs")
        d = pair.difference
        rows.append(
            CodeRow(
                pair.env,
                pair.algorithm,
                pair.published,
                pair.other,
                pair.base,
                d,
                theirs_verdict,
                ours_verdict,
                _verdict(d, "ours"),
            )
        )
    return rows


@dataclass(frozen=True)
class EnvRow:
    """One algorithm of their code on both envs, beside ours: the gap between ours and
    theirs split into two one-change steps. The env change: their code on our port against
    their code on the original env (gym-goal, gym-platform). The agent change: our code
    against theirs, both on our port."""

    env: str
    algorithm: str
    theirs: Ours | str
    """Their code on the original env."""
    on_ours: Ours | str
    """Their code on our port."""
    ours: Ours | str
    env_change: tuple[float, float, float] | None
    """Their code on our port - their code on the original env, and its 95% CI."""
    agent_change: tuple[float, float, float] | None
    """Ours - their code, both on our port, and its 95% CI."""

    @property
    def env_verdict(self) -> str:
        """The peer rule on the env change ("disagree: our port lower", ...)."""
        return _verdict(self.env_change, "our port")

    @property
    def agent_verdict(self) -> str:
        """The peer rule on the agent change ("disagree: ours lower", ...)."""
        return _verdict(self.agent_change, "ours")


def _verdict(d: tuple[float, float, float] | None, side: str) -> str:
    """The peer rule on a difference, its higher or lower side named ``side``."""
    if d is None:
        return "-"
    return peer_comparison.verdict_of(d[1], d[2]).replace("ours", side)


def env_finding(row: EnvRow) -> str:
    """Where the gap between ours and theirs lies, by the two one-change steps."""
    if row.env_change is None or row.agent_change is None:
        return "-"
    env_same = row.env_verdict == peer_comparison.AGREE
    agent_same = row.agent_verdict == peer_comparison.AGREE
    if env_same and agent_same:
        return "neither change alone moves the result beyond its CI"
    if agent_same:
        return (
            "their code does differently on our env, and ours agrees with it there: the gap is "
            "on the env side (our port or the adapter)"
        )
    if env_same:
        return (
            "their code does the same on both envs, and ours differs from it on ours: the gap "
            "is in the agent or the loop"
        )
    return "both changes move the result: the env and the agent or loop"


def env_rows(results: Results) -> list[EnvRow]:
    """One row per env and algorithm that their code has runs of on both the original env and
    our port; [] without any."""
    on_ours = [(a, ON_OURS_ROLES[a], theirs) for a, _, theirs in ALGORITHMS]
    env_pairs = protocol_pairs(results, PROTOCOL, EXPERIMENT, tuple(on_ours), False, ON_OURS)
    agent = [(a, ours, ON_OURS_ROLES[a]) for a, ours, _ in ALGORITHMS]
    agent_pairs = {
        (p.env, p.algorithm): p
        for p in protocol_pairs(results, PROTOCOL, ON_OURS, tuple(agent), False)
    }
    rows = []
    for p in env_pairs:
        if no_run(p.base):
            continue
        q = agent_pairs[(p.env, p.algorithm)]
        rows.append(EnvRow(p.env, p.algorithm, p.other, p.base, q.base, p.difference, q.difference))
    return rows
