"""MP-DQN (Bester, James & Konidaris 2019, "Multi-Pass Q-Networks for Deep Reinforcement
Learning with Parameterised Action Spaces"), population-batched.

The same networks as P-DQN (:mod:`algorithms.pdqn`): an actor ``x = pi(s||g)`` proposing every
action's parameters and a critic ``Q(s||g, x) -> R^K``. P-DQN feeds the critic all parameters
at once, so ``Q_k`` depends on (and its gradient flows into) the parameters of other actions
``j != k``. MP-DQN evaluates the critic ``K`` times: pass ``j`` gets ``x`` with only action
``j``'s parameters kept (the others zeroed, :meth:`HybridActionSpec.action_mask`), and ``Q_j``
is read from pass ``j``'s ``j``-th output. The ``K`` passes are one batched forward: the batch
is expanded to ``[S, N*K, ...]`` and the diagonal of the ``[S, N, K, K]`` output is taken.

Only the ``q_values`` hook differs from P-DQN: target, losses and greedy action are P-DQN's
with the multi-pass Q.
"""

from __future__ import annotations

from typing import ClassVar

import torch

from algorithms.base import OffPolicyConfig
from algorithms.pdqn import PDQN


class MPDQN(PDQN):
    """Population MP-DQN; the networks, streams and optimisers are P-DQN's."""

    Config: ClassVar[type[OffPolicyConfig]] = OffPolicyConfig

    def build(self) -> None:
        super().build()
        # float [K, P]: row j keeps action j's parameters.
        self._mask = torch.as_tensor(
            self.actions.action_mask(), dtype=torch.float32, device=self.device
        )

    def q_values(
        self, critic: torch.nn.Module, obs: torch.Tensor, goal: torch.Tensor, x: torch.Tensor
    ) -> torch.Tensor:
        """float32 [S, N, D], [S, N, G], [S, N, P] -> Q [S, N, K], one forward of N*K rows."""
        s, n, d = obs.shape
        k = self.actions.num_actions
        obs_k = obs.unsqueeze(2).expand(s, n, k, d).reshape(s, n * k, d)
        goal_k = goal.unsqueeze(2).expand(s, n, k, goal.shape[-1]).reshape(s, n * k, -1)
        x_k = (x.unsqueeze(2) * self._mask).reshape(s, n * k, -1)  # pass j: only x_j kept
        q = critic(obs_k, goal_k, x_k).view(s, n, k, k)  # [..., pass j, output i]
        return torch.diagonal(q, dim1=-2, dim2=-1)  # Q_j from pass j's j-th output
