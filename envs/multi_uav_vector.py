"""A native vector env over the multi-UAV task: ``num_envs`` copies of ``multi_uav_nav_v0``,
every UAV a slot, all stepped in one call (:class:`envs.multi_uav.MultiUAVTask`, the rules
the PettingZoo env uses too)."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector.utils import batch_space

from envs.multi_uav import MultiUAVNavConfig, MultiUAVTask
from envs.nav_config import make_config
from envs.task import GoalEnvMethods, NavTask
from envs.vector_reset import copies_to_reset


class MultiUAVNavVectorEnv(GoalEnvMethods):
    """``num_envs`` copies of the multi-UAV env (:class:`envs.multi_uav_nav_v0.MultiUAVNavEnv`)
    as one batch of ``B = num_envs * N`` UAV slots.

    ## Slots

    Slot ``i * N + j`` is UAV ``j`` (``uav_j``) of copy ``i``: arrays are copy-major, so
    ``reshape(num_envs, N, ...)`` gives each copy's UAVs. ``task`` holds every slot's state
    (``envs.task.NavTask`` rows in slot order: position, heading, speed, turn rate, goal).

    ## Spaces

    ``single_observation_space`` / ``single_action_space`` are one UAV's, as the PettingZoo
    env's per agent; ``observation_space`` / ``action_space`` batch them over the ``B``
    slots. ``step`` takes ``(k int64 [B], (x_turn float32 [B, 1], x_forward float32 [B, 1]))``
    in real units; every slot's action must be valid (the same checks and ValueErrors as the
    single env), also for slots whose UAV is not flying, whose action is ignored.

    ## Step

    ``step(actions)`` returns ``(obs, reward, terminated, truncated, info)``: ``obs`` a dict of
    float32 arrays ``[B, ...]`` (``observation``, ``achieved_goal``, ``desired_goal``),
    ``reward`` float64 ``[B]``, ``terminated`` / ``truncated`` bool ``[B]`` and ``info`` a dict
    of bool ``[B]`` arrays ``is_success``, ``crashed`` and ``collided``. Only UAVs flying at
    the start of the step move; collisions count between UAVs of one copy only. A slot whose
    UAV is not flying (it finished earlier in the episode) is not stepped: it reports reward
    0, every flag False, and its observation of the step it finished (the arrays are new
    every step: the env never modifies what it returned). A copy with no UAV flying is not
    stepped at all. There is no autoreset: the caller resets (all copies, or some with
    ``options={"reset_mask": mask}``). ``flying`` (bool [B]) tells which UAVs still fly.

    ## Goal functions

    ``compute_reward``, ``compute_terminated`` and ``compute_truncated`` are the PettingZoo
    env's (vectorised over leading dimensions, ``info`` with ``crashed``).

    ## Seeding

    Each copy has its own generator. ``reset(seed=s)`` seeds copy ``i`` with ``s + i``,
    ``reset(seed=[s_0, ..., s_{num_envs-1}])`` with ``s_i``; ``None`` (or a ``None`` entry)
    continues that copy's generator (a fresh, unseeded one at the first reset). Copy ``i``
    reset with seed ``s_i`` is ``parallel_env(...)`` reset with ``seed=s_i``, step for step and
    bit for bit, given the same actions.

    ## Arguments

    ``MultiUAVNavVectorEnv(num_envs=1, **options)`` with the options of
    :class:`envs.multi_uav.MultiUAVNavConfig` (``max_cycles`` is the time limit: at that step
    of a copy every UAV still flying is truncated). No rendering.
    """

    metadata: ClassVar[dict[str, Any]] = {"name": "multi_uav_nav_v0", "render_modes": []}

    def __init__(self, num_envs: int = 1, **options: Any) -> None:
        if not isinstance(num_envs, int) or isinstance(num_envs, bool) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        self.num_envs = num_envs
        self.config: MultiUAVNavConfig = make_config(MultiUAVNavConfig, options)
        self._core = MultiUAVTask(self.config, num_envs)
        self._task = self._core.nav
        self.n_agents = self._core.n
        self.possible_agents = [f"uav_{j}" for j in range(self.n_agents)]
        b = num_envs * self.n_agents
        self.single_observation_space = self._core.observation_space
        self.single_action_space = self._core.action_space
        self.observation_space = batch_space(self.single_observation_space, b)
        self.action_space = batch_space(self.single_action_space, b)
        self._rngs = [seeding.np_random(None)[0] for _ in range(num_envs)]
        self._obs: dict[str, np.ndarray] | None = None

    @property
    def task(self) -> NavTask:
        """Every slot's state (rows in slot order); read it, do not modify it."""
        return self._task

    @property
    def max_cycles(self) -> int:
        """The time limit (steps per episode)."""
        return self._core.max_cycles

    @property
    def flying(self) -> np.ndarray:
        """bool [B]: the slots whose UAV is still flying."""
        return self._core.alive.reshape(-1).copy()

    def reset(
        self,
        *,
        seed: int | list[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Start an episode in every copy (or in the copies of ``options["reset_mask"]``,
        bool [num_envs]); returns the observations of every slot and an empty info."""
        n = self.num_envs
        idx = copies_to_reset(n, seed, options, self._obs is None, self._rngs)
        mask = np.zeros(n, dtype=bool)
        mask[idx] = True
        self._core.reset(idx, [self._rngs[i] for i in idx.tolist()])
        obs = self._core.observe()
        if self._obs is not None:  # copies not reset keep what they reported
            rows = np.repeat(mask, self.n_agents)[:, None]
            obs = {key: np.where(rows, value, self._obs[key]) for key, value in obs.items()}
        self._obs = obs
        return dict(obs), {}

    def step(
        self, actions: Any
    ) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        if self._obs is None:
            raise RuntimeError("call reset() before step()")
        k, params = self._task.split_action(actions, single=False)
        k_arr, param = self._task.parse_actions(k, params, actions)
        stepped = self._core.alive.reshape(-1, 1).copy()
        reward, terminated, truncated, info = self._core.step(k_arr, param)
        new = self._core.observe()
        # desired_goal is fixed for the episode; the other keys change for stepped slots only.
        self._obs = {
            key: value if key == "desired_goal" else np.where(stepped, new[key], value)
            for key, value in self._obs.items()
        }
        return dict(self._obs), reward, terminated, truncated, info

    def close(self) -> None:
        """Nothing to release (no rendering)."""
