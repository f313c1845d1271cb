"""Hindsight Experience Replay (Andrychowicz et al. 2017): its settings and the choice of
relabelled goals. The replay buffer (:mod:`algorithms.replay`) stores and relabels; this module
says which states' achieved goals become the new goals.

**Goal index convention.** An episode of length ``L`` has states ``0..L`` (state ``t`` is the
one before step ``t``; state ``L`` is the final one) and transitions ``t = 0..L-1`` from state
``t`` to state ``t+1``. The strategies draw the index ``t'`` of the state whose achieved goal
becomes the new goal ``g'``:

- ``future``: ``t'`` uniform in ``{t+1, ..., L}``: goals achieved strictly after the
  transition's start state, i.e. from its next state on (the paper's "observed after it"; the
  same range as OpenAI Baselines' ``future`` sampler). ``t' = t+1`` makes the transition a
  success, so every transition has a chance of a reward of 0.
- ``final``: ``t' = L`` (the episode's last achieved goal; no random draw).
- ``episode``: ``t'`` uniform in ``{1, ..., L}`` (any state reached by a step of the episode).
- ``none`` (or ``m = 0``): real transitions only.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

STRATEGIES = ("future", "final", "episode", "none")
"""HER goal-selection strategies (see the module docstring for their index ranges)."""

RewardFn = Callable[[np.ndarray, np.ndarray, Mapping[str, np.ndarray]], Any]
"""``compute_reward`` / ``compute_terminated``: (achieved_goal [..., G], desired_goal [..., G],
info {"crashed": bool [...]}) -> array [...]."""


@dataclass(frozen=True)
class HERConfig:
    """Hindsight Experience Replay settings of a replay buffer.

    The two ways of saying "no HER" are one value: ``strategy="none"`` forces ``m = 0`` and
    ``m = 0`` forces ``strategy="none"``, so ``HERConfig("none") == HERConfig("future", 0)``.
    """

    strategy: str = "future"
    """Goal-selection strategy: one of ``STRATEGIES`` ("future", "final", "episode", "none")."""
    m: int = 4
    """Relabelled transitions stored per real one (the paper's m; ratio m:1); 0 = no HER."""

    def __post_init__(self) -> None:
        if self.strategy not in STRATEGIES:
            raise ValueError(
                f"HER strategy {self.strategy!r} is not allowed; choose one of {STRATEGIES}"
            )
        if isinstance(self.m, bool) or not isinstance(self.m, int | np.integer) or self.m < 0:
            raise ValueError(f"HER m must be an integer >= 0, got {self.m!r}")
        m = int(self.m)
        if self.strategy == "none":
            m = 0
        object.__setattr__(self, "m", m)
        if m == 0:
            object.__setattr__(self, "strategy", "none")

    @property
    def enabled(self) -> bool:
        """True if relabelled transitions are stored (strategy is not "none", m > 0)."""
        return self.m > 0

    @classmethod
    def parse(cls, spec: str | Mapping[str, Any] | HERConfig | None) -> HERConfig:
        """A config from ``"strategy[:m]"`` (``"future:4"``, ``"final"`` = default m,
        ``"none"``), a mapping ``{"strategy": ..., "m": ...}``, a config, or None (no HER)."""
        if spec is None:
            return cls("none")
        if isinstance(spec, HERConfig):
            return spec
        if isinstance(spec, Mapping):
            unknown = sorted(set(spec) - {"strategy", "m"})
            if unknown:
                raise ValueError(f"unknown HER option(s) {unknown}; allowed: ['strategy', 'm']")
            return cls(**spec)
        if not isinstance(spec, str):
            raise ValueError(
                f"HER spec must be a string like 'future:4', a mapping or None, got {spec!r}"
            )
        strategy, sep, m_text = spec.strip().partition(":")
        strategy = strategy.strip().lower()
        if strategy not in STRATEGIES:
            raise ValueError(
                f"HER spec {spec!r}: strategy {strategy!r} is not allowed; choose one of "
                f"{STRATEGIES} (format 'strategy[:m]', e.g. 'future:4')"
            )
        if not sep:
            return cls(strategy)
        try:
            m = int(m_text)
        except ValueError:
            raise ValueError(
                f"HER spec {spec!r}: m must be an integer >= 0 (format 'strategy[:m]', "
                "e.g. 'future:4')"
            ) from None
        return cls(strategy, m)

    def to_spec(self) -> str:
        """The ``"strategy:m"`` string :meth:`parse` reads back (``"none"`` without HER)."""
        return "none" if not self.enabled else f"{self.strategy}:{self.m}"


def goal_steps(
    her: HERConfig, rng: np.random.Generator, t: np.ndarray, length: np.ndarray
) -> np.ndarray:
    """int64 [n, m]: the state index ``t'`` of each of the ``m`` new goals of transitions
    ``t`` (int64 [n]) of episodes of ``length`` (int64 [n]), by ``her.strategy``."""
    m, strategy = her.m, her.strategy
    lo = t[:, None] + 1
    hi = length[:, None] + 1
    if strategy == "future":
        return rng.integers(lo, hi, size=(len(t), m), dtype=np.int64)
    if strategy == "final":
        return np.broadcast_to(length[:, None], (len(t), m)).copy()
    if strategy == "episode":
        return rng.integers(1, hi, size=(len(t), m), dtype=np.int64)
    raise AssertionError(f"unreachable strategy {strategy!r}")
