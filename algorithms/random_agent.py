"""The uniform random hybrid policy: the floor of every table (no learning)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces

from algorithms import seeding
from algorithms.base import GoalFunctions, HybridActionSpec
from algorithms.batches import EpisodeBatch


@dataclass(frozen=True)
class RandomConfig:
    """The random policy has no hyperparameters."""


class RandomAgent:
    """``k`` uniform over the K actions and every parameter uniform in [-1, 1], each member
    from its own generator; greedy (evaluation) actions are random too."""

    Config: ClassVar[type] = RandomConfig

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        config: RandomConfig,
        seeds: Sequence[int],
        device: str = "cpu",
        *,
        goal_fns: GoalFunctions | None = None,
    ) -> None:
        if not isinstance(config, RandomConfig):
            raise TypeError(f"RandomAgent needs a RandomConfig, got {config!r}")
        self.seeds = [int(s) for s in seeds]
        self.num_members = len(self.seeds)
        self.actions = HybridActionSpec(action_space)
        self._rngs = seeding.numpy_rngs(self.seeds, seeding.RANDOM_POLICY)
        self.diverged = np.zeros(self.num_members, dtype=bool)

    def act(self, obs: dict[str, np.ndarray], explore: bool) -> tuple[np.ndarray, np.ndarray]:
        e = np.asarray(obs["observation"]).shape[1]
        k = np.empty((self.num_members, e), dtype=np.int64)
        x = np.empty((self.num_members, e, self.actions.num_params), dtype=np.float32)
        for m, rng in enumerate(self._rngs):
            k[m] = rng.integers(0, self.actions.num_actions, size=e)
            x[m] = rng.uniform(-1.0, 1.0, size=(e, self.actions.num_params))
        return k, x

    def store_episode(self, batch: EpisodeBatch) -> None:
        return None

    def update(self, n: int) -> dict[str, np.ndarray]:
        return {"diverged": self.diverged.astype(np.float64)}

    def state_dict(self) -> dict[str, Any]:
        return {"seeds": list(self.seeds), "rngs": [r.bit_generator.state for r in self._rngs]}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        if list(state["seeds"]) != self.seeds:
            raise ValueError(
                f"state is for seeds {state['seeds']}, this population has {self.seeds}"
            )
        for rng, st in zip(self._rngs, state["rngs"], strict=True):
            rng.bit_generator.state = st
