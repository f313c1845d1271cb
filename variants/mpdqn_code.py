"""Our MP-DQN, each class with one choice of cycraig/MP-DQN's code (eec13eb, MIT,
© 2019 Craig Bester; read for its behaviour, nothing copied) where ours differs, for
``standard_mpdqn_code_choices`` (docs/experiments.md, "Which of MP-DQN's choices matters on
Platform"), where our MP-DQN falls short of MP-DQN's published return. Each mixin changes
one thing and fits any P-DQN-derived class; the classes at the end put one on MP-DQN, and
:class:`MPDQNBoth` takes both.

- :class:`UnclippedParameters`: the parameters stored in the replay buffer are the actor's
  output plus the noise, unbounded; the env still receives them clipped to [-1, 1], as before
  (gym-platform's ``step`` clips to its bounds). MP-DQN's
  ``PDQNAgent.act`` returns the unsquashed ``actor_param`` output with its noise added, the run
  script stores it (``agent.step``) and the env clips it. Ours clips the greedy parameters
  (``PDQN.greedy``) and the noised ones (``OffPolicyAgent.explore``) before they are stored.
- :class:`TerminalTimeLimit`: an episode that ends at the env's time limit (truncated, not
  terminated) is stored as terminal, so its last step is not bootstrapped. gym 0.10.5's
  ``TimeLimit`` (Platform's 200 steps) returned ``done`` and MP-DQN's agents store
  ``terminal=done``; ours bootstraps through a truncation.

What these do not cover, and why: MP-DQN updates after every env step, ours after each
episode with the same number of steps (a change of the training loop, not of an algorithm);
its Ornstein-Uhlenbeck parameter noise (theta 0.15, sigma 1e-4, on the chosen action's
parameters) against our Gaussian noise of std 1e-4 on every parameter.
"""

from __future__ import annotations

import numpy as np
import torch

from algorithms.batches import EpisodeBatch
from algorithms.mpdqn import MPDQN


class UnclippedParameters:
    """Mixin before a P-DQN-derived class: store the exploring parameters unbounded. ``act``
    still returns them clipped to [-1, 1] (the algorithm contract; the env receives the same
    as before) and keeps the unbounded ones of each exploring step, which
    ``store_episode`` puts in the replay buffer in their place."""

    def greedy(self, obs: torch.Tensor, goal: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        x = self.policy_params(self.actor, obs, goal)  # type: ignore[attr-defined]
        return self.q_values(self.critic, obs, goal, x).argmax(-1), x  # type: ignore[attr-defined]

    def explore(
        self, k: np.ndarray, x: np.ndarray, draws: dict[str, np.ndarray], eps: float
    ) -> tuple[np.ndarray, np.ndarray]:
        uniform = draws["coin"] < eps
        noisy = x + draws["noise"]
        if self.cfg.epsilon_uniform_params:  # type: ignore[attr-defined]
            noisy = np.where(uniform[..., None], draws["x"], noisy)
        return np.where(uniform, draws["k"], k), noisy.astype(np.float32)

    def act(self, obs: dict[str, np.ndarray], explore: bool) -> tuple[np.ndarray, np.ndarray]:
        k, x = super().act(obs, explore)  # type: ignore[misc]
        if explore:
            self.__dict__.setdefault("unclipped_steps", []).append(x.copy())
        return k, np.clip(x, -1.0, 1.0)

    def store_episode(self, batch: EpisodeBatch) -> None:
        steps = self.__dict__.pop("unclipped_steps", [])
        x = batch.x.copy()
        if steps:
            unclipped = np.stack(steps, axis=2)  # [S, E, steps, P]: one per exploring act()
            n = unclipped.shape[2]
            live = np.arange(n) < batch.length[..., None]  # [S, E, steps]
            x[:, :, :n][live] = unclipped[live]
        super().store_episode(batch._replace(x=x))  # type: ignore[misc]


class TerminalTimeLimit:
    """Mixin before an off-policy class: store an episode cut off by the time limit as
    terminated at its last step. For plain envs: HER's relabelled transitions take their
    terminations from the env's ``compute_terminated`` instead."""

    def store_episode(self, batch: EpisodeBatch) -> None:
        # Every episode ends terminated or truncated: one not terminated at its last step was
        # truncated, and becomes terminated there (a terminated one is left as it is).
        terminated = batch.terminated.copy()
        np.put_along_axis(terminated, (batch.length - 1)[..., None], True, axis=-1)
        super().store_episode(batch._replace(terminated=terminated))  # type: ignore[misc]


class MPDQNUnclipped(UnclippedParameters, MPDQN):
    """MP-DQN storing unbounded parameters."""


class MPDQNTerminalTimeLimit(TerminalTimeLimit, MPDQN):
    """MP-DQN treating the time limit as terminal."""


class MPDQNBoth(UnclippedParameters, TerminalTimeLimit, MPDQN):
    """MP-DQN with both of MP-DQN's choices above."""
