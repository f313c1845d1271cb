"""The ``reset(seed=..., options=...)`` arguments of the suite's native vector envs, read in
one place: which copies reset, and their generators reseeded."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.utils import seeding


def copies_to_reset(
    num_envs: int,
    seed: int | list[int | None] | None,
    options: dict[str, Any] | None,
    needs_reset: bool,
    rngs: list[np.random.Generator],
) -> np.ndarray:
    """The indices (int64) of the copies this reset resets: every copy, or those of
    ``options["reset_mask"]`` (a bool array of shape ``(num_envs,)``; the first reset must
    reset all). Their generators in ``rngs`` are reseeded in place from ``seed`` (None,
    an int ``s`` for seeds ``s, s+1, ...``, or one seed or None per copy); a copy given no
    seed keeps its generator, except at the first reset. ValueError names a bad argument."""
    if seed is None:
        seeds: list[int | None] = [None] * num_envs
    elif isinstance(seed, int | np.integer) and not isinstance(seed, bool):
        seeds = [int(seed) + i for i in range(num_envs)]
    else:
        seeds = list(seed)
        if len(seeds) != num_envs:
            raise ValueError(
                f"seed must be None, an int or a list of {num_envs} seeds; "
                f"got a list of length {len(seeds)}"
            )
    mask = np.ones(num_envs, dtype=bool)
    if options is not None and "reset_mask" in options:
        mask = options["reset_mask"]
        if not (
            isinstance(mask, np.ndarray) and mask.dtype == np.bool_ and mask.shape == (num_envs,)
        ):
            raise ValueError(
                f"options['reset_mask'] must be a bool ndarray of shape ({num_envs},), got {mask!r}"
            )
        if needs_reset and not mask.all():
            raise ValueError("the first reset must reset every env (reset_mask all True)")
    idx = np.flatnonzero(mask)
    for i in idx.tolist():
        if seeds[i] is not None or needs_reset:
            rngs[i], _ = seeding.np_random(seeds[i])
    return idx
