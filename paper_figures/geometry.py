"""Geometry of a single-UAV trajectory document (``trajectories/<name>.json``): its actions,
which steps turn, the turn phases and their heading changes. Used by the trajectory
figures (:mod:`paper_figures.trajectories`) and the one-turn claim
(:mod:`paper_figures.claims`), so both count the same turns.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from typing import Any

TURN_DEG = 5.0
"""A step turns if it changes the heading by more than this; a 'turn' action with ~0 angular
acceleration holds the heading (it is how a policy flies straight at constant speed)."""


def actions(trajectory: dict[str, Any]) -> list[str]:
    """The actions of a trajectory's steps (the final end-state entry, ``k`` null, dropped)."""
    return [str(s["action"]) for s in trajectory["steps"] if s.get("k") is not None]


def turning(trajectory: dict[str, Any]) -> list[bool]:
    """Per action step: does it change the heading by more than ``TURN_DEG``?"""
    steps = trajectory["steps"]
    limit = math.radians(TURN_DEG)
    return [
        abs(math.remainder(float(b["heading"]) - float(a["heading"]), 2 * math.pi)) > limit
        for a, b in itertools.pairwise(steps)
        if a.get("k") is not None
    ]


def turn_phases(flags: Sequence[bool]) -> list[tuple[int, int]]:
    """``(start step, length)`` of each maximal run of consecutive turning steps."""
    phases: list[tuple[int, int]] = []
    for t, turns in enumerate(flags):
        if not turns:
            continue
        if phases and phases[-1][0] + phases[-1][1] == t:
            phases[-1] = (phases[-1][0], phases[-1][1] + 1)
        else:
            phases.append((t, 1))
    return phases


def heading_change(steps: Sequence[dict[str, Any]], start: int, length: int) -> float:
    """Signed heading change (rad, in [-pi, pi]) of the turn phase ``(start, length)``: from
    the heading at step ``start`` to the one after its last step."""
    before = float(steps[start]["heading"])
    after = float(steps[start + length]["heading"])
    return math.remainder(after - before, 2 * math.pi)


def phase_span(start: int, length: int) -> str:
    """``"t=3"`` for a one-step phase, ``"t=3-5"`` for a longer one."""
    return f"t={start}" if length == 1 else f"t={start}-{start + length - 1}"
