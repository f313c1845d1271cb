"""Single and native vector envs over a batched simulator, for the standard benchmarks.

A :class:`HybridBatch` holds ``B`` copies of an env's state as NumPy arrays and steps the
copies it is given in one call, each drawing from its own ``numpy.random.Generator``.
:class:`BatchEnv` is a batch of one (its generator is ``self.np_random``) and
:class:`BatchVectorEnv` a batch of ``num_envs``: copy ``i`` of a vector env seeded ``s`` is the
single env seeded ``s + i``, step for step, as ``SyncVectorEnv`` seeds its copies.

The UAV envs have their own pair (``envs.uav_nav``, ``envs.vector``) around ``envs.task``; this
module serves envs whose observation is a plain Box and whose infos are per-copy arrays.
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from envs.vector_reset import copies_to_reset

AUTORESET_MODES = tuple(m.value for m in AutoresetMode)


def clip_float(v: float, low: float, high: float) -> float:
    """``np.clip`` of one float (the same result for every non-NaN value): the scalar steps
    of Platform and Goal clip with it."""
    return high if v > high else (low if v < low else v)


class HybridBatch:
    """``num`` copies of a hybrid-action env. Subclasses set the class attributes and write
    ``reset``, ``step`` and ``observe``.

    Actions are ``(k, (x_0, ..., x_{K-1}))`` with ``x_j`` of shape ``param_dims[j]`` (one
    action) or ``[B, param_dims[j]]`` (a batch).
    """

    action_names: ClassVar[tuple[str, ...]]
    param_low: ClassVar[tuple[tuple[float, ...], ...]]
    """The lower bound of each action's parameters (real units); the Box is float32."""
    param_high: ClassVar[tuple[tuple[float, ...], ...]]
    info_keys: ClassVar[dict[str, type]]
    """Every key of a step's info and its dtype (``bool`` or ``np.int64``)."""

    def __init__(self, num: int, *, scaled: bool = False) -> None:
        if not isinstance(scaled, bool):
            raise ValueError(f"scaled must be a bool, got {scaled!r}")
        self.num = num
        self.scaled = scaled
        """MP-DQN's [-1, 1] observation (its ``ScaledStateWrapper``) instead of the raw one."""
        boxes = tuple(
            spaces.Box(np.array(lo, np.float32), np.array(hi, np.float32), dtype=np.float32)
            for lo, hi in zip(self.param_low, self.param_high, strict=True)
        )
        self.action_space = spaces.Tuple(
            (spaces.Discrete(len(self.action_names)), spaces.Tuple(boxes))
        )
        self.observation_space: spaces.Box

    # ------------------------------------------------------------------ subclass API
    def reset(self, idx: np.ndarray, rngs: list[np.random.Generator]) -> None:
        """Start a new episode in copies ``idx`` (int [m]), drawing from ``rngs`` [m]."""
        raise NotImplementedError

    def step(
        self, idx: np.ndarray, k: np.ndarray, params: tuple[np.ndarray, ...], rngs: list
    ) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """One action for copies ``idx`` (int [m]): ``k`` int64 [m] and the parameters
        (float64 [m, d_j], float32 values, not clipped), drawing from ``rngs`` [m]. Returns
        reward float64 [m], terminated bool [m] and the info arrays [m]."""
        raise NotImplementedError

    def observe(self) -> np.ndarray:
        """float32 [B, D]: every copy's observation."""
        raise NotImplementedError

    # ------------------------------------------------------------------ actions
    def action_help(self) -> str:
        """What a valid action looks like, for error messages."""
        bounds = "; ".join(
            f"{k}: {name} {list(lo)}..{list(hi)}"
            for k, (name, lo, hi) in enumerate(
                zip(self.action_names, self.param_low, self.param_high, strict=True)
            )
        )
        return (
            f"Allowed: (k, (x_0, ..., x_{len(self.action_names) - 1})) with k in "
            f"0..{len(self.action_names) - 1} ({bounds}); parameters outside the bounds are "
            "clipped, as the original env does"
        )

    def parse_actions(
        self, action: Any, *, single: bool
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
        """Validate ``action`` (one, or a batch of ``num``): ``k`` int64 [B] and each action's
        parameters as float64 [B, d_j] holding float32 values (the action space's dtype).
        ValueError names the action and what is allowed."""
        b = 1 if single else self.num
        n_actions = len(self.action_names)
        try:
            k, params = action
            params = tuple(params)
            k_arr = np.asarray(k)
            par = [np.asarray(p, dtype=np.float32) for p in params]
        except (TypeError, ValueError) as exc:
            raise ValueError(f"invalid action {action!r}: {exc}. {self.action_help()}") from exc
        k_shape = () if single else (b,)
        if (
            k_arr.shape != k_shape
            or not np.issubdtype(k_arr.dtype, np.integer)
            or np.any((k_arr < 0) | (k_arr >= n_actions))
        ):
            what = "an integer" if single else f"an integer array of shape ({b},)"
            raise ValueError(
                f"invalid action {action!r}: the discrete action must be {what} in "
                f"[0, {n_actions - 1}]. {self.action_help()}"
            )
        if len(par) != n_actions:
            raise ValueError(
                f"invalid action {action!r}: expected {n_actions} parameter arrays, got "
                f"{len(par)}. {self.action_help()}"
            )
        out = []
        for j, p in enumerate(par):
            dim = len(self.param_low[j])
            shape = (dim,) if single else (b, dim)
            if p.shape != shape:
                raise ValueError(
                    f"invalid action {action!r}: parameter {j} ({self.action_names[j]}) has "
                    f"shape {p.shape}, expected {shape}. {self.action_help()}"
                )
            if not np.all(np.isfinite(p)):
                raise ValueError(
                    f"invalid action {action!r}: parameter {j} ({self.action_names[j]}) is not "
                    f"finite. {self.action_help()}"
                )
            out.append(p.reshape(b, dim).astype(np.float64))
        return k_arr.reshape(b).astype(np.int64), tuple(out)


class BatchEnv(gym.Env):
    """A ``gymnasium.Env`` that is a batch of one of ``batch_cls``; see the subclasses."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": []}
    batch_cls: ClassVar[type[HybridBatch]]

    def __init__(self, render_mode: str | None = None, **options: Any) -> None:
        if render_mode is not None:
            raise ValueError(f"render_mode={render_mode!r} is not allowed: this env has no render")
        self.render_mode = None
        self._batch = self.batch_cls(1, **options)
        self.action_space: spaces.Tuple = self._batch.action_space
        self.observation_space: spaces.Box = self._batch.observation_space
        self._one = np.zeros(1, dtype=np.int64)

    @property
    def batch(self) -> HybridBatch:
        """The state, a batch of one; read it, do not modify it."""
        return self._batch

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self._batch.reset(self._one, [self.np_random])
        return self._batch.observe()[0], {}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        k, params = self._batch.parse_actions(action, single=True)
        reward, terminated, info = self._batch.step(self._one, k, params, [self.np_random])
        step_info = {key: value[0].item() for key, value in info.items()}
        return self._batch.observe()[0], float(reward[0]), bool(terminated[0]), False, step_info


class BatchVectorEnv(VectorEnv):
    """``num_envs`` copies of ``batch_cls`` stepped in one call; see the subclasses.

    Args:
        num_envs: number of copies.
        max_episode_steps: time limit applied per copy (truncation), as ``TimeLimit`` does.
        render_mode: ``None`` only (no render).
        autoreset_mode: ``AutoresetMode`` or its value: ``"NextStep"`` (default, as
            ``SyncVectorEnv``), ``"SameStep"`` (final observation in ``info["final_obs"]``) or
            ``"Disabled"`` (reset finished copies with ``options={"reset_mask": mask}``).
        **options: the env's options.
    """

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": [],
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }
    batch_cls: ClassVar[type[HybridBatch]]

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        **options: Any,
    ) -> None:
        if not isinstance(num_envs, int) or isinstance(num_envs, bool) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if max_episode_steps is not None and (
            not isinstance(max_episode_steps, int) or max_episode_steps < 1
        ):
            raise ValueError(
                f"max_episode_steps must be None or an integer >= 1, got {max_episode_steps!r}"
            )
        if render_mode is not None:
            raise ValueError(f"render_mode={render_mode!r} is not allowed: this env has no render")
        try:
            self.autoreset_mode = AutoresetMode(autoreset_mode)
        except ValueError as exc:
            raise ValueError(
                f"autoreset_mode={autoreset_mode!r} is not allowed; choose one of {AUTORESET_MODES}"
            ) from exc
        self.metadata = {**self.metadata, "autoreset_mode": self.autoreset_mode}
        self.num_envs = num_envs
        self.max_episode_steps = max_episode_steps
        self.render_mode = None
        self._batch = self.batch_cls(num_envs, **options)
        self.single_observation_space = self._batch.observation_space
        self.single_action_space = self._batch.action_space
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._rngs = [seeding.np_random(None)[0] for _ in range(num_envs)]
        self._all = np.arange(num_envs, dtype=np.int64)
        self._steps = np.zeros(num_envs, dtype=np.int64)
        self._autoreset = np.zeros(num_envs, dtype=bool)
        self._needs_reset = True

    @property
    def batch(self) -> HybridBatch:
        """The batched state; read it, do not modify it."""
        return self._batch

    def reset(
        self,
        *,
        seed: int | list[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        idx = copies_to_reset(self.num_envs, seed, options, self._needs_reset, self._rngs)
        self._reset_copies(idx)
        self._needs_reset = False
        return self._batch.observe(), {}

    def _reset_copies(self, idx: np.ndarray) -> None:
        self._batch.reset(idx, [self._rngs[i] for i in idx.tolist()])
        self._steps[idx] = 0
        self._autoreset[idx] = False

    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        if self._needs_reset:
            raise RuntimeError("call reset() before step()")
        k, params = self._batch.parse_actions(actions, single=False)
        if self.autoreset_mode == AutoresetMode.DISABLED and self._autoreset.any():
            raise RuntimeError(
                "autoreset_mode='Disabled': reset the finished envs "
                f"{np.flatnonzero(self._autoreset).tolist()} with "
                "reset(options={'reset_mask': mask}) before stepping"
            )
        n = self.num_envs
        reward = np.zeros(n)
        terminated = np.zeros(n, dtype=bool)
        truncated = np.zeros(n, dtype=bool)
        info = {key: np.zeros(n, dtype=dtype) for key, dtype in self._batch.info_keys.items()}
        # Copies that finished last step start a new episode now (NextStep); their action is
        # ignored and they draw nothing but their reset.
        stepped = ~self._autoreset
        idx = self._all[stepped]
        if idx.size:
            r, t, step_info = self._batch.step(
                idx, k[idx], tuple(p[idx] for p in params), [self._rngs[i] for i in idx.tolist()]
            )
            reward[idx], terminated[idx] = r, t
            for key, value in step_info.items():
                info[key][idx] = value
            self._steps[idx] += 1
            if self.max_episode_steps is not None:
                truncated[idx] = self._steps[idx] >= self.max_episode_steps
        if self.autoreset_mode == AutoresetMode.NEXT_STEP and self._autoreset.any():
            self._reset_copies(np.flatnonzero(self._autoreset))
        obs = self._batch.observe()
        done = terminated | truncated
        info_out: dict[str, Any] = {}
        if self.autoreset_mode == AutoresetMode.SAME_STEP and done.any():
            ended = np.flatnonzero(done)
            # As SyncVectorEnv: an object array holding each finished copy's observation.
            final_obs = np.full(n, None, dtype=object)
            for i in ended.tolist():
                final_obs[i] = obs[i]
            info_out["final_obs"] = final_obs
            info_out["_final_obs"] = done.copy()
            final_info = {
                key: np.where(done, value, 0).astype(value.dtype) for key, value in info.items()
            }
            final_info.update({f"_{key}": done.copy() for key in info})
            info_out["final_info"] = final_info
            info_out["_final_info"] = done.copy()
            self._reset_copies(ended)
            obs = self._batch.observe()
            # A copy reset in this step reports its (empty) reset info at the top level.
            stepped = stepped & ~done
        for key, value in info.items():
            info_out[key] = np.where(stepped, value, 0).astype(value.dtype)
            info_out[f"_{key}"] = stepped.copy()
        self._autoreset = (
            done if self.autoreset_mode != AutoresetMode.SAME_STEP else np.zeros_like(done)
        )
        return obs, reward, terminated, truncated, info_out
