"""Our MP-DQN, each class with one choice of cycraig/MP-DQN's code (eec13eb, MIT,
© 2019 Craig Bester; read for its behaviour, nothing copied) where ours differs, for
``standard_mpdqn_code_choices`` (docs/experiments.md, "Which of MP-DQN's choices matters on
Platform"), where our MP-DQN falls short of MP-DQN's published return. Each mixin changes
one thing and fits any P-DQN-derived class; the classes at the end put one on MP-DQN, and
:class:`MPDQNBoth` takes the first two.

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

- :class:`OUParameterNoise`: the exploring parameters get Ornstein-Uhlenbeck noise (theta
  0.15, sigma ``noise_std``: MP-DQN's 1e-4) on the chosen action's parameters only, its state
  carried from step to step and across episodes, never reset. MP-DQN's
  ``OrnsteinUhlenbeckActionNoise`` (``agents/utils/noise.py``), sampled in ``PDQNAgent.act``
  and added to the chosen action's slice; ours adds independent Gaussian noise of std
  ``noise_std`` to every parameter. (Their script also acts once on each episode's final
  state, one extra sample per episode; here the process advances once per exploring step.)

What these do not cover, and why: MP-DQN updates after every env step, ours after each
episode with the same number of steps (a change of the training loop, not of an algorithm).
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


class OUParameterNoise:
    """Mixin before an off-policy class: Ornstein-Uhlenbeck noise on the chosen action's
    parameters in place of Gaussian noise on all of them. Each step's Gaussian draw of std
    ``noise_std`` (the exploration draws are the same as ours) is the process's increment:
    ``X <- (1 - theta) X + draw``, per member, env copy and parameter."""

    theta = 0.15
    """MP-DQN's ``theta`` (its ``mu`` is 0)."""

    def explore(
        self, k: np.ndarray, x: np.ndarray, draws: dict[str, np.ndarray], eps: float
    ) -> tuple[np.ndarray, np.ndarray]:
        state = self.__dict__.get("ou_state")
        if state is None or state.shape != draws["noise"].shape:
            state = np.zeros_like(draws["noise"])
        state = (1.0 - self.theta) * state + draws["noise"]
        self.__dict__["ou_state"] = state
        # the action the epsilon coin leaves (the base picks it the same way): only its
        # parameters get the process's value; the base then adds, clips and draws as ours
        chosen = np.where(draws["coin"] < eps, draws["k"], k)
        mask = self.actions.action_mask()[chosen]  # type: ignore[attr-defined]  # [S, E, P]
        noise = np.where(mask, state, 0.0)
        return super().explore(k, x, {**draws, "noise": noise}, eps)  # type: ignore[misc]


class MPDQNUnclipped(UnclippedParameters, MPDQN):
    """MP-DQN storing unbounded parameters."""


class MPDQNTerminalTimeLimit(TerminalTimeLimit, MPDQN):
    """MP-DQN treating the time limit as terminal."""


class MPDQNOUNoise(OUParameterNoise, MPDQN):
    """MP-DQN exploring with Ornstein-Uhlenbeck parameter noise."""


class MPDQNBoth(UnclippedParameters, TerminalTimeLimit, MPDQN):
    """MP-DQN with both the unclipped parameters and the terminal time limit."""
