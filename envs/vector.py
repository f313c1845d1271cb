"""A native ``gymnasium.vector.VectorEnv`` over the batched task: N envs step in one call.

Registered as each env's ``vector_entry_point``, so
``gymnasium.make_vec("PAMDP/UAVNav-v0", num_envs=N, vectorization_mode="vector_entry_point")``
returns it. Copy ``i`` behaves exactly as the single env seeded ``seed + i`` (as
``SyncVectorEnv`` seeds its copies), including autoreset, but no Python loop runs over envs
in ``step`` except to draw new goals for the copies that start an episode.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from envs.nav_config import make_config
from envs.rendering import draw_frame
from envs.task import GoalEnvMethods, NavTask
from envs.vector_reset import copies_to_reset

AUTORESET_MODES = tuple(m.value for m in AutoresetMode)


class UAVNavVectorEnv(GoalEnvMethods, VectorEnv):
    """``num_envs`` copies of a navigation env; see :class:`envs.uav_nav.UAVNavEnv`.

    Args:
        num_envs: number of copies.
        max_episode_steps: time limit applied per copy (truncation), as ``TimeLimit`` does.
        render_mode: ``None`` or ``"rgb_array"`` (``render()`` returns one frame per copy).
        autoreset_mode: ``AutoresetMode`` or its value: ``"NextStep"`` (default, as
            ``SyncVectorEnv``), ``"SameStep"`` (final observation in ``info["final_obs"]``) or
            ``"Disabled"`` (reset finished copies with ``options={"reset_mask": mask}``).
        **options: the env's options (:class:`envs.nav_config.UAVNavConfig` or a variant's
            config).

    Example (run by ``make test``): copy ``i`` of a vector env reset with ``seed`` is the single
    env reset with ``seed + i``, and one call steps every copy:

    >>> import gymnasium as gym
    >>> import numpy as np
    >>> import envs  # registers the PAMDP/ ids
    >>> vec = gym.make_vec("PAMDP/UAVNav-v0", num_envs=3, vectorization_mode="vector_entry_point")
    >>> obs, info = vec.reset(seed=0)
    >>> {key: value.shape for key, value in obs.items()}
    {'observation': (3, 6), 'achieved_goal': (3, 2), 'desired_goal': (3, 2)}
    >>> single, _ = gym.make("PAMDP/UAVNav-v0").reset(seed=2)
    >>> bool(np.array_equal(obs["desired_goal"][2], single["desired_goal"]))
    True
    >>> k = np.array([1, 1, 0])  # forward, forward, turn
    >>> params = (np.full((3, 1), 0.5, np.float32), np.ones((3, 1), np.float32))
    >>> obs, reward, terminated, truncated, info = vec.step((k, params))
    >>> obs["achieved_goal"].round(2)
    array([[0., 1.],
           [0., 1.],
           [0., 0.]], dtype=float32)
    >>> reward, terminated, truncated
    (array([-1., -1., -1.]), array([False, False, False]), array([False, False, False]))
    """

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["rgb_array"],
        "render_fps": 10,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }
    task_cls: ClassVar[type[NavTask]] = NavTask

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_steps: int = 100,
        render_mode: str | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        **options: Any,
    ) -> None:
        if not isinstance(num_envs, int) or isinstance(num_envs, bool) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if not isinstance(max_episode_steps, int) or max_episode_steps < 1:
            raise ValueError(
                f"max_episode_steps must be an integer >= 1, got {max_episode_steps!r}"
            )
        if render_mode not in (None, "rgb_array"):
            raise ValueError(
                f"render_mode={render_mode!r} is not allowed; choose 'rgb_array' or None"
            )
        try:
            self.autoreset_mode = AutoresetMode(autoreset_mode)
        except ValueError as exc:
            raise ValueError(
                f"autoreset_mode={autoreset_mode!r} is not allowed; choose one of {AUTORESET_MODES}"
            ) from exc
        self.metadata = {**self.metadata, "autoreset_mode": self.autoreset_mode}
        self.num_envs = num_envs
        self.max_episode_steps = max_episode_steps
        self.render_mode = render_mode
        self.config = make_config(self.task_cls.config_cls, options)
        self._task = self.task_cls(self.config, num_envs)
        self.single_observation_space = self._task.observation_space
        self.single_action_space = self._task.action_space
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._rngs = [seeding.np_random(None)[0] for _ in range(num_envs)]
        self._all = np.arange(num_envs, dtype=np.int64)
        self._steps = np.zeros(num_envs, dtype=np.int64)
        self._autoreset = np.zeros(num_envs, dtype=bool)
        self._needs_reset = True

    @property
    def task(self) -> NavTask:
        """The batched task state; read it, do not modify it."""
        return self._task

    def reference_action(
        self, live: np.ndarray | None = None
    ) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
        """The scripted reference controller's action for every copy
        (:class:`envs.scripted.ScriptedController`, which reads the task state: privileged
        information, the ceiling normalised scores are read against); ``live`` marks the
        copies still in their episode (the others get a valid action and no new plan)."""
        if getattr(self, "_reference", None) is None:
            from envs.scripted import ScriptedController

            self._reference = ScriptedController(self._task)
        return self._reference.act(live)

    def reset(
        self,
        *,
        seed: int | list[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        idx = copies_to_reset(self.num_envs, seed, options, self._needs_reset, self._rngs)
        self._task.reset(idx, [self._rngs[i] for i in idx.tolist()])
        self._steps[idx] = 0
        self._autoreset[idx] = False
        self._needs_reset = False
        return self._task.observe(), {}

    def _all_mask(self) -> np.ndarray:
        return np.ones(self.num_envs, dtype=bool)

    def step(
        self, actions: Any
    ) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        if self._needs_reset:
            raise RuntimeError("call reset() before step()")
        k, params = self._task.split_action(actions, single=False)
        k_arr, param = self._task.parse_actions(k, params, actions)
        if self.autoreset_mode == AutoresetMode.DISABLED and self._autoreset.any():
            raise RuntimeError(
                "autoreset_mode='Disabled': reset the finished envs "
                f"{np.flatnonzero(self._autoreset).tolist()} with "
                "reset(options={'reset_mask': mask}) before stepping"
            )
        reward, terminated, info = self._task.step(k_arr, param)
        self._steps += 1
        truncated = self._steps >= self.max_episode_steps
        stepped = ~self._autoreset
        info_out: dict[str, Any] = {}
        if self.autoreset_mode == AutoresetMode.NEXT_STEP and self._autoreset.any():
            # Copies that finished last step start a new episode now; their action is ignored.
            idx = np.flatnonzero(self._autoreset)
            self._task.reset(idx, [self._rngs[i] for i in idx.tolist()])
            self._steps[idx] = 0
            reward[idx] = 0.0
            terminated[idx] = False
            truncated[idx] = False
        obs = self._task.observe()
        done = terminated | truncated
        if self.autoreset_mode == AutoresetMode.SAME_STEP and done.any():
            idx = np.flatnonzero(done)
            # As SyncVectorEnv: an object array holding each finished copy's observation.
            final_obs = np.full(self.num_envs, None, dtype=object)
            for i in idx.tolist():
                final_obs[i] = {key: value[i] for key, value in obs.items()}
            info_out["final_obs"] = final_obs
            info_out["_final_obs"] = done.copy()
            final_info = {key: np.where(done, value, False) for key, value in info.items()}
            final_info.update({f"_{key}": done.copy() for key in info})
            info_out["final_info"] = final_info
            info_out["_final_info"] = done.copy()
            self._task.reset(idx, [self._rngs[i] for i in idx.tolist()])
            self._steps[idx] = 0
            obs = self._task.observe()
            # A copy reset in this step reports its (empty) reset info at the top level.
            stepped = stepped & ~done
        for key, value in info.items():
            info_out[key] = value & stepped
            info_out[f"_{key}"] = stepped.copy()
        self._autoreset = (
            done if self.autoreset_mode != AutoresetMode.SAME_STEP else np.zeros_like(done)
        )
        return obs, reward, terminated, truncated, info_out

    def render(self) -> tuple[np.ndarray, ...] | None:
        if self.render_mode is None:
            return None
        t = self._task
        frames = []
        for i in range(self.num_envs):
            circles, rects = t.layout(i)
            frames.append(
                draw_frame(
                    half=t.cfg.field_half_size,
                    goal=t.goal[i],
                    goal_radius=t.cfg.goal_radius,
                    pos=t.pos[i],
                    heading=float(t.heading[i]),
                    circles=circles,
                    rects=rects,
                )
            )
        return tuple(frames)
