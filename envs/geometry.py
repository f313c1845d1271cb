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
    # x / y components kept apart: reductions over a trailing axis of 2 are slow in NumPy.
    dx = (p1[:, 0] - p0[:, 0])[:, None]
    dy = (p1[:, 1] - p0[:, 1])[:, None]
    rx = circles[..., 0] - p0[:, 0, None]
    ry = circles[..., 1] - p0[:, 1, None]
    dd = dx * dx + dy * dy
    t = np.clip((rx * dx + ry * dy) / np.where(dd > 0.0, dd, 1.0), 0.0, 1.0)
    cx = dx * t - rx
    cy = dy * t - ry
    return np.any(cx * cx + cy * cy <= circles[..., 2] ** 2, axis=-1)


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
    rx = circles[..., 0] - p[:, 0, None]
    ry = circles[..., 1] - p[:, 1, None]
    return np.any(rx * rx + ry * ry <= (circles[..., 2] + margin) ** 2, axis=-1)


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
    dx, dy = np.cos(angles), np.sin(angles)  # [B, N]
    ox, oy = origin[:, 0, None], origin[:, 1, None]  # [B, 1]
    # Field edge: the square |p| <= half; distance to the exit along each axis.
    with np.errstate(divide="ignore", invalid="ignore"):
        tx = np.where(dx > 0, half - ox, -half - ox) / dx
        ty = np.where(dy > 0, half - oy, -half - oy) / dy
    tx = np.where(dx == 0.0, np.inf, tx)
    ty = np.where(dy == 0.0, np.inf, ty)
    best = np.clip(np.minimum(tx, ty), 0.0, None)
    if circles.shape[1]:
        # |o + t d - c|^2 = r^2 with |d| = 1: t = -q - sqrt(q^2 - c'), q = d.(o - c).
        # Discs on the leading axis ([M, B, N]): NumPy reduces a short trailing axis slowly.
        lead = np.moveaxis(circles, 1, 0)  # [M, B or 1, 3]
        rx = (origin[:, 0] - lead[..., 0])[..., None]  # [M, B, 1]
        ry = (origin[:, 1] - lead[..., 1])[..., None]
        cq = rx * rx + ry * ry - lead[..., 2, None] ** 2
        q = rx * dx + ry * dy  # [M, B, N]
        disc = q * q - cq
        ahead = (disc >= 0.0) & (q <= 0.0)
        t = np.where(ahead, -q - np.sqrt(np.maximum(disc, 0.0)), np.inf)
        t = np.where(cq <= 0.0, 0.0, t)  # origin inside the disc
        best = np.minimum(best, np.min(t, axis=0))
    if rects.shape[1]:
        direction = np.stack([dx, dy], axis=-1)
        o = np.broadcast_to(origin[:, None, :], (b, n, 2))
        flat_o = o.reshape(-1, 2)
        flat_d = direction.reshape(-1, 2)
        flat_r = np.broadcast_to(rects[:, None], (b, n, *rects.shape[1:])).reshape(b * n, -1, 4)
        t_enter, t_exit = _slab_interval(flat_o, flat_d, flat_r)
        t = np.where((t_enter <= t_exit) & (t_exit >= 0.0), np.clip(t_enter, 0.0, None), np.inf)
        best = np.minimum(best, np.min(t, axis=-1).reshape(b, n))
    return np.minimum(best, max_range)
