"""Hindsight Experience Replay (Andrychowicz et al. 2017): its settings and the choice of
relabelled goals. The replay buffer (:mod:`algorithms.replay`) stores, samples and relabels;
this module says which states' achieved goals become the new goals.

**Two readings of "m relabelled goals per transition"** (``HERConfig.mode``):

- ``"store"``: the paper's Algorithm 1 literally. Each real transition is stored with ``m``
  relabelled copies beside it, so the buffer of ``buffer_size`` rows holds only
  ``buffer_size / (m + 1)`` real transitions.
- ``"sample"``: as the HER paper's code (OpenAI Baselines) and Stable-Baselines3. The buffer
  holds real transitions only (``buffer_size`` of them); each sampled transition is
  relabelled with probability ``m / (m + 1)``, the same share of relabelled rows per batch as
  ``"store"`` (Baselines' ``future_p = 1 - 1 / (1 + k)``), with a goal drawn afresh.

In both, rewards **and terminations** of relabelled transitions are recomputed with the env's
``compute_reward`` / ``compute_terminated``, and a crash keeps its termination under any goal.

**Goal index convention.** An episode of length ``L`` has states ``0..L`` (state ``t`` is the
one before step ``t``; state ``L`` is the final one) and transitions ``t = 0..L-1`` from state
``t`` to state ``t+1``. The strategies draw the index ``t'`` of the state whose achieved goal
becomes the new goal ``g'``:

- ``future``: ``t'`` uniform in ``{t+1, ..., L}``: goals achieved strictly after the
  transition's start state, i.e. from its next state on (the paper's "observed after it"; the
  same range as OpenAI Baselines' ``future`` sampler). ``t' = t+1`` makes the transition a
  success, so every transition has a chance of a reward of 0.
- ``final``: ``t' = L`` (the episode's last achieved goal; no random draw).
- ``episode``: ``t'`` uniform in ``{1, ..., L}`` (any state reached by a step of the episode;
  at sample time only the states whose rows are still in the buffer).
- ``none`` (or ``m = 0``): real transitions only.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

STRATEGIES = ("future", "final", "episode", "none")
"""HER goal-selection strategies (see the module docstring for their index ranges)."""
MODES = ("store", "sample")
"""When relabelling happens (see the module docstring)."""
DEFAULT_MODE = "sample"

RewardFn = Callable[[np.ndarray, np.ndarray, Mapping[str, np.ndarray]], Any]
"""``compute_reward`` / ``compute_terminated``: (achieved_goal [..., G], desired_goal [..., G],
info {"crashed": bool [...]}) -> array [...]."""


@dataclass(frozen=True)
class HERConfig:
    """Hindsight Experience Replay settings of a replay buffer.

    The two ways of saying "no HER" are one value: ``strategy="none"`` forces ``m = 0`` and
    ``m = 0`` forces ``strategy="none"`` (and the default mode), so ``HERConfig("none") ==
    HERConfig("future", 0)``.
    """

    strategy: str = "future"
    """Goal-selection strategy: one of ``STRATEGIES`` ("future", "final", "episode", "none")."""
    m: int = 4
    """Relabelled goals per real transition (the paper's m; ratio m:1); 0 = no HER."""
    mode: str = DEFAULT_MODE
    """``"store"`` (m copies stored per transition, Algorithm 1) or ``"sample"`` (a share
    m / (m + 1) of every sampled batch relabelled): see the module docstring."""

    def __post_init__(self) -> None:
        if self.strategy not in STRATEGIES:
            raise ValueError(
                f"HER strategy {self.strategy!r} is not allowed; choose one of {STRATEGIES}"
            )
        if self.mode not in MODES:
            raise ValueError(f"HER mode {self.mode!r} is not allowed; choose one of {MODES}")
        if isinstance(self.m, bool) or not isinstance(self.m, int | np.integer) or self.m < 0:
            raise ValueError(f"HER m must be an integer >= 0, got {self.m!r}")
        m = int(self.m)
        if self.strategy == "none":
            m = 0
        object.__setattr__(self, "m", m)
        if m == 0:
            object.__setattr__(self, "strategy", "none")
            object.__setattr__(self, "mode", DEFAULT_MODE)

    @property
    def enabled(self) -> bool:
        """True if goals are relabelled (strategy is not "none", m > 0)."""
        return self.m > 0

    @property
    def relabel_fraction(self) -> float:
        """Share of relabelled transitions in the buffer (store) or a batch (sample)."""
        return self.m / (self.m + 1)

    @classmethod
    def parse(cls, spec: str | Mapping[str, Any] | HERConfig | None) -> HERConfig:
        """A config from ``"strategy[:m][@mode]"`` (``"future:4"``, ``"future:4@sample"``,
        ``"final"`` = default m, ``"none"``), a mapping ``{"strategy", "m", "mode"}``, a
        config, or None (no HER)."""
        if spec is None:
            return cls("none")
        if isinstance(spec, HERConfig):
            return spec
        if isinstance(spec, Mapping):
            unknown = sorted(set(spec) - {"strategy", "m", "mode"})
            if unknown:
                raise ValueError(
                    f"unknown HER option(s) {unknown}; allowed: ['m', 'mode', 'strategy']"
                )
            return cls(**spec)
        if not isinstance(spec, str):
            raise ValueError(
                f"HER spec must be a string like 'future:4', a mapping or None, got {spec!r}"
            )
        form = "format 'strategy[:m][@mode]', e.g. 'future:4' or 'future:4@sample'"
        body, at, mode = spec.strip().partition("@")
        mode = mode.strip().lower() if at else DEFAULT_MODE
        if mode not in MODES:
            raise ValueError(
                f"HER spec {spec!r}: mode {mode!r} is not allowed; choose one of {MODES} ({form})"
            )
        strategy, sep, m_text = body.partition(":")
        strategy = strategy.strip().lower()
        if strategy not in STRATEGIES:
            raise ValueError(
                f"HER spec {spec!r}: strategy {strategy!r} is not allowed; choose one of "
                f"{STRATEGIES} ({form})"
            )
        if not sep:
            return cls(strategy, mode=mode)
        try:
            m = int(m_text)
        except ValueError:
            raise ValueError(f"HER spec {spec!r}: m must be an integer >= 0 ({form})") from None
        return cls(strategy, m, mode)

    def to_spec(self) -> str:
        """The ``"strategy:m@mode"`` string :meth:`parse` reads back (``"none"`` without HER)."""
        return "none" if not self.enabled else f"{self.strategy}:{self.m}@{self.mode}"


def goal_steps(
    her: HERConfig,
    rng: np.random.Generator,
    t: np.ndarray,
    length: np.ndarray,
    m: int | None = None,
    first: np.ndarray | int = 1,
) -> np.ndarray:
    """int64 [n, m]: the state index ``t'`` of each of ``m`` (default ``her.m``) new goals of
    transitions ``t`` (int64 [n]) of episodes of ``length`` (int64 [n]), by ``her.strategy``;
    ``first`` (int64 [n]) is the earliest state ``episode`` may pick."""
    strategy = her.strategy
    m = her.m if m is None else m
    lo = t[:, None] + 1
    hi = length[:, None] + 1
    if strategy == "future":
        return rng.integers(lo, hi, size=(len(t), m), dtype=np.int64)
    if strategy == "final":
        return np.broadcast_to(length[:, None], (len(t), m)).copy()
    if strategy == "episode":
        start = np.asarray(first, dtype=np.int64).reshape(-1, 1) if np.ndim(first) else first
        return rng.integers(start, hi, size=(len(t), m), dtype=np.int64)
    raise AssertionError(f"unreachable strategy {strategy!r}")
