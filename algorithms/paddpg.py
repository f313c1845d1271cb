"""PA-DDPG (Hausknecht & Stone 2016, "Deep Reinforcement Learning in Parameterized Action
Space"): DDPG on the continuous relaxation of the hybrid action; population-batched.

The actor ``pi(s||g) -> (scores [K], x [P])`` (both through ``tanh``, in [-1, 1]) relaxes
the discrete choice into ``K`` continuous scores; the executed action is ``k = argmax
scores`` with the parameters ``x``. The critic ``Q(s||g, scores, x) -> R`` scores the relaxed
action. The replay stores ``k`` and ``x`` as for every algorithm; for the critic input of a
stored transition the scores are rebuilt as ``one-hot(k)`` mapped to {-1, 1} (``2 one_hot -
1``), the relaxed action closest to "choose ``k``".

Critic target ``y = r + gamma (1 - terminated) Q'(s'||g, pi'(s'||g))``; actor loss
``-Q(s||g, pi(s||g))`` (deterministic policy gradient through the relaxed scores and the
parameters). ``tanh`` bounds the outputs instead of the paper's inverting gradients.

Exploration is the base class's (paper Algorithm 1 style): with probability ``epsilon`` a
uniform random ``(k, x)``, otherwise ``k`` = argmax of the greedy scores and ``x`` plus
Gaussian noise; the scores themselves get no noise.
"""

from __future__ import annotations

from typing import ClassVar

import torch

from algorithms.base import OffPolicyConfig
from algorithms.networks import PopulationMLP
from algorithms.off_policy import OffPolicyAgent, TrainBatch

CRITIC_OUT = 2
"""Critic output width: column 0 is Q, column 1 an unused pad (zero gradient, never read).
A width-1 last layer makes ``torch.bmm`` take a matrix-vector path for a population of one
and a batched-matrix path otherwise, which rounds differently and breaks bitwise member
independence (seed ``i`` alone vs inside a population)."""


class PADDPG(OffPolicyAgent):
    """Population PA-DDPG."""

    Config: ClassVar[type[OffPolicyConfig]] = OffPolicyConfig

    def build(self) -> None:
        cfg, d, g, p, k = (
            self.cfg,
            self.inputs.obs_dim,
            self.inputs.goal_dim,
            self.actions.num_params,
            self.actions.num_actions,
        )
        streams = self.init_streams
        self.init_networks(
            critic=PopulationMLP(
                [d, g, k, p], cfg.hidden, CRITIC_OUT, streams.generators("critic")
            ).to(self.device),
            actor=PopulationMLP([d, g], cfg.hidden, k + p, streams.generators("actor")).to(
                self.device
            ),
        )

    def policy(
        self, actor: torch.nn.Module, obs: torch.Tensor, goal: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """-> scores [S, N, K] and parameters [S, N, P], both in [-1, 1]."""
        out = torch.tanh(actor(obs, goal))
        k = self.actions.num_actions
        return out[..., :k], out[..., k:]

    def greedy(self, obs: torch.Tensor, goal: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        scores, x = self.policy(self.actor, obs, goal)
        return scores.argmax(-1), x

    def critic_loss(self, b: TrainBatch) -> torch.Tensor:
        with torch.no_grad():
            scores_next, x_next = self.policy(self.actor_target, b.next_obs, b.goal)
            q_next = self.critic_target(b.next_obs, b.goal, scores_next, x_next)
            target = b.reward + self.cfg.gamma * (1.0 - b.terminated) * q_next[..., 0]
            one_hot = torch.nn.functional.one_hot(b.k, self.actions.num_actions)
            scores = 2.0 * one_hot.to(torch.float32) - 1.0
        q = self.critic(b.obs, b.goal, scores, b.x)[..., 0]
        return (q - target).pow(2).mean(1)

    def actor_loss(self, b: TrainBatch) -> torch.Tensor:
        scores_pi, x_pi = self.policy(self.actor, b.obs, b.goal)
        return -self.critic(b.obs, b.goal, scores_pi, x_pi)[..., 0].mean(1)
