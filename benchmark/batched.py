"""Batched envs: what the one stepping loop (:mod:`benchmark.episodes`) steps
(docs/architecture.md section 4).

A batched env holds ``copies`` independent env copies with ``agents`` UAV slots each, so
``B = copies * agents`` slots step in one call; copy ``i`` is reset with its own seed. Slots
are ordered copy-major (slot ``i * agents + j`` is UAV ``j`` of copy ``i``), and copies are
member-major (copy ``s * C + c`` is copy ``c`` of member ``s``), so reshaping a slot array to
``[S, C * agents]`` gives each member's slots, the ``E`` axis of the algorithms.

- :class:`SingleAgentEnvs`: a registered single-agent env's native vector env (one slot per
  copy).
- :class:`MultiAgentEnvs`: ``multi_uav_nav_v0`` presented as a batched env through its native
  vector env (``envs.multi_uav_vector``): each UAV is a slot, so a parameter-shared
  population flies every UAV of its copies with one network (independent learners; each
  UAV's trajectory is stored as its own episode, and HER relabels a UAV's goal with positions
  that UAV reached). UAVs that finished (goal or crash) are not stepped; their slots report
  nothing (reward 0, flags False, their last observation) until every UAV of the copy is done.

``step`` takes the hybrid action in the env's units, ``(k int64 [B], (x_turn [B, 1],
x_forward [B, 1]))``, and returns ``(obs, reward, terminated, truncated, info)`` with arrays
``[B, ...]`` and ``info`` holding bool ``[B]`` flags ``is_success`` and ``crashed`` (and
``collided`` for the multi-UAV env). Slots whose episode has ended report anything: the loop
masks them.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol

import gymnasium as gym
import numpy as np
from gymnasium import spaces

import envs
from algorithms.base import GoalFunctions, HybridActionSpec

MULTI_AGENT_ENVS = ("multi_uav_nav_v0",)
"""PettingZoo envs a run may name; they are trained through :class:`MultiAgentEnvs`."""

Obs = dict[str, np.ndarray]
Step = tuple[Obs, np.ndarray, np.ndarray, np.ndarray, dict[str, np.ndarray]]


class BatchedEnv(Protocol):
    copies: int
    agents: int
    horizon: int
    """The time limit: every episode has ended after this many steps."""
    actions: HybridActionSpec

    def reset(self, seeds: Sequence[int]) -> Obs:
        """Start an episode in every copy (copy ``i`` seeded ``seeds[i]``); obs [B, ...]."""
        ...

    def step(self, action: tuple[np.ndarray, tuple[np.ndarray, ...]]) -> Step: ...

    def spaces(self) -> tuple[spaces.Space, spaces.Space]:
        """One slot's observation and action space."""
        ...

    def goal_functions(self) -> GoalFunctions: ...

    def close(self) -> None: ...


class SingleAgentEnvs:
    """``copies`` copies of a registered single-agent env, one vector env."""

    agents = 1

    def __init__(self, env_id: str, copies: int, env_options: dict[str, Any]) -> None:
        self.copies = copies
        self.vec = gym.make_vec(
            env_id, num_envs=copies, vectorization_mode="vector_entry_point", **env_options
        )
        self.task = self.vec.unwrapped.task
        self.horizon = int(self.vec.unwrapped.max_episode_steps)
        self.actions = HybridActionSpec(self.vec.single_action_space)

    def reset(self, seeds: Sequence[int], goals: np.ndarray | None = None) -> Obs:
        """As :class:`BatchedEnv`; ``goals`` (float [copies, 2], optional) replaces the drawn
        goals (the env has no goal option: its goal is part of the seeded draw)."""
        obs, _ = self.vec.reset(seed=[int(s) for s in seeds])
        if goals is not None:
            self.task.goal[:] = np.asarray(goals, dtype=np.float64)
            obs = self.task.observe()
        return obs

    def step(self, action: tuple[np.ndarray, tuple[np.ndarray, ...]]) -> Step:
        obs, reward, terminated, truncated, info = self.vec.step(action)
        return obs, reward, terminated, truncated, info

    def spaces(self) -> tuple[spaces.Space, spaces.Space]:
        return self.vec.single_observation_space, self.vec.single_action_space

    def goal_functions(self) -> GoalFunctions:
        return GoalFunctions(self.vec.compute_reward, self.vec.compute_terminated)

    def close(self) -> None:
        self.vec.close()


class MultiAgentEnvs:
    """``copies`` copies of ``multi_uav_nav_v0``, every UAV a slot: a thin adapter over the
    native vector env :class:`envs.multi_uav_vector.MultiUAVNavVectorEnv` (copy ``i`` is the
    PettingZoo env seeded ``seeds[i]``, bit for bit). ``task`` holds every slot's UAV state
    (copy ``c``'s UAVs are rows ``c * agents ... c * agents + agents - 1``)."""

    def __init__(self, copies: int, env_options: dict[str, Any]) -> None:
        from envs.multi_uav_vector import MultiUAVNavVectorEnv

        self.copies = copies
        self.vec = MultiUAVNavVectorEnv(copies, **env_options)
        self.task = self.vec.task
        self.config = self.vec.config
        self.names = list(self.vec.possible_agents)
        self.agents = self.vec.n_agents
        self.horizon = self.vec.max_cycles
        self.actions = HybridActionSpec(self.vec.single_action_space)

    def reset(self, seeds: Sequence[int]) -> Obs:
        obs, _ = self.vec.reset(seed=[int(s) for s in seeds])
        return obs

    def step(self, action: tuple[np.ndarray, tuple[np.ndarray, ...]]) -> Step:
        obs, reward, terminated, truncated, info = self.vec.step(action)
        # float32 rewards, as this adapter has always returned (the replay buffer's dtype).
        return obs, reward.astype(np.float32), terminated, truncated, info

    def spaces(self) -> tuple[spaces.Space, spaces.Space]:
        return self.vec.single_observation_space, self.vec.single_action_space

    def goal_functions(self) -> GoalFunctions:
        return GoalFunctions(self.vec.compute_reward, self.vec.compute_terminated)

    def close(self) -> None:
        self.vec.close()


def make_envs(env_id: str, copies: int, env_options: dict[str, Any]) -> BatchedEnv:
    """The batched env of ``copies`` copies of ``env_id`` (single-agent or multi-UAV)."""
    if env_id in MULTI_AGENT_ENVS:
        return MultiAgentEnvs(copies, env_options)
    if env_id in envs.ENV_IDS:
        return SingleAgentEnvs(env_id, copies, env_options)
    raise ValueError(f"unknown env {env_id!r}; allowed: {[*envs.ENV_IDS, *MULTI_AGENT_ENVS]}")
