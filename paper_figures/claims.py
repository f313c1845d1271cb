"""The paper's claims, each checked by a stated rule: ``<results>/tables/claims.{md,csv}``.

Claims 1 and 1b (P-DQN fails, also after 1000 episodes) and 2 (HER-PDQN converges) read
experiment fig3, claim 3 (m = 2 worst, m = 4, 8, 32 alike) experiment fig4 with m taken from
config.json (``algo_config.her.m``), claim 4 (one turn, then straight) trajectories/fig5.json
with the turn phases of :mod:`paper_figures.geometry`. A claim without its data gets the
verdict "no data"; a claim read from an including experiment (e.g. ``quick``) says so.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from paper_figures import metrics, stats
from paper_figures.formatting import csv_text, fmt, fmt_episode, markdown_table, write_text
from paper_figures.geometry import (
    TURN_DEG,
    actions,
    heading_change,
    phase_span,
    turn_phases,
    turning,
)
from paper_figures.load import Results
from paper_figures.metrics import RunStats
from paper_figures.views import View, select

REPRODUCED = "reproduced"
NOT_REPRODUCED = "not reproduced"
NO_DATA = "no data"

CLAIMS_COLUMNS = ["id", "claim", "paper", "rule", "measured", "verdict"]

FAIL_MAX = 0.2
FAIL_MARGIN = 0.5
LONG_RETURN_MAX = -90.0
CONVERGE_FRACTION = 0.9
CONVERGE_EPISODES = 100
CONVERGE_MIN_FINAL = 0.5
EQUAL_SPREAD = 0.1
TURN_START_MAX_T = 5
CORRECTIONS_MAX = 1
CORRECTION_MAX_LEN = 2

RULE_1 = (
    f"reproduced if P-DQN's final mean success (fig3, 200 episodes) < {FAIL_MAX} and < "
    f"HER-PDQN's final mean success - {FAIL_MARGIN}"
)
RULE_1B = (
    f"reproduced if P-DQN 1000's final mean success < {FAIL_MAX} and its final training "
    f"return (mean over seeds of the last 10 episodes) <= {LONG_RETURN_MAX:g}"
)
RULE_2 = (
    f"reproduced if HER-PDQN's final mean success >= {CONVERGE_MIN_FINAL} and the first "
    f"evaluation at which the mean success over seeds >= {CONVERGE_FRACTION} x its final mean "
    f"is at <= {CONVERGE_EPISODES} training episodes"
)
RULE_3 = (
    "reproduced if m=2's final mean success is strictly the lowest of m = 2, 4, 8, 32 and "
    f"either the spread (max - min) of the m = 4, 8, 32 final means is <= {EQUAL_SPREAD} or "
    "their 95% bootstrap CIs of the mean (2000 resamples, default_rng(0)) overlap pairwise"
)
RULE_4 = (
    "from trajectories/fig5.json, a turn phase being a maximal run of steps that change the "
    f"heading by more than {TURN_DEG:g} deg: reproduced if the episode reaches the goal, the "
    f"first turn phase starts at t <= {TURN_START_MAX_T}, and after it at most "
    f"{CORRECTIONS_MAX} further turn phase (a correction) of at most {CORRECTION_MAX_LEN} "
    "steps occurs; every other step holds the heading"
)


@dataclass(frozen=True)
class Claim:
    id: str
    claim: str
    paper: str
    rule: str
    measured: str
    verdict: str

    def row(self) -> list[str]:
        return [self.id, self.claim, self.paper, self.rule, self.measured, self.verdict]


def _verdict(ok: bool) -> str:
    return REPRODUCED if ok else NOT_REPRODUCED


def _source(view: View) -> str:
    return f" [from {view.note}]" if view.note else ""


def _stats_of(view: View | None, display: str, refs: Any) -> RunStats | None:
    if view is None:
        return None
    found = metrics.find_run(view, display)
    if found is None:
        return None
    s = metrics.run_stats(view, *found, refs)
    return s if s.seeds > s.diverged else None


def _ran(s: RunStats) -> str:
    extra = f", {s.diverged} diverged" if s.diverged else ""
    return f"{s.seeds - s.diverged} seeds{extra}, {s.episodes} episodes"


def claim_pdqn_fails(results: Results) -> list[Claim]:
    view = select(results, "fig3")
    her = _stats_of(view, "HER-PDQN", results.references)
    pdqn = _stats_of(view, "P-DQN", results.references)
    long = _stats_of(view, "P-DQN 1000", results.references)
    text1 = "P-DQN without HER fails on the sparse-reward task (HER-PDQN learns it)"
    paper1 = "Sec. III.B, Fig. 3: 'the original P-DQN performs poorly'"
    if her is None or pdqn is None:
        c1 = Claim("1", text1, paper1, RULE_1, "fig3 HER-PDQN and P-DQN runs needed", NO_DATA)
    else:
        ok = pdqn.final_mean < FAIL_MAX and pdqn.final_mean < her.final_mean - FAIL_MARGIN
        measured = (
            f"P-DQN {fmt(pdqn.final_mean, 3)} ({_ran(pdqn)}); HER-PDQN {fmt(her.final_mean, 3)} "
            f"({_ran(her)})"
        )
        if long is not None:
            measured += f"; P-DQN 1000: {fmt(long.final_mean, 3)} after {long.episodes} episodes"
        c1 = Claim("1", text1, paper1, RULE_1, measured + _source(view), _verdict(ok))
    text1b = "P-DQN still fails after 1000 episodes (return around -100)"
    paper1b = "Sec. III.B: 'P-DQN receives an averaged return around -100 even after 1000 epochs'"
    if long is None:
        c1b = Claim("1b", text1b, paper1b, RULE_1B, "fig3 P-DQN 1000 run needed", NO_DATA)
    else:
        ok = long.final_mean < FAIL_MAX and long.final_train_return <= LONG_RETURN_MAX
        measured = (
            f"final success {fmt(long.final_mean, 3)}, final training return "
            f"{fmt(long.final_train_return, 1)} ({_ran(long)})"
        )
        c1b = Claim("1b", text1b, paper1b, RULE_1B, measured + _source(view), _verdict(ok))
    return [c1, c1b]


def claim_converges(results: Results) -> Claim:
    text = "HER-PDQN converges to a stable policy within about 50 episodes"
    paper = "Sec. III.B, Fig. 3: 'converged to a stable policy around 50 episodes of training'"
    view = select(results, "fig3")
    her = _stats_of(view, "HER-PDQN", results.references)
    if view is None or her is None:
        return Claim("2", text, paper, RULE_2, "fig3 HER-PDQN run needed", NO_DATA)
    env, label = metrics.find_run(view, "HER-PDQN")  # type: ignore[misc]
    curve = metrics.eval_curve(view, env, label)
    target = CONVERGE_FRACTION * her.final_mean
    first = stats.episodes_to_threshold(curve["episode"], curve["mean"], target)
    sustained = stats.first_sustained(curve["episode"], curve["mean"], target)
    ok = (
        her.final_mean >= CONVERGE_MIN_FINAL and math.isfinite(first) and first <= CONVERGE_EPISODES
    )
    measured = (
        f"final mean success {fmt(her.final_mean, 3)}; mean first >= {fmt(target, 3)} at episode "
        f"{fmt_episode(first)} (and stays from episode {fmt_episode(sustained)}); {_ran(her)}"
    )
    return Claim("2", text, paper, RULE_2, measured + _source(view), _verdict(ok))


def _overlap(intervals: Sequence[tuple[float, float]]) -> bool:
    return all(
        max(a[0], b[0]) <= min(a[1], b[1])
        for i, a in enumerate(intervals)
        for b in intervals[i + 1 :]
    )


def claim_m_sweep(results: Results) -> Claim:
    text = "m = 2 performs worst; m = 4, 8, 32 perform nearly the same"
    paper = "Sec. III.C, Fig. 4"
    view = select(results, "fig4")
    if view is None:
        return Claim("3", text, paper, RULE_3, "fig4 runs needed", NO_DATA)
    by_m: dict[int, RunStats] = {}
    for env in view.envs():
        for label in view.labels(env):
            m = metrics.her_m(view, env, label)  # config.json algo_config.her.m
            s = metrics.run_stats(view, env, label, results.references)
            if math.isfinite(m) and int(m) in (2, 4, 8, 32) and s.seeds > s.diverged:
                by_m.setdefault(int(m), s)
    missing = [m for m in (2, 4, 8, 32) if m not in by_m]
    if missing:
        return Claim("3", text, paper, RULE_3, f"fig4 runs with m = {missing} missing", NO_DATA)
    means = {m: by_m[m].final_mean for m in (2, 4, 8, 32)}
    worst = all(means[2] < means[m] for m in (4, 8, 32))
    rest = [means[m] for m in (4, 8, 32)]
    spread = max(rest) - min(rest)
    cis = [(by_m[m].mean_low, by_m[m].mean_high) for m in (4, 8, 32)]
    overlap = _overlap(cis)
    ok = worst and (spread <= EQUAL_SPREAD or overlap)
    measured = (
        "final mean success "
        + ", ".join(f"m={m}: {fmt(means[m], 3)}" for m in (2, 4, 8, 32))
        + f"; m=2 lowest: {'yes' if worst else 'no'}; spread of m=4/8/32: {fmt(spread, 3)}; "
        + "mean CIs "
        + ", ".join(
            f"m={m} [{fmt(by_m[m].mean_low, 3)}, {fmt(by_m[m].mean_high, 3)}]" for m in (4, 8, 32)
        )
        + f" ({'overlap' if overlap else 'do not all overlap'})"
    )
    return Claim("3", text, paper, RULE_3, measured + _source(view), _verdict(ok))


def one_turn_then_straight(trajectory: dict[str, Any]) -> tuple[bool, str]:
    """``(verdict, description)`` of :data:`RULE_4` on one trajectory document."""
    acts = actions(trajectory)
    phases = turn_phases(turning(trajectory))
    success = bool(trajectory.get("success"))
    ok = (
        success
        and len(phases) >= 1
        and phases[0][0] <= TURN_START_MAX_T
        and len(phases) - 1 <= CORRECTIONS_MAX
        and all(length <= CORRECTION_MAX_LEN for _, length in phases[1:])
    )
    steps = trajectory["steps"]
    parts = []
    for start, length in phases:
        delta = math.degrees(heading_change(steps, start, length))
        parts.append(f"{phase_span(start, length)} ({fmt(delta, 1)} deg)")
    forward = sum(a == "forward" for a in acts)
    described = (
        f"{len(acts)} actions, {'goal reached' if success else 'goal not reached'}; "
        f"{len(phases)} turn phase(s){': ' + ', '.join(parts) if parts else ''}; "
        f"{forward} forward and {len(acts) - forward} turn actions"
    )
    return ok, described


def claim_one_turn(results: Results) -> Claim:
    text = "The trained HER-PDQN policy turns towards the goal once, then flies straight to it"
    paper = "Sec. III.D, Fig. 5"
    traj = results.trajectories.get("fig5")
    if traj is None:
        return Claim("4", text, paper, RULE_4, "trajectories/fig5.json needed", NO_DATA)
    ok, described = one_turn_then_straight(traj)
    who = f" [{traj.get('experiment', '?')}/{traj.get('label', '?')} seed {traj.get('seed', '?')}]"
    return Claim("4", text, paper, RULE_4, described + who, _verdict(ok))


def claims(results: Results) -> list[Claim]:
    return [
        *claim_pdqn_fails(results),
        claim_converges(results),
        claim_m_sweep(results),
        claim_one_turn(results),
    ]


def write_claims(results: Results, out_dir: Path) -> list[Path]:
    rows = [c.row() for c in claims(results)]
    md = "# Claims of the paper\n\n" + markdown_table(
        ["#", "claim", "paper", "rule", "measured", "verdict"], rows
    )
    return [
        write_text(out_dir / "claims.md", md),
        write_text(out_dir / "claims.csv", csv_text(CLAIMS_COLUMNS, rows)),
    ]
