"""Collision tests and range sensing, vectorised over a batch of UAVs.

Obstacles are circles ``float64 [B or 1, M, 3]`` (centre x, centre y, radius) and axis-aligned
rectangles ``float64 [B or 1, R, 4]`` (x_min, y_min, x_max, y_max); a leading 1 broadcasts one
fixed layout over the batch. The field is the square ``[-half, half]^2``.
"""

from __future__ import annotations

import numpy as np

NO_CIRCLES = np.zeros((1, 0, 3))
NO_RECTS = np.zeros((1, 0, 4))


def outside_field(pos: np.ndarray, half: float) -> np.ndarray:
    """bool [B]: the point lies strictly outside the square field."""
    return np.any(np.abs(pos) > half, axis=-1)


def segment_hits_circles(p0: np.ndarray, p1: np.ndarray, circles: np.ndarray) -> np.ndarray:
    """bool [B]: the segment p0 -> p1 (float64 [B, 2]) touches any circle."""
    if circles.shape[1] == 0:
        return np.zeros(p0.shape[0], dtype=bool)
    centre = circles[..., :2]
    d = (p1 - p0)[:, None, :]
    rel = centre - p0[:, None, :]
    dd = np.sum(d * d, axis=-1)
    t = np.clip(np.sum(rel * d, axis=-1) / np.where(dd > 0.0, dd, 1.0), 0.0, 1.0)
    closest = d * t[..., None] - rel
    return np.any(np.sum(closest * closest, axis=-1) <= circles[..., 2] ** 2, axis=-1)


def segment_hits_rects(p0: np.ndarray, p1: np.ndarray, rects: np.ndarray) -> np.ndarray:
    """bool [B]: the segment p0 -> p1 (float64 [B, 2]) touches any rectangle (slab test)."""
    if rects.shape[1] == 0:
        return np.zeros(p0.shape[0], dtype=bool)
    t_enter, t_exit = _slab_interval(p0, p1 - p0, rects)
    return np.any((t_enter <= t_exit) & (t_exit >= 0.0) & (t_enter <= 1.0), axis=-1)


def points_in_circles(p: np.ndarray, circles: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """bool [B]: the point lies within ``margin`` of any circle."""
    if circles.shape[1] == 0:
        return np.zeros(p.shape[0], dtype=bool)
    rel = circles[..., :2] - p[:, None, :]
    return np.any(np.sum(rel * rel, axis=-1) <= (circles[..., 2] + margin) ** 2, axis=-1)


def points_in_rects(p: np.ndarray, rects: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """bool [B]: the point lies within ``margin`` of any rectangle (box distance)."""
    if rects.shape[1] == 0:
        return np.zeros(p.shape[0], dtype=bool)
    x, y = p[:, None, 0], p[:, None, 1]
    inside = (
        (x >= rects[..., 0] - margin)
        & (x <= rects[..., 2] + margin)
        & (y >= rects[..., 1] - margin)
        & (y <= rects[..., 3] + margin)
    )
    return np.any(inside, axis=-1)


def _slab_interval(
    origin: np.ndarray, direction: np.ndarray, rects: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Ray parameters [B, R] where origin + t * direction enters and leaves each rectangle."""
    o = origin[:, None, :]
    d = direction[:, None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / d
        t1 = (rects[..., 0:2] - o) * inv
        t2 = (rects[..., 2:4] - o) * inv
    # A zero direction component: inside the slab -> (-inf, inf), outside -> empty.
    lo_bound, hi_bound = rects[..., 0:2], rects[..., 2:4]
    parallel = d == 0.0
    in_slab = (o >= lo_bound) & (o <= hi_bound)
    t_lo = np.where(parallel, np.where(in_slab, -np.inf, np.inf), np.minimum(t1, t2))
    t_hi = np.where(parallel, np.where(in_slab, np.inf, -np.inf), np.maximum(t1, t2))
    return np.max(t_lo, axis=-1), np.min(t_hi, axis=-1)


def ray_ranges(
    origin: np.ndarray,
    angles: np.ndarray,
    circles: np.ndarray,
    rects: np.ndarray,
    half: float,
    max_range: float,
) -> np.ndarray:
    """float64 [B, N]: distance along each beam to the first obstacle or field edge.

    Args:
        origin: float64 [B, 2] beam origins.
        angles: float64 [B, N] absolute beam directions (rad).
        max_range: readings are clipped to this value.
    """
    b, n = angles.shape
    direction = np.stack([np.cos(angles), np.sin(angles)], axis=-1)  # [B, N, 2]
    o = np.broadcast_to(origin[:, None, :], (b, n, 2))
    # Field edge: the square is the set |p| <= half; exit distance along each axis.
    with np.errstate(divide="ignore", invalid="ignore"):
        to_edge = np.where(direction > 0, (half - o) / direction, (-half - o) / direction)
    to_edge = np.where(direction == 0.0, np.inf, to_edge)
    best = np.clip(np.min(to_edge, axis=-1), 0.0, None)
    if circles.shape[1]:
        # |o + t d - c|^2 = r^2 with |d| = 1: t = -b' - sqrt(b'^2 - c'), b' = d.(o - c).
        rel = o[:, :, None, :] - circles[:, None, :, :2]  # [B, N, M, 2]
        bq = np.sum(rel * direction[:, :, None, :], axis=-1)
        cq = np.sum(rel * rel, axis=-1) - circles[:, None, :, 2] ** 2
        disc = bq * bq - cq
        with np.errstate(invalid="ignore"):
            t = -bq - np.sqrt(disc)
        t = np.where(cq <= 0.0, 0.0, t)  # origin inside a circle
        t = np.where((disc >= 0.0) & (t >= 0.0), t, np.inf)
        best = np.minimum(best, np.min(t, axis=-1))
    if rects.shape[1]:
        flat_o = o.reshape(-1, 2)
        flat_d = direction.reshape(-1, 2)
        flat_r = np.broadcast_to(rects[:, None], (b, n, *rects.shape[1:])).reshape(b * n, -1, 4)
        t_enter, t_exit = _slab_interval(flat_o, flat_d, flat_r)
        t = np.where((t_enter <= t_exit) & (t_exit >= 0.0), np.clip(t_enter, 0.0, None), np.inf)
        best = np.minimum(best, np.min(t, axis=-1).reshape(b, n))
    return np.minimum(best, max_range)
