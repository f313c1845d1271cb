"""UAV kinematics as pure, vectorised NumPy functions over a batch of UAVs.

A UAV is a point with a heading that always moves along that heading (paper section III.A).
State per UAV: position ``pos`` float64 [B, 2] (m), heading ``heading`` float64 [B] (rad, 0 = +x,
counter-clockwise), ``speed`` float64 [B] (m/s, >= 0) and ``turn_rate`` float64 [B] (rad/s).

Two discrete actions, each with one real-valued parameter:

* ``TURN`` (k = 0), parameter: angular acceleration in rad/s^2. The turn rate integrates it and
  is clipped to ``max_turn_rate``; the heading integrates the turn rate. Speed is kept.
* ``FORWARD`` (k = 1), parameter: acceleration in m/s^2 (negative brakes). Speed integrates it
  and is clipped to ``[0, max_speed]``. The attitude controller holds the heading while flying
  forward, so the turn rate is reset to 0 (this is what makes "one turn, then straight" of the
  paper's Fig. 5 possible).

Both actions then move the UAV by ``speed * dt`` along the new heading (semi-implicit Euler).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

TURN = 0
FORWARD = 1
ACTION_NAMES = ("turn", "forward")


@dataclass(frozen=True)
class UAVDynamics:
    """Constants of the UAV model. Defaults give the v0 envs' scale (see docs/envs.md)."""

    dt: float = 1.0
    """Duration of one step (s)."""
    max_speed: float = 3.0
    """Speed bound (m/s)."""
    max_acceleration: float = 1.0
    """Bound of the forward action's parameter (m/s^2)."""
    max_turn_rate: float = math.pi / 2
    """Turn-rate bound (rad/s): one turn step from rest rotates the heading by at most 90 deg."""
    max_angular_acceleration: float = math.pi / 2
    """Bound of the turn action's parameter (rad/s^2)."""

    def __post_init__(self) -> None:
        for name in (
            "dt",
            "max_speed",
            "max_acceleration",
            "max_turn_rate",
            "max_angular_acceleration",
        ):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ValueError(f"UAVDynamics.{name} must be a finite number > 0, got {value!r}")

    @property
    def parameter_bounds(self) -> tuple[float, float]:
        """Upper bound of each action's parameter, indexed by action (turn, forward)."""
        return (self.max_angular_acceleration, self.max_acceleration)

    @property
    def max_step_length(self) -> float:
        """Longest distance covered in one step (m)."""
        return self.max_speed * self.dt


def wrap_angle(angle: np.ndarray) -> np.ndarray:
    """Wrap angles to [-pi, pi)."""
    return np.remainder(angle + np.pi, 2.0 * np.pi) - np.pi


def step_uav(
    pos: np.ndarray,
    heading: np.ndarray,
    speed: np.ndarray,
    turn_rate: np.ndarray,
    k: np.ndarray,
    param: np.ndarray,
    dyn: UAVDynamics,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Advance a batch of UAVs by one step.

    Args:
        pos: float64 [B, 2]; heading, speed, turn_rate: float64 [B].
        k: int64 [B], ``TURN`` or ``FORWARD``.
        param: float64 [B], the chosen action's parameter in real units, already validated.

    Returns:
        New ``(pos, heading, speed, turn_rate)``; the inputs are not modified.
    """
    turning = k == TURN
    dt = dyn.dt
    new_turn_rate = np.where(
        turning, np.clip(turn_rate + param * dt, -dyn.max_turn_rate, dyn.max_turn_rate), 0.0
    )
    new_heading = wrap_angle(heading + new_turn_rate * dt)
    new_speed = np.where(turning, speed, np.clip(speed + param * dt, 0.0, dyn.max_speed))
    step = new_speed * dt
    new_pos = np.empty_like(pos)
    new_pos[:, 0] = pos[:, 0] + step * np.cos(new_heading)
    new_pos[:, 1] = pos[:, 1] + step * np.sin(new_heading)
    return new_pos, new_heading, new_speed, new_turn_rate
