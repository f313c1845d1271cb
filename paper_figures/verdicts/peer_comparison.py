"""Our algorithms against the public HER + P-DQN code on its own two tasks: per task and
algorithm, its committed results (experiment ``peer_results``, imported by ``benchmark
import``) beside ours (experiments ``peer_moving`` and ``peer_catching``), paired by role and
env, never by label, and a stated rule (:data:`RULE`) that says whether they agree.

What is compared, per task (:data:`TASKS`): on the simple task, the final greedy success
(1000 episodes after its 2000 training episodes: its ``eval_success_rate``, our last
evaluation on 1000 goals); on the complex task, the training success over episodes 2901-3000
(its logged ``avg_acc``; ours from train.csv the same way), since our run stops at 3000 of its
30,000 episodes and it has a final evaluation for one algorithm only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from paper_figures.data import metrics, stats
from paper_figures.data.load import Results
from paper_figures.data.roles import (
    PEER_HER_MPDQN,
    PEER_HER_PDQN,
    PEER_MPDQN,
    PEER_PDQN,
    PEER_RANDOM,
    Role,
)
from paper_figures.data.runs import RunRef, role_run
from paper_figures.data.tolerance import at_least, at_most, episodes_to_threshold
from paper_figures.data.training_success import at_episode, seed_mean, training_success
from paper_figures.verdicts.records import Rule

THEIRS = "peer_results"
"""The experiment of the imported runs (``benchmark.outside.EXPERIMENT``)."""
SOURCE = "HER-MPDQN f479597"


@dataclass(frozen=True)
class PeerTask:
    env: str
    name: str
    ours: str
    """The experiment of our runs on it."""
    window: int
    """Its training-success window (and logging interval), in episodes."""
    compare_at: int
    """The training episode both are compared at."""
    final_eval: bool
    """Compare the final greedy evaluation (else the training success at ``compare_at``)."""
    measure: str


TASKS = (
    PeerTask(
        "PAMDP/PeerMoving-v0",
        "simple",
        "peer_moving",
        10,
        2000,
        True,
        "final greedy success (1000 episodes) after 2000 training episodes",
    ),
    PeerTask(
        "PAMDP/PeerCatching-v0",
        "complex",
        "peer_catching",
        100,
        3000,
        False,
        "training success over episodes 2901-3000",
    ),
)
ALGORITHMS: tuple[tuple[Role, str], ...] = (
    (PEER_HER_PDQN, "HER-PDQN"),
    (PEER_HER_MPDQN, "HER-MP-DQN"),
    (PEER_MPDQN, "MP-DQN"),
    (PEER_PDQN, "P-DQN"),
    (PEER_RANDOM, "Random"),
)
"""The algorithms compared, by role; the public code has the first three."""
CONVERGE_FRACTION = 0.9

RULE = Rule(
    "agree if the 95% bootstrap CI of ours - theirs (the difference of the per-seed means, "
    f"each side resampled on its own, {metrics.REPS} resamples, default_rng("
    f"{metrics.BOOTSTRAP_SEED})) covers 0 (touching counts); otherwise disagree, ours higher "
    "or lower"
)
AGREE = "agree"
HIGHER = "disagree: ours higher"
LOWER = "disagree: ours lower"


def rule_agree(low: float, high: float) -> bool:
    """:data:`RULE` on the CI ``(low, high)`` of ours - theirs."""
    return at_most(low, 0.0) and at_least(high, 0.0)


def verdict_of(low: float, high: float) -> str:
    if rule_agree(low, high):
        return AGREE
    return HIGHER if low > 0.0 else LOWER


@dataclass(frozen=True)
class Side:
    """One side of a comparison: the run and its per-seed values of the task's measure."""

    ref: RunRef
    values: np.ndarray
    iqm: tuple[float, float, float]
    converged: float
    """First episode at which its seed-mean training success reaches 0.9 x its last value
    (NaN if it never does or the run has no such curve)."""

    @property
    def mean(self) -> float:
        return float(self.values.mean()) if self.values.size else float("nan")


@dataclass(frozen=True)
class PeerRow:
    task: PeerTask
    role: Role
    name: str
    theirs: Side | str
    """The public code's side, or why there is none."""
    ours: Side | str
    difference: tuple[float, float, float] | None
    verdict: str


def _values(results: Results, ref: RunRef, task: PeerTask) -> np.ndarray:
    if task.final_eval:
        seeds = metrics.alive_seeds(metrics.run_rows(ref.view.seeds, ref.env, ref.label))
        finals = seeds[seeds["final_episode"] == task.compare_at]["final_success"]
        return finals.to_numpy(dtype=np.float64)
    return at_episode(training_success(results, ref, task.window), task.compare_at)


def converged_at(curve: pd.DataFrame) -> float:
    """First episode at which the seed-mean of ``curve`` reaches 0.9 x its last value."""
    if curve.empty:
        return float("nan")
    mean = seed_mean(curve)
    final = float(mean["mean"].iloc[-1])
    if final <= 0.0:
        return float("nan")
    return episodes_to_threshold(
        mean["episode"].to_numpy(), mean["mean"].to_numpy(), CONVERGE_FRACTION * final
    )


def side(results: Results, role: Role, experiment: str, task: PeerTask) -> Side | str:
    """One side, or why it is missing (a sentence)."""
    ref = role_run(results, role, experiment, task.env)
    if ref is None:
        who = f"the public code ({SOURCE})" if experiment == THEIRS else f"experiment {experiment}"
        return f"no run with role '{role.name}' on {task.env} in {who}"
    values = _values(results, ref, task)
    values = values[np.isfinite(values)]
    if values.size == 0:
        what = (
            f"final evaluation after {task.compare_at} episodes"
            if task.final_eval
            else f"training success at episode {task.compare_at}"
        )
        return f"{ref.name} has no {what}"
    iqm = stats.stratified_bootstrap_ci_named(values[:, None], "iqm", metrics.rng(), metrics.REPS)
    curve = training_success(results, ref, task.window)
    if not task.final_eval:
        curve = curve[curve["episode"] <= task.compare_at]
    return Side(ref, values, tuple(float(v) for v in iqm), converged_at(curve))  # type: ignore[arg-type]


def difference(a: Side | str, b: Side | str) -> tuple[float, float, float] | None:
    """``a - b``: the difference of the per-seed means with its 95% bootstrap CI (each side
    resampled on its own), or None when either side is missing."""
    if isinstance(a, str) or isinstance(b, str):
        return None
    d = stats.unpaired_difference_ci(a.values, b.values, metrics.rng(), metrics.REPS)
    return (float(d[0]), float(d[1]), float(d[2]))


def peer_rows(results: Results) -> list[PeerRow]:
    """One row per task and algorithm that either side has; [] without runs on the tasks."""
    rows = []
    for task in TASKS:
        for role, name in ALGORITHMS:
            theirs = side(results, role, THEIRS, task)
            ours = side(results, role, task.ours, task)
            if isinstance(theirs, str) and isinstance(ours, str):
                continue
            d = difference(ours, theirs)
            verdict = "-" if d is None else verdict_of(d[1], d[2])
            rows.append(PeerRow(task, role, name, theirs, ours, d, verdict))
    return rows


def has_peer_runs(results: Results) -> bool:
    experiments = set(results.runs["experiment"])
    return bool(experiments & ({THEIRS} | {t.ours for t in TASKS}))
