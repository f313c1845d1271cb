"""Greedy evaluation of every member on a fixed, seeded set of goals, in one vectorised batch.

Goal ``j`` of the evaluation set is the first episode of the env seeded ``seed + j``, for every
member, algorithm and training seed: comparisons between them are paired.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

import envs  # noqa: F401  (registers the ids)
from algorithms.base import Algorithm, HybridActionSpec

EVAL_SEED = 1_000_000  # far from training seeds, so evaluation goals are never trained on


@dataclass
class EvalResult:
    """Per-member results of one evaluation point, each float64 [S]."""

    success_rate: np.ndarray
    mean_return: np.ndarray
    mean_steps: np.ndarray
    """Mean episode length of the successful episodes (NaN where none succeeded)."""


@dataclass
class Evaluator:
    """Evaluates populations of ``num_members`` on ``num_goals`` goals of ``env_id``."""

    env_id: str
    num_members: int
    num_goals: int = 100
    seed: int = EVAL_SEED
    env_options: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.vec = gym.make_vec(
            self.env_id,
            num_envs=self.num_members * self.num_goals,
            vectorization_mode="vector_entry_point",
            **self.env_options,
        )
        self.actions = HybridActionSpec(self.vec.single_action_space)
        self.max_steps = int(self.vec.unwrapped.max_episode_steps)

    def __call__(self, agent: Algorithm) -> EvalResult:
        s, g = self.num_members, self.num_goals
        obs, _ = self.vec.reset(seed=[self.seed + j for _ in range(s) for j in range(g)])
        done = np.zeros(s * g, dtype=bool)
        success = np.zeros(s * g, dtype=bool)
        ret = np.zeros(s * g)
        length = np.zeros(s * g, dtype=np.int64)
        for t in range(1, self.max_steps + 1):
            k, x = agent.act({key: v.reshape(s, g, *v.shape[1:]) for key, v in obs.items()}, False)
            obs, reward, terminated, truncated, info = self.vec.step(
                self.actions.to_env(k.reshape(-1), x.reshape(s * g, -1))
            )
            live = ~done
            ret[live] += reward[live]
            ended = (terminated | truncated) & live
            success |= ended & info["is_success"]
            length[ended] = t
            done |= ended
            if done.all():
                break
        success = success.reshape(s, g)
        steps = np.where(success, length.reshape(s, g), 0).sum(1)
        n_success = success.sum(1)
        with np.errstate(invalid="ignore", divide="ignore"):
            mean_steps = np.where(n_success > 0, steps / n_success, np.nan)
        return EvalResult(success.mean(1), ret.reshape(s, g).mean(1), mean_steps)

    def close(self) -> None:
        self.vec.close()
