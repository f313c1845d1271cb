"""Scripted reference controllers: the ceiling that later tables normalise scores against.

:class:`ScriptedController` flies every copy of a :class:`envs.task.NavTask` with privileged
knowledge of its state, goal and obstacles: turn to face the target point in as few turn
steps as the turn-rate bound allows, then accelerate at full power. On envs with obstacles the
target point is a look-ahead point on a shortest path through a grid whose cells near an
obstacle or the field edge are blocked (Dijkstra from the goal, ``scipy.sparse.csgraph``).

:func:`random_actions` draws the uniform random policy, the floor of the same tables. Both are
played on every env by :mod:`benchmark.references` (``python -m benchmark references``).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.ndimage import distance_transform_edt
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from envs import geometry
from envs.dynamics import FORWARD, TURN, wrap_angle
from envs.task import NavTask

NO_PREDECESSOR = -9999  # scipy's marker for "no predecessor"


class GridPlanner:
    """Shortest paths on an 8-connected grid over the field, avoiding inflated obstacles."""

    def __init__(self, half: float, resolution: float, margin: float, edge_margin: float) -> None:
        self.half = half
        self.n = math.ceil(2.0 * half / resolution)
        centres = -half + (np.arange(self.n) + 0.5) * (2.0 * half / self.n)
        gx, gy = np.meshgrid(centres, centres, indexing="ij")
        self.points = np.stack([gx.ravel(), gy.ravel()], axis=1)  # cell i*n + j
        self.margin = margin
        self.edge_margin = edge_margin

    def cell_of(self, pos: np.ndarray) -> np.ndarray:
        """int64 [B] the grid cell of each position (clipped into the grid)."""
        ij = np.floor((pos + self.half) / (2.0 * self.half) * self.n).astype(np.int64)
        ij = np.clip(ij, 0, self.n - 1)
        return ij[:, 0] * self.n + ij[:, 1]

    def plan(self, circles: np.ndarray, rects: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """int64 [cells]: the next cell towards ``goal`` from each cell (the goal cell maps to
        itself). A cell with no path (blocked, or cut off) maps to the nearest cell that has
        one, so a UAV that drifted into an obstacle's margin steers back out."""
        pts = self.points
        blocked = (
            geometry.points_in_circles(pts, circles[None], margin=self.margin)
            | geometry.points_in_rects(pts, rects[None], margin=self.margin)
            | np.any(np.abs(pts) > self.half - self.edge_margin, axis=1)
        )
        goal_cell = int(self.cell_of(goal[None])[0])
        blocked[goal_cell] = False
        n = self.n
        free = ~blocked
        i, j = np.divmod(np.arange(n * n), n)
        rows, cols, weights = [], [], []
        for di, dj in ((1, 0), (0, 1), (1, 1), (1, -1)):  # each undirected edge once
            i2, j2 = i + di, j + dj
            ok = (i2 < n) & (j2 >= 0) & (j2 < n)
            src = np.flatnonzero(ok)
            dst = i2[ok] * n + j2[ok]
            keep = free[src] & free[dst]
            rows.append(src[keep])
            cols.append(dst[keep])
            weights.append(np.full(int(keep.sum()), math.hypot(di, dj)))
        r, c, w = np.concatenate(rows), np.concatenate(cols), np.concatenate(weights)
        graph = coo_matrix((w, (r, c)), shape=(n * n, n * n)).tocsr()
        _, pred = dijkstra(graph, directed=False, indices=goal_cell, return_predecessors=True)
        pred = pred.astype(np.int64)
        pred[goal_cell] = goal_cell
        no_path = (pred == NO_PREDECESSOR).reshape(n, n)
        _, (ni, nj) = distance_transform_edt(no_path, return_indices=True)
        nearest = (ni * n + nj).ravel()
        return np.where(pred == NO_PREDECESSOR, nearest, pred)


class ScriptedController:
    """Turn-then-accelerate controller for all copies of a task (privileged information).

    Args:
        task: the task to fly (``env.unwrapped.task`` of a single or vector env).
        plan: follow grid shortest paths around obstacles; default: only if the task has any.
        resolution: grid cell size (m); margin: clearance kept from obstacles (m).
        lookahead: distance along the path of the point steered at (m).
    """

    def __init__(
        self,
        task: NavTask,
        *,
        plan: bool | None = None,
        resolution: float = 2.0,
        margin: float = 4.0,
        lookahead: float = 24.0,
        sight_margin: float = 3.0,
    ) -> None:
        self.task = task
        has_obstacles = task.circles.shape[1] > 0 or task.rects.shape[1] > 0
        self.plan = has_obstacles if plan is None else plan
        self.planner = GridPlanner(task.cfg.field_half_size, resolution, margin, 1.0)
        self.sight_margin = sight_margin
        self.look_cells = max(1, round(lookahead / resolution))
        self._next = np.zeros((task.num, self.planner.n**2), dtype=np.int64)
        self._planned_goal = np.full((task.num, 2), np.nan)

    def _replan(self, active: np.ndarray | None) -> None:
        t = self.task
        stale = np.any(t.goal != self._planned_goal, axis=1)
        if active is not None:
            stale &= active
        stale = np.flatnonzero(stale)
        for i in stale.tolist():
            self._next[i] = self.planner.plan(*t.layout(i), t.goal[i])
            self._planned_goal[i] = t.goal[i]

    def target_points(self, active: np.ndarray | None = None) -> np.ndarray:
        """float64 [B, 2] the point each copy steers at; paths are planned for new goals of the
        ``active`` copies (bool [B], default all)."""
        t = self.task
        if not self.plan:
            return t.goal.copy()
        self._replan(active)
        cell = self.planner.cell_of(t.pos)
        rows = np.arange(t.num)
        # Steer at the farthest point up to `lookahead` along the path that is in line of
        # sight (clear of obstacles grown by `sight_margin`): no cutting corners.
        circles, rects = _inflate(t.circles, t.rects, self.sight_margin)
        candidates = []
        for _ in range(self.look_cells):
            cell = self._next[rows, cell]
            candidates.append(cell)
        target = self.planner.points[candidates[0]]  # the next cell if nothing is in sight
        seen = np.zeros(t.num, dtype=bool)
        for cell in reversed(candidates[1:]):
            point = self.planner.points[cell]
            clear = ~(
                geometry.segment_hits_circles(t.pos, point, circles)
                | geometry.segment_hits_rects(t.pos, point, rects)
            )
            pick = clear & ~seen
            target[pick] = point[pick]
            seen |= pick
        # The goal itself when it is in line of sight.
        goal_clear = ~(
            geometry.segment_hits_circles(t.pos, t.goal, circles)
            | geometry.segment_hits_rects(t.pos, t.goal, rects)
        )
        target[goal_clear] = t.goal[goal_clear]
        return target

    def act(
        self, active: np.ndarray | None = None
    ) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
        """Hybrid actions for every copy: ``k`` int64 [B] and (x_turn, x_forward) float32
        [B, 1] in real units, ready for a vector env's ``step``. Copies outside ``active`` get
        a valid action but no new plan (their episode is over)."""
        t, dyn = self.task, self.task.dyn
        target = self.target_points(active)
        delta = target - t.pos
        dist = np.hypot(delta[:, 0], delta[:, 1])
        error = wrap_angle(np.arctan2(delta[:, 1], delta[:, 0]) - t.heading)
        # Turn when the heading error would make us miss the target area at this range.
        # Turning keeps the speed, so at full speed (or on the way round an obstacle) any
        # error worth a turn is corrected; while accelerating to the goal, a small one is kept.
        tolerance = np.clip(np.arctan2(0.4 * t.cfg.goal_radius, dist), 0.02, 0.35)
        detour = np.any(target != t.goal, axis=1)
        tolerance = np.where(detour | (t.speed >= dyn.max_speed), 0.02, tolerance)
        turn = np.abs(error) > tolerance
        wanted_rate = np.clip(error / dyn.dt, -dyn.max_turn_rate, dyn.max_turn_rate)
        alpha = np.clip(
            (wanted_rate - t.turn_rate) / dyn.dt,
            -dyn.max_angular_acceleration,
            dyn.max_angular_acceleration,
        )
        accel = np.full(t.num, dyn.max_acceleration)
        if t.cfg.require_stop:
            to_goal = np.hypot(*(t.goal - t.pos).T)
            braking = to_goal < t.cfg.goal_radius + t.speed**2 / (2 * dyn.max_acceleration)
            accel = np.where(braking, -dyn.max_acceleration, accel)
        k = np.where(turn, TURN, FORWARD).astype(np.int64)
        x_turn = np.where(turn, alpha, 0.0).astype(np.float32)[:, None]
        x_fwd = accel.astype(np.float32)[:, None]
        return k, (x_turn, x_fwd)


def _inflate(circles: np.ndarray, rects: np.ndarray, m: float) -> tuple[np.ndarray, np.ndarray]:
    grown_c = circles.copy()
    grown_c[..., 2] += m
    grown_r = rects + np.array([-m, -m, m, m])
    return grown_c, grown_r


def random_actions(
    rng: np.random.Generator, num: int, bounds: tuple[float, float]
) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """Uniform random hybrid actions for ``num`` copies: k uniform, parameters uniform."""
    k = rng.integers(0, 2, size=num, dtype=np.int64)
    x = [
        rng.uniform(-b, b, size=(num, 1)).astype(np.float32).clip(-np.float32(b), np.float32(b))
        for b in bounds
    ]
    return k, (x[0], x[1])
