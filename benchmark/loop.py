"""The episodic off-policy training loop shared by every algorithm and env (paper Algorithm 1;
docs/architecture.md section 4).

Each training episode: every member plays one episode in each of its env copies (through the
one stepping loop, :func:`benchmark.episodes.play`, exploring), the episodes are stored (with
HER), then the algorithm makes ``updates_per_episode`` gradient steps, or, with
``updates_per_step``, per member as many as that rate times the steps it took (see
:meth:`Trainer.update_counts`; ``learning_starts`` holds a member's first step back until it
has collected that many transitions). Before training, after every ``eval_every`` episodes
and after the last, every member is evaluated greedily on the same fixed goals
(:class:`benchmark.evaluate.Evaluator`; the last evaluation on ``final_eval_goals`` of them
when set). Single-agent envs and the multi-UAV env go through the same code; the multi-UAV
env only adds columns.

Member independence: copy ``c`` of member ``s`` draws episode ``n``'s goal from a seed derived
from (member seed, n, c) alone (:func:`algorithms.seeding.train_episode_seed`), so a member's
data never depends on its population.

:func:`train` takes a class of either contract of :mod:`algorithms.base`: an
:class:`~algorithms.base.Algorithm` goes through :class:`Trainer` (this module's loop); a
:class:`~algorithms.base.SelfTraining` subclass gets the schedule and the evaluator and runs
its own loop (:func:`_train_itself`). A class meeting neither is refused before anything is
built (:func:`algorithms.base.is_self_training`).
"""

from __future__ import annotations

import math
import platform
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import Any

import numpy as np

from algorithms import seeding
from algorithms.base import (
    Actor,
    Algorithm,
    AlgorithmClass,
    AlgorithmConfig,
    SelfTraining,
    is_self_training,
)
from benchmark.batched import MULTI_AGENT_ENVS, make_envs
from benchmark.checkpoint import CheckpointPlan
from benchmark.env_source import EnvContractError
from benchmark.episodes import AgentPolicy, Episodes, member_metrics, play
from benchmark.evaluate import Evaluator

TRAIN_COLUMNS = ("member", "seed", "episode", "return", "success", "length")
EVAL_COLUMNS = (
    "member",
    "seed",
    "episode",
    "success_rate",
    "crash_rate",
    "timeout_rate",
    "mean_return",
    "mean_steps",
    "diverged",
)
"""``success_rate + crash_rate + timeout_rate = 1``: how the evaluation episodes ended."""
MULTI_TRAIN_COLUMNS = (
    "member",
    "seed",
    "episode",
    "return",
    "success",
    "team_success",
    "collision_rate",
    "length",
)
MULTI_EVAL_COLUMNS = (
    "member",
    "seed",
    "episode",
    "success_rate",
    "crash_rate",
    "timeout_rate",
    "team_success_rate",
    "collision_rate",
    "mean_return",
    "mean_steps",
    "diverged",
)
"""The multi-UAV env's columns: ``success`` is the fraction of UAVs that reached their goal,
``team_success`` whether all did, ``collision_rate`` the fraction that hit another UAV."""


@dataclass(frozen=True)
class LoopConfig:
    """The schedule (defaults: the paper's)."""

    episodes: int = 200
    """Training episodes per member (paper: 200)."""
    updates_per_episode: int = 40
    """Gradient steps after each episode (paper: M = 40)."""
    envs_per_member: int = 1
    """Env copies each member plays per episode (paper: 1)."""
    eval_every: int = 10
    """Evaluate before training, after every this many episodes and after the last."""
    eval_goals: int = 100
    """Goals in the fixed evaluation set (joint episodes on the multi-UAV env)."""
    eval_seed: int = seeding.EVAL_SEED
    env_options: dict[str, Any] = field(default_factory=dict)
    updates_per_step: float = 0.0
    """Gradient steps per env step a member took, made after each episode (0: per episode)."""
    learning_starts: int = 0
    """Transitions a member must have collected before its first gradient step."""
    final_eval_goals: int | None = None
    """Goals of the evaluation after the last episode (None: ``eval_goals``)."""
    max_env_steps: int | None = None
    """Per member: its training ends with the episode that reaches this many env steps."""

    def __post_init__(self) -> None:
        for name in ("episodes", "envs_per_member", "eval_every", "eval_goals"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
        for name in ("updates_per_episode", "learning_starts"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ValueError(f"{name} must be an integer >= 0, got {value!r}")
        rate = self.updates_per_step
        if not (
            isinstance(rate, int | float)
            and not isinstance(rate, bool)
            and math.isfinite(rate)
            and rate >= 0
        ):
            raise ValueError(f"updates_per_step must be a finite number >= 0, got {rate!r}")
        for name in ("final_eval_goals", "max_env_steps"):
            value = getattr(self, name)
            if value is not None and (
                isinstance(value, bool) or not isinstance(value, int) or value < 1
            ):
                raise ValueError(f"{name} must be an integer >= 1 (or unset), got {value!r}")

    def evaluates_after(self, episode: int) -> bool:
        """Whether an evaluation follows training episode ``episode`` (0-based)."""
        return (episode + 1) % self.eval_every == 0 or episode + 1 == self.episodes

    def goals_after(self, trained: int) -> int:
        """Evaluation goals of the evaluation after ``trained`` training episodes (a member's
        last evaluation, the one after its last episode, is on ``final_eval_goals``)."""
        if trained == self.episodes and self.final_eval_goals is not None:
            return self.final_eval_goals
        return self.eval_goals


@dataclass
class TrainResult:
    train: dict[str, np.ndarray]
    """One column per name of the env's train columns, one row per member and episode."""
    evaluation: dict[str, np.ndarray]
    """One column per name of the env's eval columns, one row per member and evaluation."""
    episode_wall_s: np.ndarray
    """float64 [episodes]: population wall time at the end of each training episode."""
    agent: Algorithm | SelfTraining
    diverged: np.ndarray
    wall_s: float
    """Wall time of the whole training (s), summed over the runs of a resumed job."""
    segments: list[dict[str, Any]] = field(default_factory=list)
    """The runs the training took: one unless it resumed from a checkpoint
    (:attr:`_Progress.segments`)."""


def make_agent(
    algo_cls: AlgorithmClass,
    algo_config: AlgorithmConfig,
    env_id: str,
    seeds: list[int],
    env_options: dict[str, Any],
) -> Algorithm | SelfTraining:
    """An algorithm for ``env_id``, given the env's spaces and goal functions (a
    :class:`~algorithms.base.SelfTraining` one gets the env id and options instead, to build
    its own envs). TypeError for a class that meets neither contract."""
    self_training = is_self_training(algo_cls)
    env = make_envs(env_id, 1, env_options)
    obs_space, act_space = env.spaces()
    goal_fns = env.goal_functions()
    env.close()
    refuse_her_without_goals(env_id, algo_config, goal_fns is not None)
    if self_training:
        options = {"env_id": env_id, "env_options": env_options}
        return algo_cls(obs_space, act_space, algo_config, seeds, **options)
    return algo_cls(obs_space, act_space, algo_config, seeds, goal_fns=goal_fns)


def refuse_her_without_goals(env_id: str, algo_config: Any, goal_conditioned: bool) -> None:
    """EnvContractError if ``algo_config`` asks for HER on an env without goals."""
    her = getattr(algo_config, "her", None)
    if not goal_conditioned and her is not None and her.enabled:
        raise EnvContractError(
            "her",
            f"env {env_id!r} has a plain observation (no goals), so HER cannot relabel",
            'set her = "none" for this run',
        )


class Trainer:
    """A population, its training env copies and its evaluator; one call per episode.

    For :class:`~algorithms.base.Algorithm` classes only: a self-training one has no
    ``store_episode`` / ``update`` to call and is refused (:func:`train` dispatches it)."""

    agent: Algorithm

    def __init__(
        self,
        env_id: str,
        algo_cls: type[Algorithm],
        algo_config: AlgorithmConfig,
        seeds: list[int],
        loop: LoopConfig,
    ) -> None:
        if is_self_training(algo_cls):
            raise TypeError(
                f"{algo_cls.__qualname__} trains itself (algorithms.base.SelfTraining): "
                "benchmark.loop.train runs it; a Trainer steps Algorithm classes only"
            )
        self.seeds = list(seeds)
        self.loop = loop
        self.s, self.c = len(seeds), loop.envs_per_member
        self.envs = make_envs(env_id, self.s * self.c, loop.env_options)
        agent = make_agent(algo_cls, algo_config, env_id, self.seeds, loop.env_options)
        assert not isinstance(agent, SelfTraining)
        self.agent = agent
        self.policy = AgentPolicy(self.agent, self.envs, explore=True)
        self.on_collect: Callable[[int, Episodes], None] | None = None
        """Called with each training episode's data before it is stored (diagnostics)."""
        self.env_id = env_id
        self.evaluator = Evaluator(
            env_id, self.s, loop.eval_goals, loop.eval_seed, loop.env_options
        )
        self.collected = np.zeros(self.s, dtype=np.int64)
        """Transitions each member has collected (and stored) so far."""
        self.eligible = np.zeros(self.s, dtype=np.int64)
        """... of which count for ``updates_per_step`` (collected from ``learning_starts`` on)."""
        self.updated = np.zeros(self.s, dtype=np.int64)
        """Gradient steps each member has been given so far (with ``updates_per_step``)."""
        self.training = np.ones(self.s, dtype=bool)
        """Members still training: all, until one reaches ``max_env_steps``."""
        self._final: Evaluator | None = None

    def collect(self, episode: int) -> Episodes:
        """Every member plays training episode ``episode`` in each of its copies (exploring);
        the transitions are recorded."""
        seeds = [
            seeding.train_episode_seed(seed, episode, c)
            for seed in self.seeds
            for c in range(self.c)
        ]
        return play(self.envs, self.policy, seeds, record_members=self.s)

    def train_episode(self, episode: int) -> dict[str, np.ndarray]:
        """Collect, store (with HER) and update: one episode of Algorithm 1. Returns the
        per-member training metrics (:func:`benchmark.episodes.member_metrics`), each [S]."""
        ep = self.collect(episode)
        assert ep.transitions is not None
        if self.on_collect is not None:
            self.on_collect(episode, ep)
        self.agent.store_episode(ep.transitions)
        self.agent.update(self.update_counts(ep.transitions.length.sum(axis=1)))
        if self.loop.max_env_steps is not None:
            self.training = self.training & (self.collected < self.loop.max_env_steps)
        return member_metrics(ep, self.s, self.envs.agents)

    def update_counts(self, steps: np.ndarray) -> int | np.ndarray:
        """The gradient steps after an episode in which member ``s`` stored ``steps[s]``
        transitions (over its env copies): ``updates_per_episode`` (an int, for every member)
        unless ``updates_per_step`` or ``learning_starts`` is set; then per member, int64 [S].

        A step of the episode is *eligible* once the member has collected ``learning_starts``
        transitions counting it (MP-DQN's initial memory threshold: its agent updates after
        every step from then on). With ``updates_per_step`` = r, member ``s`` has made
        ``floor(r * E_s + 1/2)`` gradient steps after each episode, ``E_s`` its eligible steps
        so far (fractions carry over between episodes; r = 1 is one per eligible step, exactly).
        Without it, a member with at least ``learning_starts`` transitions makes
        ``updates_per_episode``, the others none. A member done training (``max_env_steps``)
        makes none, and its episodes are not counted. Each member's count depends on its own
        episodes alone, so member independence holds (``OffPolicyAgent.update``).

        MP-DQN updates during the episode, after each step; this loop updates after the
        episode, with the same number of steps: the updates of an episode see that whole
        episode in the buffer and none act on it (docs/hyperparameters.md)."""
        loop = self.loop
        if loop.updates_per_step == 0 and loop.learning_starts == 0 and loop.max_env_steps is None:
            return loop.updates_per_episode
        steps = np.where(self.training, steps, 0)  # a member done training neither counts nor steps
        self.collected = self.collected + steps
        if loop.updates_per_step == 0:
            ready = self.training & (self.collected >= loop.learning_starts)
            return np.where(ready, loop.updates_per_episode, 0).astype(np.int64)
        # the episode's steps after which the member held >= learning_starts transitions
        self.eligible += np.clip(self.collected - max(loop.learning_starts, 1) + 1, 0, steps)
        total = np.floor(loop.updates_per_step * self.eligible + 0.5).astype(np.int64)
        counts = total - self.updated
        self.updated = total
        return counts

    def final_evaluator(self) -> Evaluator:
        """The evaluator of a member's last evaluation: ``final_eval_goals`` goals, when set
        (made once, on first use)."""
        goals = self.loop.goals_after(self.loop.episodes)
        if goals == self.evaluator.num_goals:
            return self.evaluator
        if self._final is None:
            self._final = Evaluator(
                self.env_id, self.s, goals, self.loop.eval_seed, self.loop.env_options
            )
        return self._final

    def close(self) -> None:
        self.envs.close()
        self.evaluator.close()
        if self._final is not None:
            self._final.close()


@dataclass
class _Progress:
    """Everything a training run has built so far: what a checkpoint holds
    (:mod:`benchmark.checkpoint`)."""

    trainer: Trainer
    train_rows: list[dict[str, np.ndarray]] = field(default_factory=list)
    eval_rows: list[dict[str, np.ndarray]] = field(default_factory=list)
    wall: list[float] = field(default_factory=list)
    """Training wall time (s) at the end of each episode, summed over the runs of the job."""
    next_episode: int = 0
    segments: list[dict[str, Any]] = field(default_factory=list)
    """One entry per run of the job: the episode it started from and the driver's facts."""


def train(
    env_id: str,
    algo_cls: AlgorithmClass,
    algo_config: AlgorithmConfig,
    seeds: list[int],
    loop: LoopConfig,
    on_episode: Callable[[int], None] | None = None,
    checkpoint: CheckpointPlan | None = None,
) -> TrainResult:
    """Train a population (one member per seed) and return its metrics. ``algo_cls`` meets
    either contract of :mod:`algorithms.base`; TypeError for a class that meets neither.

    With ``checkpoint``, the state is saved every ``checkpoint.every_s`` seconds and a run
    starts from the saved state when there is one (``on_episode`` is then called for each
    episode already trained); the result is the same as without (a self-training algorithm
    runs its own loop and is not checkpointed)."""
    if is_self_training(algo_cls):
        result = _train_itself(env_id, algo_cls, algo_config, seeds, loop, on_episode)
        result.segments = [{"from_episode": 0, "before_s": 0.0, **_segment(checkpoint)}]
        return result
    saved = checkpoint.load() if checkpoint is not None else None
    progress: _Progress = saved or _Progress(Trainer(env_id, algo_cls, algo_config, seeds, loop))
    before = progress.wall[-1] if progress.wall else 0.0  # training time of earlier runs
    segment = {"from_episode": progress.next_episode, "before_s": round(before, 3)}
    progress.segments.append({**segment, **_segment(checkpoint)})
    trainer = progress.trainer
    start = time.perf_counter() - before
    multi = env_id in MULTI_AGENT_ENVS
    train_cols = MULTI_TRAIN_COLUMNS if multi else TRAIN_COLUMNS
    eval_cols = MULTI_EVAL_COLUMNS if multi else EVAL_COLUMNS
    s = trainer.s
    ids = {"member": np.arange(s), "seed": np.asarray(seeds, dtype=np.int64)}

    def diverged() -> np.ndarray:
        return np.asarray(getattr(trainer.agent, "diverged", np.zeros(s, dtype=bool)))

    def evaluate(trained: int, scheduled: np.ndarray, last: np.ndarray) -> None:
        """Rows of the members ``scheduled | last`` (bool [S]); a member's last evaluation
        (after its last episode) is on ``final_eval_goals`` goals, when set."""
        m = trainer.evaluator(trainer.agent) if (scheduled & ~last).any() else None
        if last.any():
            final = trainer.final_evaluator()(trainer.agent)
            m = final if m is None else {k: np.where(last, final[k], m[k]) for k in m}
        assert m is not None
        # diverged: this point's state, not a live view of the agent's array
        row = {**ids, "episode": np.full(s, trained), **_eval_row(m, diverged().copy())}
        keep = scheduled | last
        progress.eval_rows.append(row if keep.all() else {k: v[keep] for k, v in row.items()})

    if on_episode is not None:
        for episode in range(progress.next_episode):
            on_episode(episode)
    everyone = np.ones(s, dtype=bool)
    if progress.next_episode == 0:
        evaluate(0, everyone, ~everyone)  # the untrained policy: learning curves start at 0
    for episode in range(progress.next_episode, loop.episodes):
        training = trainer.training.copy()  # the members this episode trains
        metrics = trainer.train_episode(episode)
        row = {**ids, "episode": np.full(s, episode), **metrics}
        kept = row if training.all() else {k: v[training] for k, v in row.items()}
        progress.train_rows.append(kept)
        progress.wall.append(time.perf_counter() - start)
        last = training & (~trainer.training | (episode + 1 == loop.episodes))
        scheduled = training & loop.evaluates_after(episode)
        if (scheduled | last).any():
            evaluate(episode + 1, scheduled, last)
        progress.next_episode = episode + 1
        if on_episode is not None:
            on_episode(episode)
        if not trainer.training.any():  # every member has reached max_env_steps
            break
        if checkpoint is not None and episode + 1 < loop.episodes and checkpoint.due():
            checkpoint.save(progress)
    trainer.close()
    return TrainResult(
        train=_columns(progress.train_rows, train_cols),
        evaluation=_columns(progress.eval_rows, eval_cols),
        episode_wall_s=np.asarray(progress.wall),
        agent=trainer.agent,
        diverged=diverged().copy(),
        wall_s=time.perf_counter() - start,
        segments=progress.segments,
    )


def _segment(checkpoint: CheckpointPlan | None) -> dict[str, Any]:
    """This run's entry of :attr:`_Progress.segments` besides its first episode."""
    return {
        "started": datetime.now(UTC).isoformat(timespec="seconds"),
        "host": platform.node(),
        **(checkpoint.segment if checkpoint is not None else {}),
    }


def _eval_row(m: dict[str, np.ndarray], diverged: np.ndarray) -> dict[str, np.ndarray]:
    """An evaluation row (without member, seed, episode) from the evaluator's metrics."""
    return {
        "success_rate": m["success"],
        "crash_rate": m["crash"],
        "timeout_rate": m["timeout"],
        "team_success_rate": m["team_success"],
        "collision_rate": m["collision_rate"],
        "mean_return": m["return"],
        "mean_steps": m["mean_steps"],
        "diverged": diverged,
    }


def _train_itself(
    env_id: str,
    algo_cls: type[SelfTraining],
    algo_config: AlgorithmConfig,
    seeds: list[int],
    loop: LoopConfig,
    on_episode: Callable[[int], None] | None,
) -> TrainResult:
    """A :class:`~algorithms.base.SelfTraining` algorithm (an outside implementation such as
    :mod:`benchmark.sb3_crosscheck`): it trains every seed itself and calls back at the
    suite's evaluation points; evaluation is the suite's own :class:`Evaluator`, and the
    result has the columns of :func:`train`'s other path."""
    if loop.updates_per_step != 0 or loop.learning_starts != 0 or loop.max_env_steps is not None:
        raise ValueError(
            f"{algo_cls.__qualname__} trains itself (algorithms.base.SelfTraining) on its own "
            "update schedule: leave updates_per_step, learning_starts and max_env_steps unset"
        )
    start = time.perf_counter()
    agent = make_agent(algo_cls, algo_config, env_id, seeds, loop.env_options)
    assert isinstance(agent, SelfTraining)
    evaluators: dict[int, Evaluator] = {}
    evaluations: dict[tuple[int, int], dict[str, np.ndarray]] = {}

    def evaluate(one_member: Actor, trained: int, member: int) -> None:
        goals = loop.goals_after(trained)
        if goals not in evaluators:
            evaluators[goals] = Evaluator(env_id, 1, goals, loop.eval_seed, loop.env_options)
        row = _eval_row(evaluators[goals](one_member), np.zeros(1, dtype=bool))
        evaluations[(trained, member)] = row

    metrics, wall = agent.train_population(loop, evaluate, on_episode)
    for evaluator in evaluators.values():
        evaluator.close()
    s = len(seeds)
    points = [0] + [e + 1 for e in range(loop.episodes) if loop.evaluates_after(e)]
    missing = [(p, m) for p in points for m in range(s) if (p, m) not in evaluations]
    if missing or len(evaluations) != len(points) * s:
        raise RuntimeError(
            f"{algo_cls.__qualname__}.train_population must call evaluate for every member at "
            f"episodes {points} and nowhere else; missing (episode, member): {missing}, "
            f"called at: {sorted(evaluations)}"
        )
    ids = {"member": np.arange(s), "seed": np.asarray(seeds, dtype=np.int64)}
    eval_rows = [
        {
            **ids,
            "episode": np.full(s, point),
            **{
                key: np.concatenate([evaluations[(point, m)][key] for m in range(s)])
                for key in evaluations[(point, 0)]
            },
        }
        for point in sorted({p for p, _ in evaluations})
    ]
    train_rows = [
        {**ids, "episode": np.full(s, e), **{k: v[e] for k, v in metrics.items()}}
        for e in range(loop.episodes)
    ]
    return TrainResult(
        train=_columns(train_rows, TRAIN_COLUMNS),
        evaluation=_columns(eval_rows, EVAL_COLUMNS),
        episode_wall_s=np.asarray(wall),
        agent=agent,
        diverged=np.zeros(s, dtype=bool),
        wall_s=time.perf_counter() - start,
    )


def _columns(rows: list[dict[str, np.ndarray]], names: tuple[str, ...]) -> dict[str, np.ndarray]:
    return {name: np.concatenate([np.asarray(row[name]) for row in rows]) for name in names}
