"""Population replay buffer with Hindsight Experience Replay (HER), NumPy only.

One :class:`PopulationReplay` holds the replay memory of ``S`` independent agents (the members
of a population, one per seed): every array is preallocated with a leading member dimension,
``[S, capacity, ...]``, with explicit dtypes. Each member's slice is a ring buffer of
``capacity`` transitions (the paper's 50 000); once full, the oldest transitions are
overwritten.

**HER at store time** (the paper's Algorithm 1, HER-PDQN; Andrychowicz et al. 2017): for every
real transition ``(s_t, g, k_t, x_t, r_t, s_{t+1})`` of a finished episode, ``m`` relabelled
copies are stored next to it, each with a new goal ``g'`` = the achieved goal of a state of the
same episode chosen by the strategy, and with reward **and termination** recomputed by the
env's ``compute_reward`` / ``compute_terminated(achieved_goal[t+1], g', {"crashed": ...})``.
A crash is goal-independent: it keeps its termination and crash reward under any goal.
Truncation never ends bootstrapping: ``terminated`` is only what the env (or
``compute_terminated``) says; the padded or time-limited end of an episode is not terminal.

The goal strategies and their index ranges are :mod:`algorithms.her`'s.

**Layout.** A store call writes, per member, the member's episodes in order ``e = 0..E-1``,
and within an episode, per step ``t``, the real transition followed by its ``m`` relabelled
copies (``1 + m`` consecutive rows per step), so an episode of length ``L`` occupies
``L * (1 + m)`` consecutive ring positions. Padding steps (``t >= length``) are never stored.
Members' episodes have different lengths, so **each member has its own write pointer**
(``ptrs`` int64 [S]) **and size** (``sizes`` int64 [S]); ``len(buffer)`` is the smallest size
(every member can sample once it is >= 1). If one call writes more than ``capacity`` rows for a
member, only its last ``capacity`` rows are kept (as a sequential ring write would leave them).

**Randomness.** Member ``s`` uses only ``rngs[s]`` (a ``numpy.random.Generator``) for its
relabelling draws and its sampling, and the number and order of its draws depend only on its
own episodes, so member ``s``'s contents and samples are the same whether it lives in a
population or alone (docs/architecture.md section 3, member independence).

Besides the fields :meth:`PopulationReplay.sample` returns, the buffer keeps, per stored row,
``next_achieved_goal`` (the achieved goal of the next state, the one the reward was computed
on), ``crashed`` and ``relabelled`` (bool): they cost little and let the reward and
termination of every stored row be re-checked against the env (``tests/test_replay.py``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np

from algorithms.her import HERConfig, RewardFn, goal_steps


class EpisodeBatch(NamedTuple):
    """``E`` finished episodes for each of ``S`` members, padded to ``T`` steps.

    Index ``t`` of the state arrays is the state before step ``t``; ``t = length[s, e]`` is the
    final state. Entries at steps ``>= length`` (states ``> length``) are padding and ignored.
    Floating fields may have any float dtype (they are stored as float32).
    """

    observation: np.ndarray
    """float32 [S, E, T+1, D]."""
    achieved_goal: np.ndarray
    """float32 [S, E, T+1, G]."""
    desired_goal: np.ndarray
    """float32 [S, E, G] (fixed during an episode)."""
    k: np.ndarray
    """int64 [S, E, T]: discrete actions (>= 0)."""
    x: np.ndarray
    """float32 [S, E, T, P]: all action parameters (agent scale [-1, 1])."""
    reward: np.ndarray
    """float32 [S, E, T]."""
    terminated: np.ndarray
    """bool [S, E, T]: env termination (success or crash), never truncation."""
    crashed: np.ndarray
    """bool [S, E, T]: ``info["crashed"]`` of each step (goal-independent)."""
    length: np.ndarray
    """int64 [S, E]: steps of each episode, ``1 <= length <= T``."""


class TransitionBatch(NamedTuple):
    """``N`` sampled transitions per member, every field ``[S, N, ...]``."""

    observation: np.ndarray
    """float32 [S, N, D]."""
    desired_goal: np.ndarray
    """float32 [S, N, G] (the goal of both the state and the next state)."""
    k: np.ndarray
    """int64 [S, N]."""
    x: np.ndarray
    """float32 [S, N, P]."""
    reward: np.ndarray
    """float32 [S, N]."""
    next_observation: np.ndarray
    """float32 [S, N, D]."""
    terminated: np.ndarray
    """float32 [S, N]: 1.0 where the transition ends the episode (no bootstrapping), else 0."""


def _check_positive_int(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
    return int(value)


def _check_rngs(rngs: Sequence[np.random.Generator], num: int) -> None:
    try:
        count = len(rngs)
    except TypeError:
        raise ValueError(
            f"rngs must be a sequence of {num} numpy.random.Generator (one per member), "
            f"got {rngs!r}"
        ) from None
    if count != num:
        raise ValueError(
            f"rngs: expected {num} numpy.random.Generator (one per member), got {count}"
        )
    for i, rng in enumerate(rngs):
        if not isinstance(rng, np.random.Generator):
            raise ValueError(
                f"rngs[{i}] must be a numpy.random.Generator, got {type(rng).__name__}"
            )


class PopulationReplay:
    """Ring-buffer replay memory of ``num_members`` agents, with HER applied at store time.

    Storage arrays (attributes, ``[S, capacity, ...]``; rows ``>= sizes[s]`` are unused):
    ``observation`` / ``next_observation`` float32 [..., D], ``desired_goal`` /
    ``next_achieved_goal`` float32 [..., G], ``k`` int64, ``x`` float32 [..., P], ``reward``
    float32, ``terminated`` / ``crashed`` / ``relabelled`` bool; ``ptrs`` and ``sizes`` int64
    [S] are each member's next write position and number of stored rows.

    ``compute_reward`` / ``compute_terminated`` are the env's goal-env methods (vectorised over
    leading dims, ``info = {"crashed": bool [...]}``); they may be None when HER is off.
    """

    def __init__(
        self,
        num_members: int,
        capacity: int,
        obs_dim: int,
        goal_dim: int,
        param_dim: int,
        her: HERConfig,
        compute_reward: RewardFn | None = None,
        compute_terminated: RewardFn | None = None,
    ) -> None:
        self.num_members = _check_positive_int("num_members", num_members)
        self.capacity = _check_positive_int("capacity", capacity)
        self.obs_dim = _check_positive_int("obs_dim", obs_dim)
        self.goal_dim = _check_positive_int("goal_dim", goal_dim)
        self.param_dim = _check_positive_int("param_dim", param_dim)
        if not isinstance(her, HERConfig):
            raise TypeError(
                f"her must be an algorithms.her.HERConfig (HERConfig.parse reads 'future:4'), "
                f"got {her!r}"
            )
        self.her = her
        if self.her.enabled:
            for name, fn in (
                ("compute_reward", compute_reward),
                ("compute_terminated", compute_terminated),
            ):
                if not callable(fn):
                    raise ValueError(
                        f"{name} must be the env's callable {name}(achieved_goal, desired_goal, "
                        f"info) when HER is on ({self.her.to_spec()}), got {fn!r}"
                    )
        self.compute_reward = compute_reward
        self.compute_terminated = compute_terminated

        s, c = self.num_members, self.capacity
        self.observation = np.zeros((s, c, self.obs_dim), dtype=np.float32)
        self.next_observation = np.zeros((s, c, self.obs_dim), dtype=np.float32)
        self.desired_goal = np.zeros((s, c, self.goal_dim), dtype=np.float32)
        self.next_achieved_goal = np.zeros((s, c, self.goal_dim), dtype=np.float32)
        self.k = np.zeros((s, c), dtype=np.int64)
        self.x = np.zeros((s, c, self.param_dim), dtype=np.float32)
        self.reward = np.zeros((s, c), dtype=np.float32)
        self.terminated = np.zeros((s, c), dtype=bool)
        self.crashed = np.zeros((s, c), dtype=bool)
        self.relabelled = np.zeros((s, c), dtype=bool)
        self.ptrs = np.zeros(s, dtype=np.int64)
        self.sizes = np.zeros(s, dtype=np.int64)

    _FIELDS = (
        "observation",
        "next_observation",
        "desired_goal",
        "next_achieved_goal",
        "k",
        "x",
        "reward",
        "terminated",
        "crashed",
        "relabelled",
    )

    def __len__(self) -> int:
        """Rows stored by the member with the fewest (``sizes.min()``)."""
        return int(self.sizes.min())

    def __repr__(self) -> str:
        return (
            f"PopulationReplay(members={self.num_members}, capacity={self.capacity}, "
            f"her={self.her.to_spec()!r}, sizes={self.sizes.tolist()})"
        )

    # ------------------------------------------------------------------ store
    def _check_episodes(self, ep: EpisodeBatch) -> EpisodeBatch:
        """Validate shapes, dtypes and lengths; return the batch as arrays of stored dtypes."""
        fields = EpisodeBatch._fields
        missing = [f for f in fields if not hasattr(ep, f)]
        if missing:
            raise ValueError(f"episodes must be an EpisodeBatch; missing field(s) {missing}")
        arrays = {f: np.asarray(getattr(ep, f)) for f in fields}
        k_shape = arrays["k"].shape
        if len(k_shape) != 3 or min(k_shape) < 1:
            raise ValueError(f"k: expected int64 [S, E, T] with S, E, T >= 1, got shape {k_shape}")
        s, e, t = k_shape
        if s != self.num_members:
            raise ValueError(
                f"k: expected shape [S={self.num_members}, E, T] (one row per member), "
                f"got {k_shape}"
            )
        d, g, p = self.obs_dim, self.goal_dim, self.param_dim
        expected: dict[str, tuple[tuple[int, ...], str, str]] = {
            "observation": ((s, e, t + 1, d), "float", "float32 [S, E, T+1, D]"),
            "achieved_goal": ((s, e, t + 1, g), "float", "float32 [S, E, T+1, G]"),
            "desired_goal": ((s, e, g), "float", "float32 [S, E, G]"),
            "k": ((s, e, t), "int", "int64 [S, E, T]"),
            "x": ((s, e, t, p), "float", "float32 [S, E, T, P]"),
            "reward": ((s, e, t), "float", "float32 [S, E, T]"),
            "terminated": ((s, e, t), "bool", "bool [S, E, T]"),
            "crashed": ((s, e, t), "bool", "bool [S, E, T]"),
            "length": ((s, e), "int", "int64 [S, E]"),
        }
        kinds = {"float": np.floating, "int": np.integer, "bool": np.bool_}
        for name, (shape, kind, text) in expected.items():
            a = arrays[name]
            if a.shape != shape or not np.issubdtype(a.dtype, kinds[kind]):
                raise ValueError(
                    f"{name}: expected {text} = {shape} (S={s}, E={e}, T={t}, D={d}, G={g}, "
                    f"P={p}), got shape {a.shape} dtype {a.dtype}"
                )
        length = arrays["length"].astype(np.int64)
        if np.any((length < 1) | (length > t)):
            bad = np.argwhere((length < 1) | (length > t))[0]
            raise ValueError(
                f"length: every episode needs 1 <= length <= T={t}; length[{bad[0]}, {bad[1]}] "
                f"= {int(length[bad[0], bad[1]])}"
            )
        valid = np.arange(t) < length[..., None]
        k = arrays["k"].astype(np.int64)
        if np.any(k[valid] < 0):
            raise ValueError("k: discrete actions of stored steps must be >= 0")
        return EpisodeBatch(
            observation=arrays["observation"].astype(np.float32, copy=False),
            achieved_goal=arrays["achieved_goal"].astype(np.float32, copy=False),
            desired_goal=arrays["desired_goal"].astype(np.float32, copy=False),
            k=k,
            x=arrays["x"].astype(np.float32, copy=False),
            reward=arrays["reward"].astype(np.float32, copy=False),
            terminated=arrays["terminated"].astype(bool, copy=False),
            crashed=arrays["crashed"].astype(bool, copy=False),
            length=length,
        )

    def _member_rows(self, ep: EpisodeBatch, s: int, rng: np.random.Generator) -> dict[str, Any]:
        """Member ``s``'s new rows (real + relabelled, layout of the module docstring)."""
        t_max = ep.k.shape[2]
        e_idx, t_idx = np.nonzero(np.arange(t_max)[None, :] < ep.length[s][:, None])
        n = len(t_idx)  # row-major: episodes in order, steps in order within each
        nxt = t_idx + 1
        rows: dict[str, np.ndarray] = {
            "observation": ep.observation[s, e_idx, t_idx],
            "next_observation": ep.observation[s, e_idx, nxt],
            "desired_goal": ep.desired_goal[s, e_idx],
            "next_achieved_goal": ep.achieved_goal[s, e_idx, nxt],
            "k": ep.k[s, e_idx, t_idx],
            "x": ep.x[s, e_idx, t_idx],
            "reward": ep.reward[s, e_idx, t_idx],
            "terminated": ep.terminated[s, e_idx, t_idx],
            "crashed": ep.crashed[s, e_idx, t_idx],
            "relabelled": np.zeros(n, dtype=bool),
        }
        m = self.her.m
        if m == 0:
            return rows
        goal_t = goal_steps(self.her, rng, t_idx, ep.length[s, e_idx])
        new_goal = ep.achieved_goal[s, e_idx[:, None], goal_t]  # [n, m, G]
        next_ag = np.broadcast_to(rows["next_achieved_goal"][:, None], new_goal.shape)
        crashed = np.broadcast_to(rows["crashed"][:, None], (n, m))
        info = {"crashed": crashed}
        assert self.compute_reward is not None and self.compute_terminated is not None
        reward = np.asarray(self.compute_reward(next_ag, new_goal, info))
        terminated = np.asarray(self.compute_terminated(next_ag, new_goal, info))
        for name, value in (("compute_reward", reward), ("compute_terminated", terminated)):
            if value.shape != (n, m):
                raise ValueError(
                    f"{name} returned shape {value.shape} for goals of shape {new_goal.shape}; "
                    f"it must be vectorised over leading dims (expected {(n, m)})"
                )
        relabel = {
            "desired_goal": new_goal,
            "next_achieved_goal": next_ag,
            "reward": reward.astype(np.float32),
            "terminated": terminated.astype(bool),
            "crashed": crashed,
            "relabelled": np.ones((n, m), dtype=bool),
        }
        out: dict[str, np.ndarray] = {}
        for name, real in rows.items():
            if name in relabel:
                block = np.concatenate([real[:, None], relabel[name]], axis=1)
            else:
                block = np.repeat(real[:, None], 1 + m, axis=1)
            out[name] = block.reshape((n * (1 + m), *real.shape[1:]))
        return out

    def store(self, episodes: EpisodeBatch, rngs: Sequence[np.random.Generator]) -> None:
        """Store every member's real transitions (steps ``t < length``) and, with HER, ``m``
        relabelled copies of each; member ``s`` draws only from ``rngs[s]``."""
        ep = self._check_episodes(episodes)
        _check_rngs(rngs, self.num_members)
        cap = self.capacity
        for s in range(self.num_members):
            rows = self._member_rows(ep, s, rngs[s])
            n = len(rows["k"])
            keep = min(n, cap)
            start = int(self.ptrs[s]) + n - keep  # only the last `capacity` rows survive
            idx = (start + np.arange(keep)) % cap
            for name, value in rows.items():
                getattr(self, name)[s, idx] = value[n - keep :]
            self.ptrs[s] = (int(self.ptrs[s]) + n) % cap
            self.sizes[s] = min(int(self.sizes[s]) + n, cap)

    # ------------------------------------------------------------------ sample
    def sample(self, batch_size: int, rngs: Sequence[np.random.Generator]) -> TransitionBatch:
        """``batch_size`` transitions per member, uniform with replacement over the member's
        stored rows (real and relabelled alike), drawn from ``rngs[s]``."""
        n = _check_positive_int("batch_size", batch_size)
        _check_rngs(rngs, self.num_members)
        empty = np.flatnonzero(self.sizes < 1)
        if len(empty):
            raise ValueError(
                f"cannot sample: member(s) {empty.tolist()} have no transitions stored yet "
                "(store episodes first)"
            )
        idx = np.stack(
            [
                rng.integers(0, int(size), size=n, dtype=np.int64)
                for rng, size in zip(rngs, self.sizes, strict=True)
            ]
        )
        flat = (idx + self.capacity * np.arange(self.num_members)[:, None]).ravel()

        def gather(a: np.ndarray) -> np.ndarray:
            out = a.reshape(-1, *a.shape[2:]).take(flat, axis=0)
            return out.reshape(self.num_members, n, *a.shape[2:])

        return TransitionBatch(
            observation=gather(self.observation),
            desired_goal=gather(self.desired_goal),
            k=gather(self.k),
            x=gather(self.x),
            reward=gather(self.reward),
            next_observation=gather(self.next_observation),
            terminated=gather(self.terminated).astype(np.float32),
        )

    # ------------------------------------------------------------------ state
    def state_dict(self) -> dict[str, Any]:
        """Copies of the storage arrays, pointers, sizes and the settings they depend on."""
        state: dict[str, Any] = {name: getattr(self, name).copy() for name in self._FIELDS}
        state.update(
            ptrs=self.ptrs.copy(),
            sizes=self.sizes.copy(),
            her=self.her.to_spec(),
            capacity=self.capacity,
        )
        return state

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Restore a :meth:`state_dict` of a buffer built with the same shapes."""
        for key, mine in (("capacity", self.capacity), ("her", self.her.to_spec())):
            if key not in state or state[key] != mine:
                raise ValueError(
                    f"state {key}={state.get(key)!r} does not match this buffer's {mine!r}"
                )
        for name in (*self._FIELDS, "ptrs", "sizes"):
            if name not in state:
                raise ValueError(f"state is missing {name!r}")
            mine = getattr(self, name)
            value = np.asarray(state[name])
            if value.shape != mine.shape or value.dtype != mine.dtype:
                raise ValueError(
                    f"state {name!r}: expected {mine.dtype} {mine.shape}, got {value.dtype} "
                    f"{value.shape}"
                )
        sizes, ptrs = np.asarray(state["sizes"]), np.asarray(state["ptrs"])
        if np.any((sizes < 0) | (sizes > self.capacity) | (ptrs < 0) | (ptrs >= self.capacity)):
            raise ValueError(f"state sizes/ptrs must lie in [0, capacity={self.capacity}]")
        for name in (*self._FIELDS, "ptrs", "sizes"):
            getattr(self, name)[...] = state[name]
