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

**The public HER-MPDQN code's reading** (No-human-is-limited/HER-MPDQN f479597,
``pdqn_her_hybrid.py``: facts only, the code has no licence), as two options that each change
one thing, so an experiment can tell which matters (``benchmark/experiments/peer_her.toml``):

- ``terminal="keep"``: a relabelled copy keeps the real transition's ``terminated`` (theirs
  recomputes only the reward), so a relabelled success still bootstraps. Default
  ``"recompute"``.
- ``final_goal=False`` (``future`` at store time only): the new goals of transition ``t`` are
  the achieved goals of states ``t+1 .. L-1``, never the episode's final one, and the last
  transition of an episode gets no copies (theirs draws ``k`` indices from ``t+1 .. T-1`` and
  takes the achieved goal at the start of that transition). Default True.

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

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

TERMINALS = ("recompute", "keep")
"""What a relabelled transition's ``terminated`` is (see the module docstring)."""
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
    terminal: str = "recompute"
    """``"recompute"`` a relabelled transition's termination, or ``"keep"`` the real one."""
    final_goal: bool = True
    """Whether ``future`` may pick the episode's final state (False: HER-MPDQN's reading)."""

    def __post_init__(self) -> None:
        if self.strategy not in STRATEGIES:
            raise ValueError(
                f"HER strategy {self.strategy!r} is not allowed; choose one of {STRATEGIES}"
            )
        if self.mode not in MODES:
            raise ValueError(f"HER mode {self.mode!r} is not allowed; choose one of {MODES}")
        if self.terminal not in TERMINALS:
            raise ValueError(
                f"HER terminal {self.terminal!r} is not allowed; choose one of {TERMINALS}"
            )
        if not isinstance(self.final_goal, bool):
            raise ValueError(f"HER final_goal must be true or false, got {self.final_goal!r}")
        if isinstance(self.m, bool) or not isinstance(self.m, int | np.integer) or self.m < 0:
            raise ValueError(f"HER m must be an integer >= 0, got {self.m!r}")
        m = int(self.m)
        if self.strategy == "none":
            m = 0
        object.__setattr__(self, "m", m)
        if m == 0:
            object.__setattr__(self, "strategy", "none")
            object.__setattr__(self, "mode", DEFAULT_MODE)
            object.__setattr__(self, "terminal", "recompute")
            object.__setattr__(self, "final_goal", True)
        elif not self.final_goal and (self.strategy, self.mode) != ("future", "store"):
            raise ValueError(
                "HER final_goal = false is HER-MPDQN's future-at-store-time reading: it needs "
                f"strategy 'future' and mode 'store', got {self.strategy!r} and {self.mode!r}"
            )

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
        """A config from ``"strategy[:m][@mode][,option=value...]"`` (``"future:4"``,
        ``"future:4@sample"``, ``"final"`` = default m, ``"none"``,
        ``"future:4@store,terminal=keep,final_goal=false"``), a mapping of the fields, a
        config, or None (no HER)."""
        if spec is None:
            return cls("none")
        if isinstance(spec, HERConfig):
            return spec
        if isinstance(spec, Mapping):
            unknown = sorted(set(spec) - set(FIELDS))
            if unknown:
                raise ValueError(f"unknown HER option(s) {unknown}; allowed: {sorted(FIELDS)}")
            return cls(**spec)
        if not isinstance(spec, str):
            raise ValueError(
                f"HER spec must be a string like 'future:4', a mapping or None, got {spec!r}"
            )
        form = "format 'strategy[:m][@mode][,option=value]', e.g. 'future:4@sample'"
        head, *option_texts = spec.strip().split(",")
        options: dict[str, Any] = {}
        for text in option_texts:
            name, eq, value = (part.strip() for part in text.partition("="))
            if not eq or name not in OPTIONS:
                raise ValueError(
                    f"HER spec {spec!r}: {text.strip()!r} is not an option; allowed: "
                    f"{sorted(OPTIONS)} as name=value ({form})"
                )
            options[name] = OPTIONS[name](value, spec)
        base = cls._parse_head(spec, head, form)
        return cls(base.strategy, base.m, base.mode, **options) if options else base

    @classmethod
    def _parse_head(cls, spec: str, head: str, form: str) -> HERConfig:
        """The ``strategy[:m][@mode]`` part of a spec string."""
        body, at, mode = head.partition("@")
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
        """The ``"strategy:m@mode"`` string :meth:`parse` reads back (``"none"`` without HER),
        with the options that are not their defaults (``",terminal=keep"``)."""
        if not self.enabled:
            return "none"
        options = "".join(
            f",{name}={str(getattr(self, name)).lower()}"
            for name in OPTIONS
            if getattr(self, name) != DEFAULTS[name]
        )
        return f"{self.strategy}:{self.m}@{self.mode}{options}"


def _terminal(value: str, spec: str) -> str:
    return value.lower()


def _flag(value: str, spec: str) -> bool:
    if value.lower() not in ("true", "false"):
        raise ValueError(f"HER spec {spec!r}: expected true or false, got {value!r}")
    return value.lower() == "true"


OPTIONS = {"terminal": _terminal, "final_goal": _flag}
"""The spec string's ``,name=value`` options and how each value is read."""
FIELDS = ("strategy", "m", "mode", *OPTIONS)
DEFAULTS = {f.name: f.default for f in dataclasses.fields(HERConfig) if f.name in OPTIONS}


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
    ``first`` (int64 [n]) is the earliest state ``episode`` may pick. Without ``final_goal``
    the last transition of an episode has no state to pick: the caller leaves it out."""
    strategy = her.strategy
    m = her.m if m is None else m
    lo = t[:, None] + 1
    hi = length[:, None] + (1 if her.final_goal else 0)
    if strategy == "future":
        return rng.integers(lo, hi, size=(len(t), m), dtype=np.int64)
    if strategy == "final":
        return np.broadcast_to(length[:, None], (len(t), m)).copy()
    if strategy == "episode":
        start = np.asarray(first, dtype=np.int64).reshape(-1, 1) if np.ndim(first) else first
        return rng.integers(start, hi, size=(len(t), m), dtype=np.int64)
    raise AssertionError(f"unreachable strategy {strategy!r}")
