"""P-DQN (Xiong et al. 2018, "Parametrized Deep Q-Networks Learning"), population-batched.

A Q-network ``Q(s||g, x) -> R^K`` takes every action's parameters ``x`` as input and a
deterministic actor ``x = pi(s||g)`` proposes them. Critic target (paper Algorithm 1):
``y = r + gamma (1 - terminated) max_k Q'(s'||g, pi'(s'||g))``; actor loss
``-sum_k Q(s||g, pi(s||g))`` (the sum over all K actions, as P-DQN defines it). With HER in
the replay buffer this is the paper's HER-PDQN.
"""

from __future__ import annotations

import copy
from typing import ClassVar

import torch

from algorithms.base import OffPolicyConfig, clip_grad_per_member, soft_update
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
        self.critic = PopulationMLP(
            [d, g, p], cfg.hidden, k, member_generators(self.seeds, CRITIC_STREAM)
        ).to(self.device)
        self.actor = PopulationMLP(
            [d, g], cfg.hidden, p, member_generators(self.seeds, ACTOR_STREAM)
        ).to(self.device)
        self.critic_target = copy.deepcopy(self.critic).requires_grad_(False)
        self.actor_target = copy.deepcopy(self.actor).requires_grad_(False)
        self._critic_params = list(self.critic.parameters())
        self._actor_params = list(self.actor.parameters())
        self._online = self._critic_params + self._actor_params
        self._targets = list(self.critic_target.parameters()) + list(self.actor_target.parameters())
        # foreach, not fused, Adam: CPU fused Adam rounds a tensor's vectorised body and its
        # scalar tail differently, so a member's update would depend on the population size
        # (a last-layer bias has S*K elements); foreach Adam is bitwise per member.
        self.critic_opt = torch.optim.Adam(self._critic_params, lr=cfg.lr_critic, foreach=True)
        self.actor_opt = torch.optim.Adam(self._actor_params, lr=cfg.lr_actor, foreach=True)

    def networks(self) -> dict[str, torch.nn.Module]:
        return {
            "critic": self.critic,
            "actor": self.actor,
            "critic_target": self.critic_target,
            "actor_target": self.actor_target,
        }

    def optimisers(self) -> dict[str, torch.optim.Optimizer]:
        return {"critic": self.critic_opt, "actor": self.actor_opt}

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
        self.critic_opt.zero_grad(set_to_none=True)
        critic_loss.sum().backward()  # members' losses are independent: sum = per-member grads
        clip_grad_per_member(self._critic_params, cfg.grad_clip)
        self.critic_opt.step()

        x_pi = torch.tanh(self.actor(b["obs"], b["goal"]))
        actor_loss = -self.critic(b["obs"], b["goal"], x_pi).sum(-1).mean(1)  # [S]
        # Gradients w.r.t. the actor only: no critic weight gradients to compute and discard.
        grads = torch.autograd.grad(actor_loss.sum(), self._actor_params)
        for param, grad in zip(self._actor_params, grads, strict=True):
            param.grad = grad
        clip_grad_per_member(self._actor_params, cfg.grad_clip)
        self.actor_opt.step()
        soft_update(self._targets, self._online, cfg.tau)
        return {"critic_loss": critic_loss.detach(), "actor_loss": actor_loss.detach()}
