"""The multi-UAV task's options and rules that do not depend on how its copies are held:
the config, the start circle, goal sampling and UAV-UAV collisions (docs/architecture.md
section 2). ``envs.multi_uav_nav_v0`` (the PettingZoo env) is built on them."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from envs.config import UAVNavConfig
from envs.dynamics import UAVDynamics

MAX_AGENTS = 8
MAX_GOAL_DRAWS = 10_000
"""Rejection-sampling budget per goal; a config that exhausts it cannot place its goals."""


@dataclass(frozen=True)
class MultiUAVNavConfig:
    """Options of ``multi_uav_nav_v0`` (constructor keyword arguments)."""

    n_agents: int = 3
    """Number of UAVs, 1 to 8; they are named ``uav_0`` ... ``uav_{n-1}``."""
    collision_distance: float = 5.0
    """Two flying UAVs that come this close during a step both crash (m)."""
    start_radius: float = 25.0
    """UAV ``i`` starts at angle ``2 pi i / n_agents`` on a circle of this radius around the
    centre (m), facing up (+y), at rest."""
    observation_mode: str = "full"
    """Only ``"full"``: own scaled state plus relative states of the others (Markov)."""
    crash_reward: float = -100.0
    """Reward of the step in which a UAV leaves the field or collides; it is then out.
    The default equals minus ``max_cycles``, so a crash never returns more than a timeout;
    keep ``crash_reward <= -max_cycles`` when changing ``max_cycles``."""
    field_half_size: float = 100.0
    """The field is the square [-h, h]^2 (m)."""
    goal_radius: float = 10.0
    """Radius of each target area (m)."""
    dynamics: UAVDynamics = field(default_factory=UAVDynamics)
    """UAV constants (:class:`envs.dynamics.UAVDynamics`)."""
    max_cycles: int = 100
    """Time limit (steps): every agent still flying is truncated at this step."""

    def __post_init__(self) -> None:
        if (
            not isinstance(self.n_agents, int | np.integer)
            or isinstance(self.n_agents, bool)
            or not 1 <= self.n_agents <= MAX_AGENTS
        ):
            raise ValueError(
                f"n_agents must be an integer in [1, {MAX_AGENTS}], got {self.n_agents!r}"
            )
        if self.observation_mode != "full":
            raise ValueError(
                f"observation_mode={self.observation_mode!r} is not allowed; choose one of "
                "('full',)"
            )
        if (
            not isinstance(self.max_cycles, int | np.integer)
            or isinstance(self.max_cycles, bool)
            or self.max_cycles < 1
        ):
            raise ValueError(f"max_cycles must be an integer >= 1, got {self.max_cycles!r}")
        _check_finite("collision_distance", self.collision_distance, low=0.0, strict=True)
        _check_finite("start_radius", self.start_radius, low=0.0, strict=False)
        # crash_reward, field_half_size, goal_radius and dynamics: the single env's rules.
        nav = self.nav_config()
        if self.start_radius >= nav.field_half_size:
            raise ValueError(
                f"start_radius={self.start_radius} must be smaller than "
                f"field_half_size={self.field_half_size} (the UAVs start inside the field)"
            )
        if self.n_agents > 1:
            gap = 2.0 * self.start_radius * math.sin(math.pi / self.n_agents)
            if gap <= self.collision_distance:
                raise ValueError(
                    f"start_radius={self.start_radius} puts neighbouring UAVs {gap:.3g} m apart, "
                    f"not more than collision_distance={self.collision_distance}: they would "
                    f"collide at the start; use start_radius > "
                    f"{self.collision_distance / (2.0 * math.sin(math.pi / self.n_agents)):.3g}"
                )

    def nav_config(self) -> UAVNavConfig:
        """The single-agent config with the shared options (reward rules, field, dynamics)."""
        return UAVNavConfig(
            observation_mode="full",
            crash_reward=self.crash_reward,
            field_half_size=self.field_half_size,
            goal_radius=self.goal_radius,
            dynamics=self.dynamics,
        )


def _check_finite(name: str, value: Any, *, low: float, strict: bool) -> None:
    ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    if not ok or value < low or (strict and value == low):
        need = f"a finite number {'>' if strict else '>='} {low:g}"
        raise ValueError(f"{name} must be {need}, got {value!r}")


def start_positions(cfg: MultiUAVNavConfig) -> np.ndarray:
    """float64 [N, 2]: the UAVs' start points, equally spaced on the start circle."""
    angle = 2.0 * np.pi * np.arange(cfg.n_agents) / cfg.n_agents
    return cfg.start_radius * np.stack([np.cos(angle), np.sin(angle)], axis=1)


def sample_goals(
    cfg: MultiUAVNavConfig, starts: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """float64 [N, 2]: goals uniform in the field, drawn agent after agent, each redrawn until
    its agent's start (``starts`` [N, 2]) lies outside its target area and it is more than
    ``2 goal_radius + collision_distance`` from every earlier goal."""
    n = int(cfg.n_agents)
    h, r = cfg.field_half_size, cfg.goal_radius
    min_sep = 2.0 * r + cfg.collision_distance
    goals = np.zeros((n, 2))
    for i in range(n):
        for _ in range(MAX_GOAL_DRAWS):
            goal = rng.uniform(-h, h, size=2)
            if np.hypot(*(goal - starts[i])) <= r:
                continue
            if i and np.any(np.hypot(*(goals[:i] - goal).T) <= min_sep):
                continue
            goals[i] = goal
            break
        else:
            raise RuntimeError(
                f"could not place the goal of uav_{i} in {MAX_GOAL_DRAWS} draws: {n} target "
                f"areas of radius {r} m, {min_sep} m apart, do not fit in the field of half size "
                f"{h} m; use fewer agents, a smaller goal_radius or collision_distance"
            )
    return goals


def collisions(old: np.ndarray, new: np.ndarray, distance: float) -> np.ndarray:
    """bool [L]: during the step from ``old`` to ``new`` (float64 [L, 2]) the UAV came within
    ``distance`` of another one. Both move linearly within a step, so the closest approach is
    that of their relative position along one segment: two fast UAVs cannot pass through
    each other between two positions."""
    r0x = old[None, :, 0] - old[:, None, 0]
    r0y = old[None, :, 1] - old[:, None, 1]
    dx = new[None, :, 0] - new[:, None, 0] - r0x
    dy = new[None, :, 1] - new[:, None, 1] - r0y
    dd = dx * dx + dy * dy
    s = np.clip(-(r0x * dx + r0y * dy) / np.where(dd > 0.0, dd, 1.0), 0.0, 1.0)
    cx = r0x + s * dx
    cy = r0y + s * dy
    close = cx * cx + cy * cy <= distance * distance
    np.fill_diagonal(close, False)
    return np.any(close, axis=1)
