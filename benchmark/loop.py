"""The episodic off-policy training loop shared by every algorithm (paper Algorithm 1).

Each training episode: every member plays one episode in each of its env copies (copies that
finish early wait, so episode indices stay aligned), the episodes are stored (with HER), then
the algorithm makes ``updates_per_episode`` gradient steps. Every ``eval_every`` episodes all
members are evaluated greedily on the same fixed goals.

Member independence: copy ``e`` of member ``s`` draws episode ``n``'s goal from a seed derived
from (member seed, n, e) alone, so a member's data never depends on its population.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

import envs  # noqa: F401  (registers the ids)
from algorithms.base import Algorithm, GoalFunctions, HybridActionSpec
from algorithms.replay import EpisodeBatch
from benchmark.evaluate import EVAL_SEED, Evaluator

TRAIN_COLUMNS = ("member", "seed", "episode", "return", "success", "length", "wall_s")
EVAL_COLUMNS = (
    "member",
    "seed",
    "episode",
    "success_rate",
    "mean_return",
    "mean_steps",
    "diverged",
)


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
    """Goals in the fixed evaluation set."""
    eval_seed: int = EVAL_SEED
    env_options: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("episodes", "envs_per_member", "eval_every", "eval_goals"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
        if not isinstance(self.updates_per_episode, int) or self.updates_per_episode < 0:
            raise ValueError(
                f"updates_per_episode must be an integer >= 0, got {self.updates_per_episode!r}"
            )


@dataclass
class TrainResult:
    train: dict[str, np.ndarray]
    """Columns of TRAIN_COLUMNS, one row per member and episode."""
    evaluation: dict[str, np.ndarray]
    """Columns of EVAL_COLUMNS, one row per member and evaluation point."""
    agent: Algorithm
    diverged: np.ndarray
    wall_s: float


def episode_seed(member_seed: int, episode: int, copy: int) -> int:
    """The env seed of one copy's training episode, from the member's seed alone."""
    return int(np.random.SeedSequence([member_seed, 7, episode, copy]).generate_state(1)[0])


def make_agent(
    algo_cls: type, algo_config: Any, env_id: str, seeds: list[int], env_options: dict[str, Any]
) -> Algorithm:
    """An algorithm for ``env_id``, given the env's spaces and goal functions."""
    env = gym.make(env_id, **env_options)
    goal_fns = GoalFunctions(
        env.get_wrapper_attr("compute_reward"), env.get_wrapper_attr("compute_terminated")
    )
    return algo_cls(env.observation_space, env.action_space, algo_config, seeds, goal_fns=goal_fns)


class Trainer:
    """A population, its training env copies and its evaluator; one call per episode."""

    def __init__(
        self, env_id: str, algo_cls: type, algo_config: Any, seeds: list[int], loop: LoopConfig
    ) -> None:
        self.seeds = list(seeds)
        self.loop = loop
        self.s, self.e = len(seeds), loop.envs_per_member
        self.agent = make_agent(algo_cls, algo_config, env_id, self.seeds, loop.env_options)
        self.vec = gym.make_vec(
            env_id,
            num_envs=self.s * self.e,
            vectorization_mode="vector_entry_point",
            **loop.env_options,
        )
        self.actions = HybridActionSpec(self.vec.single_action_space)
        self.horizon = int(self.vec.unwrapped.max_episode_steps)
        space = self.vec.single_observation_space
        self.d = space["observation"].shape[0]
        self.g = space["desired_goal"].shape[0]
        self.evaluator = Evaluator(
            env_id, self.s, loop.eval_goals, loop.eval_seed, loop.env_options
        )

    def collect(self, episode: int) -> tuple[EpisodeBatch, np.ndarray]:
        """Every member plays training episode ``episode`` in each of its copies (exploring);
        returns the padded episodes and success bool [S, E]."""
        s, e, d, g, p = self.s, self.e, self.d, self.g, self.actions.num_params
        obs, _ = self.vec.reset(
            seed=[episode_seed(seed, episode, c) for seed in self.seeds for c in range(e)]
        )
        batch = empty_batch(s, e, self.horizon, d, g, p)
        batch.observation[:, :, 0] = obs["observation"].reshape(s, e, d)
        batch.achieved_goal[:, :, 0] = obs["achieved_goal"].reshape(s, e, g)
        batch.desired_goal[:] = obs["desired_goal"].reshape(s, e, g)
        done = np.zeros(s * e, dtype=bool)
        length = np.full(s * e, self.horizon, dtype=np.int64)
        success = np.zeros(s * e, dtype=bool)
        for t in range(self.horizon):
            k, x = self.agent.act(
                {key: v.reshape(s, e, *v.shape[1:]) for key, v in obs.items()}, True
            )
            obs, reward, terminated, truncated, info = self.vec.step(
                self.actions.to_env(k.reshape(-1), x.reshape(s * e, p))
            )
            live = (~done).reshape(s, e)
            _record(batch, t, live, k, x, obs, reward, terminated, info, s, e, d, g)
            ended = (terminated | truncated) & ~done
            length[ended] = t + 1
            success |= ended & info["is_success"]
            done |= ended
            if done.all():
                break
        batch.length[:] = length.reshape(s, e)
        return batch, success.reshape(s, e)

    def train_episode(self, episode: int) -> dict[str, np.ndarray]:
        """Collect, store (with HER) and update: one episode of Algorithm 1. Returns the
        per-member training metrics (return, success, length), each [S]."""
        batch, success = self.collect(episode)
        self.agent.store_episode(batch)
        self.agent.update(self.loop.updates_per_episode)
        steps = np.arange(self.horizon) < batch.length[..., None]
        returns = np.where(steps, batch.reward, 0.0).sum(-1)
        return {
            "return": returns.mean(1),
            "success": success.mean(1),
            "length": batch.length.mean(1),
        }

    def close(self) -> None:
        self.vec.close()
        self.evaluator.close()


def train(
    env_id: str,
    algo_cls: type,
    algo_config: Any,
    seeds: list[int],
    loop: LoopConfig,
    on_episode: Callable[[int], None] | None = None,
) -> TrainResult:
    """Train a population (one member per seed) and return its metrics."""
    start = time.perf_counter()
    trainer = Trainer(env_id, algo_cls, algo_config, seeds, loop)
    s = trainer.s
    train_rows: dict[str, list[np.ndarray]] = {c: [] for c in TRAIN_COLUMNS}
    eval_rows: dict[str, list[np.ndarray]] = {c: [] for c in EVAL_COLUMNS}
    members = np.arange(s)
    seed_arr = np.asarray(seeds, dtype=np.int64)

    def evaluate(trained: int) -> None:
        result = trainer.evaluator(trainer.agent)
        _append(
            eval_rows,
            member=members,
            seed=seed_arr,
            episode=np.full(s, trained),
            success_rate=result.success_rate,
            mean_return=result.mean_return,
            mean_steps=result.mean_steps,
            diverged=np.asarray(getattr(trainer.agent, "diverged", np.zeros(s, dtype=bool))),
        )

    evaluate(0)  # the untrained policy: learning curves start at episode 0
    for episode in range(loop.episodes):
        metrics = trainer.train_episode(episode)
        _append(
            train_rows,
            member=members,
            seed=seed_arr,
            episode=np.full(s, episode),
            wall_s=np.full(s, time.perf_counter() - start),
            **metrics,
        )
        if (episode + 1) % loop.eval_every == 0 or episode + 1 == loop.episodes:
            evaluate(episode + 1)
        if on_episode is not None:
            on_episode(episode)
    trainer.close()
    agent = trainer.agent
    return TrainResult(
        train={c: np.concatenate(train_rows[c]) for c in TRAIN_COLUMNS},
        evaluation={c: np.concatenate(v) for c, v in eval_rows.items()},
        agent=agent,
        diverged=np.asarray(getattr(agent, "diverged", np.zeros(s, dtype=bool))).copy(),
        wall_s=time.perf_counter() - start,
    )


def empty_batch(s: int, e: int, horizon: int, d: int, g: int, p: int) -> EpisodeBatch:
    """A zeroed, padded batch of one ``horizon``-step episode per member and slot."""
    return EpisodeBatch(
        observation=np.zeros((s, e, horizon + 1, d), dtype=np.float32),
        achieved_goal=np.zeros((s, e, horizon + 1, g), dtype=np.float32),
        desired_goal=np.zeros((s, e, g), dtype=np.float32),
        k=np.zeros((s, e, horizon), dtype=np.int64),
        x=np.zeros((s, e, horizon, p), dtype=np.float32),
        reward=np.zeros((s, e, horizon), dtype=np.float32),
        terminated=np.zeros((s, e, horizon), dtype=bool),
        crashed=np.zeros((s, e, horizon), dtype=bool),
        length=np.zeros((s, e), dtype=np.int64),
    )


def _record(
    batch: EpisodeBatch,
    t: int,
    live: np.ndarray,
    k: np.ndarray,
    x: np.ndarray,
    obs: dict[str, np.ndarray],
    reward: np.ndarray,
    terminated: np.ndarray,
    info: dict[str, np.ndarray],
    s: int,
    e: int,
    d: int,
    g: int,
) -> None:
    """Write step ``t`` of the copies still in their episode (``live`` [S, E])."""
    sel = np.nonzero(live)
    batch.k[:, :, t][sel] = k[sel]
    batch.x[:, :, t][sel] = x[sel]
    batch.reward[:, :, t][sel] = reward.reshape(s, e)[sel]
    batch.terminated[:, :, t][sel] = terminated.reshape(s, e)[sel]
    batch.crashed[:, :, t][sel] = info["crashed"].reshape(s, e)[sel]
    batch.observation[:, :, t + 1][sel] = obs["observation"].reshape(s, e, d)[sel]
    batch.achieved_goal[:, :, t + 1][sel] = obs["achieved_goal"].reshape(s, e, g)[sel]


def _append(rows: dict[str, list[np.ndarray]], **columns: np.ndarray) -> None:
    for key, value in columns.items():
        rows[key].append(np.asarray(value))
