"""Plain-NumPy raster drawing of one copy of a navigation task (no display needed).

``"human"`` mode shows the same frame with matplotlib, imported only when a window is asked for.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np

BACKGROUND = (255, 255, 255)
OUTSIDE = (235, 235, 235)
OBSTACLE = (110, 110, 110)
TARGET = (170, 225, 170)
GOAL = (0, 120, 0)
TRAIL = (40, 90, 220)
UAV = (220, 40, 40)
HEADING = (0, 150, 0)


class Canvas:
    """A square RGB frame mapping world coordinates ``[-extent, extent]^2`` to pixels."""

    def __init__(self, size: int, extent: float) -> None:
        self.size = size
        self.extent = extent
        self.frame = np.empty((size, size, 3), dtype=np.uint8)
        centres = (np.arange(size) + 0.5) / size * 2.0 * extent - extent
        self.x = centres[None, :]
        self.y = centres[::-1, None]  # row 0 is the top of the field

    def fill(self, colour: Sequence[int]) -> None:
        self.frame[:] = colour

    def disk(self, cx: float, cy: float, r: float, colour: Sequence[int]) -> None:
        mask = (self.x - cx) ** 2 + (self.y - cy) ** 2 <= r * r
        self.frame[mask] = colour

    def rect(self, x0: float, y0: float, x1: float, y1: float, colour: Sequence[int]) -> None:
        mask = (self.x >= x0) & (self.x <= x1) & (self.y >= y0) & (self.y <= y1)
        self.frame[mask] = colour

    def line(self, p0: np.ndarray, p1: np.ndarray, width: float, colour: Sequence[int]) -> None:
        d = p1 - p0
        dd = float(d @ d)
        t = ((self.x - p0[0]) * d[0] + (self.y - p0[1]) * d[1]) / (dd if dd > 0 else 1.0)
        t = np.clip(t, 0.0, 1.0)
        mask = (self.x - p0[0] - t * d[0]) ** 2 + (self.y - p0[1] - t * d[1]) ** 2 <= width**2
        self.frame[mask] = colour


def draw_frame(
    *,
    half: float,
    goal: np.ndarray,
    goal_radius: float,
    pos: np.ndarray,
    heading: float,
    circles: np.ndarray,
    rects: np.ndarray,
    trail: Sequence[np.ndarray] = (),
    others: Sequence[np.ndarray] = (),
    size: int = 400,
) -> np.ndarray:
    """uint8 [size, size, 3] picture: field, obstacles, target area, trail, UAV and heading."""
    extent = half * 1.05
    c = Canvas(size, extent)
    c.fill(OUTSIDE)
    c.rect(-half, -half, half, half, BACKGROUND)
    for x, y, r in circles:
        c.disk(x, y, r, OBSTACLE)
    for x0, y0, x1, y1 in rects:
        c.rect(x0, y0, x1, y1, OBSTACLE)
    c.disk(goal[0], goal[1], goal_radius, TARGET)
    c.disk(goal[0], goal[1], extent * 0.012, GOAL)
    px = 2.0 * extent / size
    for a, b in itertools.pairwise(trail):
        c.line(a, b, 0.8 * px, TRAIL)
    for other in others:
        c.disk(other[0], other[1], extent * 0.02, (150, 60, 160))
    tip = pos + extent * 0.06 * np.array([np.cos(heading), np.sin(heading)])
    c.line(pos, tip, 1.2 * px, HEADING)
    c.disk(pos[0], pos[1], extent * 0.02, UAV)
    return c.frame


class HumanWindow:
    """A matplotlib window showing frames; created on the first ``show``."""

    def __init__(self, title: str, fps: int) -> None:
        self.title = title
        self.fps = fps
        self._fig = None
        self._image = None

    def show(self, frame: np.ndarray) -> None:
        import matplotlib.pyplot as plt

        if self._fig is None:
            plt.ion()
            self._fig, ax = plt.subplots(figsize=(5, 5))
            ax.set_axis_off()
            ax.set_title(self.title)
            self._image = ax.imshow(frame)
        else:
            self._image.set_data(frame)
        self._fig.canvas.draw_idle()
        plt.pause(1.0 / self.fps)

    def close(self) -> None:
        if self._fig is not None:
            import matplotlib.pyplot as plt

            plt.close(self._fig)
            self._fig = None


# One colour per agent (UAV and goal); target areas are a light tint of it.
PALETTE = (
    (220, 40, 40),
    (40, 90, 220),
    (0, 150, 0),
    (230, 140, 0),
    (150, 60, 160),
    (0, 160, 170),
    (200, 60, 130),
    (120, 100, 40),
)
LANDED = (160, 160, 160)
CRASHED = (40, 40, 40)


def draw_multi_frame(
    half: float,
    goal_radius: float,
    goals: np.ndarray,
    pos: np.ndarray,
    heading: np.ndarray,
    trails: list[list[np.ndarray]],
    alive: np.ndarray,
    success: np.ndarray,
    size: int = 400,
) -> np.ndarray:
    """uint8 [size, size, 3] of the multi-UAV env: field, target areas, trails, UAVs (one
    colour per agent; landed UAVs grey, crashed ones black)."""
    n = len(pos)
    extent = half * 1.05
    px = 2.0 * extent / size
    c = Canvas(size, extent)
    c.fill(OUTSIDE)
    c.rect(-half, -half, half, half, BACKGROUND)
    colours = [PALETTE[i % len(PALETTE)] for i in range(n)]
    for i, colour in enumerate(colours):
        tint = tuple(int(255 - 0.3 * (255 - v)) for v in colour)
        c.disk(goals[i, 0], goals[i, 1], goal_radius, tint)
    for i, colour in enumerate(colours):
        c.disk(goals[i, 0], goals[i, 1], extent * 0.012, colour)
        for a, b in itertools.pairwise(trails[i]):
            c.line(a, b, 0.8 * px, colour)
    for i, colour in enumerate(colours):
        body = colour if alive[i] else LANDED if success[i] else CRASHED
        tip = pos[i] + extent * 0.06 * np.array([np.cos(heading[i]), np.sin(heading[i])])
        c.line(pos[i], tip, 1.2 * px, body)
        c.disk(pos[i][0], pos[i][1], extent * 0.02, body)
    return c.frame
