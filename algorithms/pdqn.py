"""P-DQN (Xiong et al. 2018, "Parametrized Deep Q-Networks Learning"), population-batched.

A Q-network ``Q(s||g, x) -> R^K`` takes every action's parameters ``x`` as input and a
deterministic actor ``x = pi(s||g)`` proposes them. Critic target (paper Algorithm 1):
``y = r + gamma (1 - terminated) max_k Q'(s'||g, pi'(s'||g))``; actor loss
``-sum_k Q(s||g, pi(s||g))`` (the sum over all K actions, as P-DQN defines it). With HER in
the replay buffer this is the paper's HER-PDQN.
"""

from __future__ import annotations

from typing import ClassVar

import torch

from algorithms.base import OffPolicyConfig
from algorithms.networks import PopulationMLP, member_generators
from algorithms.off_policy import OffPolicyAgent

CRITIC_STREAM = 0
ACTOR_STREAM = 1


class PDQN(OffPolicyAgent):
    """Population P-DQN; "HER-PDQN" is this with ``her.m > 0``."""

    Config: ClassVar[type[OffPolicyConfig]] = OffPolicyConfig

    def build(self) -> None:
        cfg, d, g, p, k = (
            self.cfg,
            self.inputs.obs_dim,
            self.inputs.goal_dim,
            self.actions.num_params,
            self.actions.num_actions,
        )
        self.init_networks(
            critic=PopulationMLP(
                [d, g, p], cfg.hidden, k, member_generators(self.seeds, CRITIC_STREAM)
            ).to(self.device),
            actor=PopulationMLP(
                [d, g], cfg.hidden, p, member_generators(self.seeds, ACTOR_STREAM)
            ).to(self.device),
        )

    def greedy(self, obs: torch.Tensor, goal: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        x = torch.tanh(self.actor(obs, goal))
        q = self.critic(obs, goal, x)
        return q.argmax(-1), x

    def train_step(self, b: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        cfg = self.cfg
        with torch.no_grad():
            x_next = torch.tanh(self.actor_target(b["next_obs"], b["goal"]))
            q_next = self.critic_target(b["next_obs"], b["goal"], x_next).amax(-1)
            target = b["reward"] + cfg.gamma * (1.0 - b["terminated"]) * q_next
        q = self.critic(b["obs"], b["goal"], b["x"]).gather(-1, b["k"].unsqueeze(-1)).squeeze(-1)
        critic_loss = (q - target).pow(2).mean(1)  # [S]
        self.gradient_step(critic_loss, self._critic_params, self.critic_opt)
        x_pi = torch.tanh(self.actor(b["obs"], b["goal"]))
        actor_loss = -self.critic(b["obs"], b["goal"], x_pi).sum(-1).mean(1)  # [S]
        self.gradient_step(actor_loss, self._actor_params, self.actor_opt)
        self.update_targets()
        return {"critic_loss": critic_loss.detach(), "actor_loss": actor_loss.detach()}
