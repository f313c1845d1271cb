"""Action wrappers that turn a hybrid (parameterised) action space into a standard one.

Every PAMDP-Bench env has the action space
``Tuple((Discrete(K), Tuple((Box_0, ..., Box_{K-1}))))`` (action ``k`` uses only ``Box_k``).
These wrappers let off-the-shelf agents run on it:

* :class:`DiscretisedActions`: ``Discrete(sum_k bins**dim_k)``, one index per grid point of
  each action's parameter Box (the classic DQN baseline on parameterised-action tasks).
* :class:`ContinuousRelaxation`: ``Box(-1, 1, (K + P,))``, per-action scores followed by all
  parameters (Hausknecht & Stone 2016, "Deep reinforcement learning in parameterized action
  space", ICLR).

Both forward the goal-env methods (``compute_reward``, ``compute_terminated``,
``compute_truncated``), because Gymnasium 1.x wrappers do not forward unknown attributes and
goal-relabelling libraries (e.g. Stable-Baselines3's ``HerReplayBuffer``) call them on the
outermost env.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

__all__ = ["ContinuousRelaxation", "DiscretisedActions"]

HybridAction = tuple[np.int64, tuple[np.ndarray, ...]]

# Slack on the [-1, 1] bound of ContinuousRelaxation: a few float32 ulps, so that a score or
# parameter rescaled in float32 by an agent is not rejected for rounding (values are clipped).
BOUND_TOLERANCE = 1e-6


def _hybrid_parts(space: gym.Space) -> tuple[spaces.Discrete, tuple[spaces.Box, ...]]:
    """Check that ``space`` is ``Tuple((Discrete(K), Tuple((Box_0, ..., Box_{K-1}))))`` with
    bounded floating-point Boxes; return the Discrete and the Boxes.

    Raises TypeError if a part has the wrong type, ValueError if the structure is wrong.
    """
    expected = "Tuple((Discrete(K), Tuple((Box_0, ..., Box_{K-1}))))"
    if not isinstance(space, spaces.Tuple):
        raise TypeError(f"expected a hybrid action space {expected}, got {space}")
    if len(space) != 2:
        raise ValueError(
            f"expected a hybrid action space {expected} with 2 parts, got {len(space)}: {space}"
        )
    discrete, params = space[0], space[1]
    if not isinstance(discrete, spaces.Discrete):
        raise TypeError(f"expected a hybrid action space {expected}; part 0 is {discrete}")
    if not isinstance(params, spaces.Tuple) or not all(
        isinstance(box, spaces.Box) for box in params
    ):
        raise TypeError(f"expected a hybrid action space {expected}; part 1 is {params}")
    num_actions = int(discrete.n)
    if len(params) != num_actions:
        raise ValueError(
            f"expected a hybrid action space {expected}: {discrete} needs {num_actions} "
            f"parameter Boxes, got {len(params)}"
        )
    boxes = tuple(params)
    for j, box in enumerate(boxes):
        if not np.issubdtype(box.dtype, np.floating):
            raise ValueError(f"parameter Box {j} must have a floating dtype, got {box}")
        if not (np.all(np.isfinite(box.low)) and np.all(np.isfinite(box.high))):
            raise ValueError(f"parameter Box {j} must have finite bounds, got {box}")
    return discrete, boxes


def _midpoint(box: spaces.Box) -> np.ndarray:
    mid = (box.low.astype(np.float64) + box.high.astype(np.float64)) / 2.0
    return np.clip(mid.astype(box.dtype), box.low, box.high)


class _GoalEnvMethods(gym.Wrapper):
    """Forwards the goal-env methods to the wrapped env (Gymnasium 1.x has no ``__getattr__``
    forwarding). ``get_wrapper_attr`` respects any wrapper in between that overrides them."""

    def compute_reward(self, achieved_goal: Any, desired_goal: Any, info: Any) -> Any:
        return self.env.get_wrapper_attr("compute_reward")(achieved_goal, desired_goal, info)

    def compute_terminated(self, achieved_goal: Any, desired_goal: Any, info: Any) -> Any:
        return self.env.get_wrapper_attr("compute_terminated")(achieved_goal, desired_goal, info)

    def compute_truncated(self, achieved_goal: Any, desired_goal: Any, info: Any) -> Any:
        return self.env.get_wrapper_attr("compute_truncated")(achieved_goal, desired_goal, info)


class DiscretisedActions(_GoalEnvMethods, gym.ActionWrapper, gym.utils.RecordConstructorArgs):
    """A hybrid-action env as a ``Discrete`` env: each index is one action ``k`` with its
    parameter fixed to one point of an evenly spaced grid over ``Box_k``.

    This is the classic DQN baseline on parameterised-action tasks: the parameter is
    quantised, so precision is bounded by the grid step and the number of indices grows as
    ``bins**dim_k``.

    | action space                    | index ``i`` decodes to                                 |
    |---------------------------------|--------------------------------------------------------|
    | ``Discrete(sum_k bins**dim_k)`` | ``(k, x)``: ``x_k`` a grid point, ``x_j`` (j != k) the |
    |                                 | midpoint of ``Box_j``                                  |

    Grid: ``np.linspace(low, high, bins)`` per dimension of ``Box_k`` (both bounds included),
    all combinations in ``itertools.product`` order over the flattened dimensions. Indices are
    ordered by ``k`` first: ``[0, bins**dim_0)`` is action 0, the next ``bins**dim_1`` action
    1, and so on. For the 1-D parameters of ``PAMDP/UAVNav-v0`` and ``bins=5``: ``Discrete(10)``,
    indices 0-4 turn by ``-π/2, -π/4, 0, π/4, π/2`` rad/s², 5-9 forward by ``-1, -0.5, 0, 0.5,
    1`` m/s².

    The table is precomputed: ``action_k`` int64 [N] and ``action_params`` (one read-only
    array [N, *Box_j.shape] per Box, its dtype), so ``action(i)`` is a lookup.

    Args:
        env: an env with a hybrid action space (bounded floating-point Boxes).
        bins: grid points per parameter dimension, an int >= 2.

    Raises:
        ValueError: ``bins`` is not an int >= 2, or the action space has a wrong structure.
        TypeError: the action space is not a Tuple of a Discrete and a Tuple of Boxes.
    """

    def __init__(self, env: gym.Env, bins: int = 5) -> None:
        if isinstance(bins, bool) or not isinstance(bins, int | np.integer) or bins < 2:
            raise ValueError(f"bins must be an int >= 2, got {bins!r}")
        gym.utils.RecordConstructorArgs.__init__(self, bins=int(bins))
        gym.ActionWrapper.__init__(self, env)
        discrete, boxes = _hybrid_parts(env.action_space)
        self.bins = int(bins)

        grids = []
        for box in boxes:
            axes = [
                np.linspace(lo, hi, self.bins, dtype=np.float64)
                for lo, hi in zip(
                    box.low.astype(np.float64).ravel(),
                    box.high.astype(np.float64).ravel(),
                    strict=True,
                )
            ]
            points = np.array(list(itertools.product(*axes)), dtype=np.float64)
            points = points.reshape((-1, *box.shape)).astype(box.dtype)
            grids.append(np.clip(points, box.low, box.high))
        counts = [len(g) for g in grids]
        n = sum(counts)

        self.action_k: np.ndarray = np.repeat(
            np.arange(len(boxes), dtype=np.int64) + np.int64(discrete.start), counts
        )
        """int64 [N]: the discrete action of each index."""
        offsets = np.concatenate([[0], np.cumsum(counts)])
        params = []
        for j, box in enumerate(boxes):
            table = np.broadcast_to(_midpoint(box), (n, *box.shape)).copy()
            table[offsets[j] : offsets[j + 1]] = grids[j]
            table.flags.writeable = False
            params.append(table)
        self.action_params: tuple[np.ndarray, ...] = tuple(params)
        """One array [N, *Box_j.shape] per Box: the parameters of each index."""
        self.action_k.flags.writeable = False
        self.action_space = spaces.Discrete(n)

    def action(self, action: Any) -> HybridAction:
        """The hybrid action ``(k, (x_0, ..., x_{K-1}))`` of index ``action``.

        Raises ValueError if ``action`` is not an integer in ``[0, N-1]``.
        """
        i = self._index(action)
        # p[i, ...] keeps a 0-d array (not a NumPy scalar) for shape-() Boxes.
        return self.action_k[i], tuple(p[i, ...].copy() for p in self.action_params)

    def _index(self, action: Any) -> int:
        n = int(self.action_space.n)
        a = np.asarray(action)
        if a.ndim == 0 and np.issubdtype(a.dtype, np.integer):
            i = int(a)
            if 0 <= i < n:
                return i
        raise ValueError(
            f"invalid action {action!r}: expected an integer index in [0, {n - 1}] "
            f"(Discrete({n}) over {len(self.action_params)} actions x {self.bins} bins)"
        )


class ContinuousRelaxation(_GoalEnvMethods, gym.ActionWrapper, gym.utils.RecordConstructorArgs):
    """A hybrid-action env as a ``Box(-1, 1)`` env: per-action scores, then all parameters.

    The continuous relaxation of Hausknecht & Stone 2016 ("Deep reinforcement learning in
    parameterized action space"): an actor outputs one score per discrete action and every
    action's parameters; the env executes the action with the highest score.

    | entries        | meaning                                 | range   | maps to             |
    |----------------|-----------------------------------------|---------|---------------------|
    | ``0 .. K-1``   | score of action ``k``                   | [-1, 1] | ``k = argmax``      |
    | ``K .. K+P-1`` | Box_0, ..., Box_{K-1} params, flattened | [-1, 1] | ``[low, high]``     |

    Ties between scores go to the lowest index; parameters map affinely (-1 -> low, 1 -> high).
    ``P`` is the total number of parameter dimensions; the space is ``Box(-1, 1, (K + P,),
    float32)``. For ``PAMDP/UAVNav-v0`` it is ``(4,)``: scores of turn and forward, then the
    turn parameter (-1 -> -π/2, 1 -> π/2 rad/s²) and the forward parameter (-1 -> -1, 1 -> 1
    m/s²). All parameters are decoded (they are all in the base space); the base env uses only
    the chosen one's.

    ``encode(k, params)`` maps a hybrid action back (scores one-hot: 1 for ``k``, -1 else).

    Args:
        env: an env with a hybrid action space (bounded floating-point Boxes).

    Raises:
        TypeError / ValueError: the action space does not have the hybrid structure.
    """

    def __init__(self, env: gym.Env) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.ActionWrapper.__init__(self, env)
        discrete, boxes = _hybrid_parts(env.action_space)
        self._start = int(discrete.start)
        self._boxes = boxes
        self.num_actions = len(boxes)
        """K, the number of discrete actions (score entries)."""
        sizes = [math.prod(box.shape) for box in boxes]
        ends = np.cumsum([self.num_actions, *sizes])
        self._slices = [slice(int(a), int(b)) for a, b in itertools.pairwise(ends)]
        self._low = [box.low.astype(np.float64).ravel() for box in boxes]
        self._high = [box.high.astype(np.float64).ravel() for box in boxes]
        size = int(ends[-1])
        self.action_space = spaces.Box(-1.0, 1.0, shape=(size,), dtype=np.float32)

    def action(self, action: Any) -> HybridAction:
        """Decode a Box action into ``(k, (x_0, ..., x_{K-1}))`` in the base env's units.

        Raises ValueError if ``action`` is not a finite array of shape ``(K + P,)`` with all
        entries in [-1, 1] (up to ``BOUND_TOLERANCE``).
        """
        u = self._check(action)
        k = np.int64(self._start + int(np.argmax(u[: self.num_actions])))  # first max on ties
        params = []
        for box, sl, lo, hi in zip(self._boxes, self._slices, self._low, self._high, strict=True):
            t = (u[sl] + 1.0) / 2.0
            # (1 - t) * lo + t * hi is exact at both ends: -1 -> low, 1 -> high.
            x = ((1.0 - t) * lo + t * hi).reshape(box.shape).astype(box.dtype)
            params.append(np.asarray(np.clip(x, box.low, box.high), dtype=box.dtype))
        return k, tuple(params)

    def encode(self, k: Any, params: Any) -> np.ndarray:
        """The Box action (float32 [K + P]) that decodes to the hybrid action ``(k, params)``:
        score 1 for ``k`` and -1 for the others, parameters rescaled to [-1, 1].

        Raises ValueError if ``k`` is not an action or a parameter is outside its Box.
        """
        k_arr = np.asarray(k)
        lo_k, hi_k = self._start, self._start + self.num_actions - 1
        if not (k_arr.ndim == 0 and np.issubdtype(k_arr.dtype, np.integer)) or not (
            lo_k <= int(k_arr) <= hi_k
        ):
            raise ValueError(
                f"invalid discrete action {k!r}: expected an integer in [{lo_k}, {hi_k}]"
            )
        try:
            params = tuple(params)
        except TypeError as exc:
            raise ValueError(f"invalid parameters {params!r}: expected {self._boxes}") from exc
        if len(params) != self.num_actions:
            raise ValueError(
                f"invalid parameters {params!r}: expected {self.num_actions} arrays for "
                f"{self._boxes}"
            )
        out = np.full(self.action_space.shape, -1.0, dtype=np.float64)
        out[int(k_arr) - self._start] = 1.0
        for j, (box, sl, p) in enumerate(zip(self._boxes, self._slices, params, strict=True)):
            x = np.asarray(p, dtype=np.float64)
            if x.shape != box.shape or not np.all((x >= box.low) & (x <= box.high)):
                raise ValueError(
                    f"invalid parameter {j} {p!r}: expected shape {box.shape} within "
                    f"[{box.low.tolist()}, {box.high.tolist()}]"
                )
            lo, hi = self._low[j], self._high[j]
            span = hi - lo
            # A degenerate (low == high) dimension has a single value: encode it as 0.
            safe = np.where(span > 0, span, 1.0)
            out[sl] = np.where(span > 0, 2.0 * (x.ravel() - lo) / safe - 1.0, 0.0)
        return np.clip(out, -1.0, 1.0).astype(np.float32)

    def _check(self, action: Any) -> np.ndarray:
        shape = self.action_space.shape
        help_ = (
            f"expected a finite array of shape {shape} with every entry in [-1, 1]: "
            f"{self.num_actions} action scores, then the parameters of {self._boxes} rescaled "
            "to [-1, 1]"
        )
        try:
            u = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"invalid action {action!r}: {help_}") from exc
        if u.shape != shape:
            raise ValueError(f"invalid action {action!r}: shape {u.shape}; {help_}")
        bad = ~(np.abs(u) <= 1.0 + BOUND_TOLERANCE)  # also catches NaN
        if np.any(bad):
            i = int(np.flatnonzero(bad)[0])
            raise ValueError(
                f"invalid action {action!r}: entry {i} = {u[i]} is outside [-1, 1] or not "
                f"finite; {help_}"
            )
        return np.clip(u, -1.0, 1.0)
