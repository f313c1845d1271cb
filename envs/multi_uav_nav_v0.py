"""``multi_uav_nav_v0``: N UAVs with their own goals in one field, a PettingZoo ``ParallelEnv``.

``parallel_env(**options)`` returns :class:`MultiUAVNavEnv`; ``env(**options)`` the AEC version
(``pettingzoo.utils.parallel_to_aec``, with PettingZoo's order-enforcing wrapper) and
``raw_env(**options)`` the AEC version without it.
"""

from __future__ import annotations

import copy
import itertools
import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from gymnasium import logger, spaces
from gymnasium.utils import seeding
from pettingzoo import AECEnv, ParallelEnv
from pettingzoo.utils import parallel_to_aec
from pettingzoo.utils.conversions import parallel_to_aec_wrapper

from envs import geometry
from envs.dynamics import UAVDynamics, step_uav
from envs.rendering import BACKGROUND, OUTSIDE, Canvas, HumanWindow
from envs.task import START_HEADING, GoalEnvMethods, NavTask, UAVNavConfig, make_config

MAX_AGENTS = 8
AGENT_FEATURES = 5  # per other agent: dx, dy, dvx, dvy, active
MAX_GOAL_DRAWS = 10_000
"""Rejection-sampling budget per goal; a config that exhausts it cannot place its goals."""

# One colour per agent (UAV and goal); target areas are a light tint of it.
PALETTE = (
    (220, 40, 40),
    (40, 90, 220),
    (0, 150, 0),
    (230, 140, 0),
    (150, 60, 160),
    (0, 160, 170),
    (200, 60, 130),
    (120, 100, 40),
)
LANDED = (160, 160, 160)
CRASHED = (40, 40, 40)


@dataclass(frozen=True)
class MultiUAVNavConfig:
    """Options of ``multi_uav_nav_v0`` (constructor keyword arguments)."""

    n_agents: int = 3
    """Number of UAVs, 1 to 8; they are named ``uav_0`` ... ``uav_{n-1}``."""
    collision_distance: float = 5.0
    """Two flying UAVs that come this close during a step both crash (m)."""
    start_radius: float = 25.0
    """UAV ``i`` starts at angle ``2 pi i / n_agents`` on a circle of this radius around the
    centre (m), facing up (+y), at rest."""
    observation_mode: str = "full"
    """Only ``"full"``: own scaled state plus relative states of the others (Markov)."""
    crash_reward: float = -100.0
    """Reward of the step in which a UAV leaves the field or collides; it is then out.
    The default equals minus ``max_cycles``, so a crash never returns more than a timeout;
    keep ``crash_reward <= -max_cycles`` when changing ``max_cycles``."""
    field_half_size: float = 100.0
    """The field is the square [-h, h]^2 (m)."""
    goal_radius: float = 10.0
    """Radius of each target area (m)."""
    dynamics: UAVDynamics = field(default_factory=UAVDynamics)
    """UAV constants (:class:`envs.dynamics.UAVDynamics`)."""
    max_cycles: int = 100
    """Time limit (steps): every agent still flying is truncated at this step."""

    def __post_init__(self) -> None:
        if (
            not isinstance(self.n_agents, int | np.integer)
            or isinstance(self.n_agents, bool)
            or not 1 <= self.n_agents <= MAX_AGENTS
        ):
            raise ValueError(
                f"n_agents must be an integer in [1, {MAX_AGENTS}], got {self.n_agents!r}"
            )
        if self.observation_mode != "full":
            raise ValueError(
                f"observation_mode={self.observation_mode!r} is not allowed; choose one of "
                "('full',)"
            )
        if (
            not isinstance(self.max_cycles, int | np.integer)
            or isinstance(self.max_cycles, bool)
            or self.max_cycles < 1
        ):
            raise ValueError(f"max_cycles must be an integer >= 1, got {self.max_cycles!r}")
        _check_finite("collision_distance", self.collision_distance, low=0.0, strict=True)
        _check_finite("start_radius", self.start_radius, low=0.0, strict=False)
        # crash_reward, field_half_size, goal_radius and dynamics: the single env's rules.
        nav = self.nav_config()
        if self.start_radius >= nav.field_half_size:
            raise ValueError(
                f"start_radius={self.start_radius} must be smaller than "
                f"field_half_size={self.field_half_size} (the UAVs start inside the field)"
            )
        if self.n_agents > 1:
            gap = 2.0 * self.start_radius * math.sin(math.pi / self.n_agents)
            if gap <= self.collision_distance:
                raise ValueError(
                    f"start_radius={self.start_radius} puts neighbouring UAVs {gap:.3g} m apart, "
                    f"not more than collision_distance={self.collision_distance}: they would "
                    f"collide at the start; use start_radius > "
                    f"{self.collision_distance / (2.0 * math.sin(math.pi / self.n_agents)):.3g}"
                )

    def nav_config(self) -> UAVNavConfig:
        """The single-agent config with the shared options (reward rules, field, dynamics)."""
        return UAVNavConfig(
            observation_mode="full",
            crash_reward=self.crash_reward,
            field_half_size=self.field_half_size,
            goal_radius=self.goal_radius,
            dynamics=self.dynamics,
        )


def _check_finite(name: str, value: Any, *, low: float, strict: bool) -> None:
    ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    if not ok or value < low or (strict and value == low):
        need = f"a finite number {'>' if strict else '>='} {low:g}"
        raise ValueError(f"{name} must be {need}, got {value!r}")


def start_positions(cfg: MultiUAVNavConfig) -> np.ndarray:
    """float64 [N, 2]: the UAVs' start points, equally spaced on the start circle."""
    angle = 2.0 * np.pi * np.arange(cfg.n_agents) / cfg.n_agents
    return cfg.start_radius * np.stack([np.cos(angle), np.sin(angle)], axis=1)


class MultiUAVNavEnv(GoalEnvMethods, ParallelEnv):
    """
    ## Description

    The multi-agent version of ``PAMDP/UAVNav-v0`` (:class:`envs.uav_nav.UAVNavEnv`): ``N``
    UAVs (``n_agents``, default 3) share the square field, each with its own goal. Each step
    every flying UAV chooses a discrete action, **turn** or **forward**, and that action's
    continuous parameter (a parameterised-action MDP per agent). A UAV that reaches its target
    area lands and leaves the field; a UAV that leaves the field or comes too close to another
    one crashes. The reward is sparse and per agent: -1 per step, 0 on reaching the goal.

    Agents are named ``"uav_0"`` ... ``"uav_{N-1}"``; ``agents`` holds those still flying.

    ## Action Space

    Per agent, the single env's ``Tuple((Discrete(2), Tuple((Box(-π/2, π/2, (1,)),
    Box(-1, 1, (1,))))))``, float32 parameters in real units. Action ``k`` uses only
    parameter ``k``; the other is ignored.

    | k | action  | parameter                      | min   | max  | unit    |
    |---|---------|--------------------------------|-------|------|---------|
    | 0 | turn    | angular acceleration           | -π/2  | π/2  | rad/s²  |
    | 1 | forward | acceleration (negative brakes) | -1.0  | 1.0  | m/s²    |

    ``step(actions)`` needs one action for every agent in ``agents`` and no other. An action
    outside the space, of the wrong shape or with a NaN parameter, a missing action, or an
    action for an agent that is not flying (finished earlier) raises ValueError naming the
    agent; ``step`` after every agent has finished raises RuntimeError (call ``reset``).

    ## Observation Space

    Per agent ``Dict(observation, achieved_goal, desired_goal)`` (goal-env convention), all
    float32. ``observation`` contains no goal (neither its own nor the others'), so HER can
    relabel goals. For agent ``i`` it has shape ``(6 + 5 (N - 1),)``: its own state as in the
    single env, then for each other agent ``j = (i + 1 + m) mod N``, ``m = 0 ... N-2``, its
    state relative to ``i`` (h = 100 m field half size, 3 m/s speed bound):

    | index  | observation                      | min    | max   | unit |
    |--------|----------------------------------|--------|-------|------|
    | 0      | x_i / h                          | -1.03  | 1.03  | -    |
    | 1      | y_i / h                          | -1.03  | 1.03  | -    |
    | 2      | cos(heading_i)                   | -1     | 1     | -    |
    | 3      | sin(heading_i)                   | -1     | 1     | -    |
    | 4      | speed_i / 3                      | 0      | 1     | -    |
    | 5      | turn rate_i / (π/2)              | -1     | 1     | -    |
    | 6 + 5m | (x_j - x_i) / h                  | -2.06  | 2.06  | -    |
    | 7 + 5m | (y_j - y_i) / h                  | -2.06  | 2.06  | -    |
    | 8 + 5m | (vx_j - vx_i) / 3                | -2     | 2     | -    |
    | 9 + 5m | (vy_j - vy_i) / 3                | -2     | 2     | -    |
    | 10 + 5m| active_j (1: j is flying)        | 0      | 1     | -    |

    ``v = speed (cos heading, sin heading)``. An agent that is not flying (it reached its
    goal or crashed, this step or before) has ``active = 0`` and its other four entries 0.
    With ``N = 1`` the observation is the single env's.

    | key           | shape | meaning                     | min     | max    | unit |
    |---------------|-------|-----------------------------|---------|--------|------|
    | achieved_goal | (2,)  | own position (x_i, y_i)     | -103    | 103    | m    |
    | desired_goal  | (2,)  | own goal (x_g, y_g)         | -103    | 103    | m    |

    ``state()`` returns the global state (float32 ``[9 N]``, ``state_space``): per agent
    ``x/h, y/h, cos, sin, speed/3, turn rate/(π/2), x_g/h, y_g/h, flying``.

    ## Transition Dynamics

    ``envs.dynamics.step_uav`` over the batch of flying UAVs in one call, ``dt = 1 s``: *turn*
    adds ``param * dt`` to the turn rate (clipped to ±π/2 rad/s) and rotates the heading by
    ``turn rate * dt``; *forward* adds ``param * dt`` to the speed (clipped to [0, 3] m/s) and
    resets the turn rate to 0. Both then move the UAV ``speed * dt`` along its heading.
    Collisions are judged on the whole step: both UAVs move linearly, so their closest
    approach during the step is tested, and two fast UAVs cannot pass through each other.

    ## Reward

    Per agent and step: ``crash_reward`` (default -100) if the UAV ends the step outside the
    field [-100, 100]² m or comes within ``collision_distance`` (5 m) of another UAV that
    flew in the step, at any moment of it (both UAVs of the pair crash); otherwise 0 if it
    ends the step inside its target area (radius 10 m around its goal), else -1. A crash
    wins over reaching the goal in the same step. With the defaults a crash never returns
    more than flying until the time limit (-100).
    ``compute_reward(achieved_goal, desired_goal, info)`` returns the same, vectorised over
    leading dimensions; ``info`` carries the goal-independent ``crashed`` flags
    (``envs.task.crashed_from_info``).

    ## Starting State

    UAV ``i`` at ``start_radius (cos 2πi/N, sin 2πi/N)`` (default 25 m), heading +y (π/2),
    speed 0, turn rate 0. Goals are drawn uniformly in the field one agent after the other
    (from ``np_random``, seeded by ``reset(seed=...)``), each redrawn until its agent's start
    lies outside its target area and it is more than ``2 goal_radius + collision_distance``
    from every earlier goal, so two UAVs inside their own target areas never collide.

    ## Episode End

    * Termination, per agent: reaching its target area (``info["is_success"]``; the UAV lands:
      it leaves ``agents`` and no longer collides), or a crash (``info["crashed"]``,
      ``info["collided"]`` if another UAV was involved). ``compute_terminated`` gives the same.
    * Truncation: at step ``max_cycles`` (default 100) every agent still flying is truncated
      (as ``TimeLimit`` does: also one that terminates in that step). ``compute_truncated``
      is always False, as in the single env: the limit is not a property of the goals.
    * Infos per agent and step: ``{"is_success": bool, "crashed": bool, "collided": bool}``.

    ## Arguments

    ``envs.multi_uav_nav_v0.parallel_env(render_mode=None, **options)`` with the options of
    :class:`MultiUAVNavConfig` (``n_agents``, ``collision_distance``, ``start_radius``,
    ``observation_mode``, ``crash_reward``, ``field_half_size``, ``goal_radius``,
    ``dynamics``, ``max_cycles``). An unknown option raises TypeError listing the allowed ones,
    a bad value ValueError. ``render_mode`` is ``"rgb_array"`` (400x400 NumPy raster: target
    areas, trails, UAVs in one colour per agent; landed UAVs grey, crashed ones black) or
    ``"human"`` (matplotlib window). ``env(**options)`` / ``raw_env(**options)`` give the AEC
    version. The attribute ``max_cycles`` starts at the option's value and may be reassigned
    (as ``pettingzoo.test.parallel_api_test`` does).

    ## Version History

    * v0: initial version (PAMDP-Bench 0.1).
    """

    metadata: ClassVar[dict[str, Any]] = {
        "name": "multi_uav_nav_v0",
        "render_modes": ["rgb_array", "human"],
        "render_fps": 10,
        "is_parallelizable": True,
    }

    def __init__(self, render_mode: str | None = None, **options: Any) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode={render_mode!r} is not allowed; choose one of "
                f"{self.metadata['render_modes']} or None"
            )
        self.render_mode = render_mode
        self.config: MultiUAVNavConfig = make_config(MultiUAVNavConfig, options)
        cfg = self.config
        self.n = n = int(cfg.n_agents)
        self.max_cycles = int(cfg.max_cycles)
        self.possible_agents: list[str] = [f"uav_{i}" for i in range(n)]
        self.agents: list[str] = []
        self._index = {name: i for i, name in enumerate(self.possible_agents)}
        # The batched single-agent task holds the state and the reward rules (one row per UAV).
        self._task = NavTask(cfg.nav_config(), n)
        # Action parsers for batches of 1 ... N flying agents (the single env's rules).
        self._validators = {m: NavTask(cfg.nav_config(), m) for m in range(1, n + 1)}
        self.dyn = cfg.dynamics
        self._starts = start_positions(cfg)
        self._others = (np.arange(n)[:, None] + np.arange(1, n)[None, :]) % n  # [N, N-1]
        self._alive = np.zeros(n, dtype=bool)
        self._success = np.zeros(n, dtype=bool)
        self._steps = 0
        obs_space = self._make_observation_space()
        # One space object per agent: seeding one agent's space does not affect the others.
        self._observation_spaces = {a: copy.deepcopy(obs_space) for a in self.possible_agents}
        self._action_spaces = {
            a: copy.deepcopy(self._task.action_space) for a in self.possible_agents
        }
        self.state_space = self._make_state_space()
        self._np_random: np.random.Generator | None = None
        self._np_random_seed: int | None = None
        self._trails: list[list[np.ndarray]] = [[] for _ in range(n)]
        self._window: HumanWindow | None = None

    # ------------------------------------------------------------------ spaces
    def observation_space(self, agent: str) -> spaces.Dict:
        return self._observation_spaces[self._check_agent(agent)]

    def action_space(self, agent: str) -> spaces.Tuple:
        return self._action_spaces[self._check_agent(agent)]

    def _check_agent(self, agent: Any) -> str:
        if agent not in self._index:
            raise KeyError(f"unknown agent {agent!r}; agents are {self.possible_agents}")
        return agent

    def _make_observation_space(self) -> spaces.Dict:
        own = self._task.observation_space
        own_box = own["observation"]
        pb = np.float32(2.0) * own_box.high[0]  # |x_j - x_i| / h <= 2 (h + v dt) / h
        other_low = np.array([-pb, -pb, -2.0, -2.0, 0.0], dtype=np.float32)
        other_high = np.array([pb, pb, 2.0, 2.0, 1.0], dtype=np.float32)
        low = np.concatenate([own_box.low, np.tile(other_low, self.n - 1)]).astype(np.float32)
        high = np.concatenate([own_box.high, np.tile(other_high, self.n - 1)]).astype(np.float32)
        return spaces.Dict(
            {
                "observation": spaces.Box(low, high, dtype=np.float32),
                "achieved_goal": copy.deepcopy(own["achieved_goal"]),
                "desired_goal": copy.deepcopy(own["desired_goal"]),
            }
        )

    def _make_state_space(self) -> spaces.Box:
        own_box = self._task.observation_space["observation"]
        one_low = np.concatenate([own_box.low, [-1.0, -1.0, 0.0]])
        one_high = np.concatenate([own_box.high, [1.0, 1.0, 1.0]])
        return spaces.Box(
            np.tile(one_low, self.n).astype(np.float32),
            np.tile(one_high, self.n).astype(np.float32),
            dtype=np.float32,
        )

    # ------------------------------------------------------------------ randomness
    @property
    def np_random(self) -> np.random.Generator:
        """The env's generator (goals); seeded by ``reset(seed=...)``, else on first use."""
        if self._np_random is None:
            self._np_random, self._np_random_seed = seeding.np_random()
        return self._np_random

    @property
    def np_random_seed(self) -> int | None:
        """The seed of ``np_random`` (-1 when it was seeded from an unknown source)."""
        if self._np_random is None:
            self._np_random, self._np_random_seed = seeding.np_random()
        return self._np_random_seed

    def _sample_goals(self, rng: np.random.Generator) -> np.ndarray:
        """float64 [N, 2]: goals uniform in the field, drawn agent after agent (see class
        docstring, Starting State)."""
        cfg = self.config
        h, r = cfg.field_half_size, cfg.goal_radius
        min_sep = 2.0 * r + cfg.collision_distance
        goals = np.zeros((self.n, 2))
        for i in range(self.n):
            for _ in range(MAX_GOAL_DRAWS):
                goal = rng.uniform(-h, h, size=2)
                if np.hypot(*(goal - self._starts[i])) <= r:
                    continue
                if i and np.any(np.hypot(*(goals[:i] - goal).T) <= min_sep):
                    continue
                goals[i] = goal
                break
            else:
                raise RuntimeError(
                    f"could not place the goal of {self.possible_agents[i]} in "
                    f"{MAX_GOAL_DRAWS} draws: {self.n} target areas of radius {r} m, "
                    f"{min_sep} m apart, do not fit in the field of half size {h} m; use "
                    "fewer agents, a smaller goal_radius or collision_distance"
                )
        return goals

    # ------------------------------------------------------------------ episode
    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, dict[str, np.ndarray]], dict[str, dict[str, Any]]]:
        """Start an episode. ``seed`` reseeds ``np_random`` (as ``gymnasium.Env.reset``);
        ``options`` is accepted for API compatibility and unused."""
        if seed is not None:
            self._np_random, self._np_random_seed = seeding.np_random(seed)
        t = self._task
        t.goal[:] = self._sample_goals(self.np_random)
        t.pos[:] = self._starts
        t.heading[:] = START_HEADING
        t.speed[:] = 0.0
        t.turn_rate[:] = 0.0
        self._alive[:] = True
        self._success[:] = False
        self._steps = 0
        self.agents = self.possible_agents[:]
        self._trails = [[p.copy()] for p in t.pos]
        if self.render_mode == "human":
            self.render()
        obs = self._observe()
        return {a: obs[self._index[a]] for a in self.agents}, {a: {} for a in self.agents}

    def step(
        self, actions: dict[str, Any]
    ) -> tuple[
        dict[str, dict[str, np.ndarray]],
        dict[str, float],
        dict[str, bool],
        dict[str, bool],
        dict[str, dict[str, Any]],
    ]:
        if not self.agents:
            raise RuntimeError(
                "step() called with no agent flying (every agent finished, or reset() was "
                "never called); call reset()"
            )
        live = np.flatnonzero(self._alive)  # same order as self.agents
        k, param = self._parse_actions(actions)
        t, cfg = self._task, self.config
        old = t.pos[live]
        pos, heading, speed, turn_rate = step_uav(
            old, t.heading[live], t.speed[live], t.turn_rate[live], k, param, self.dyn
        )
        t.pos[live] = pos
        t.heading[live] = heading
        t.speed[live] = speed
        t.turn_rate[live] = turn_rate
        collided = _collisions(old, pos, cfg.collision_distance)
        crashed = geometry.outside_field(pos, cfg.field_half_size) | collided
        info = {"crashed": crashed}
        achieved, desired = t.achieved_goal()[live], t.desired_goal()[live]
        # The same functions HER calls: step() and relabelling can never disagree.
        reward = self.compute_reward(achieved, desired, info)
        terminated = self.compute_terminated(achieved, desired, info)
        truncated = self.compute_truncated(achieved, desired, info)
        success = terminated & ~crashed
        self._steps += 1
        if self._steps >= self.max_cycles:
            truncated = np.ones_like(truncated)
        self._alive[live] = ~(terminated | truncated)
        self._success[live] = success
        self.agents = [self.possible_agents[i] for i in np.flatnonzero(self._alive)]
        if self.render_mode is not None:
            for i in live.tolist():
                self._trails[i].append(t.pos[i].copy())
        if self.render_mode == "human":
            self.render()
        obs = self._observe()
        names = [self.possible_agents[i] for i in live.tolist()]
        return (
            {a: obs[i] for a, i in zip(names, live.tolist(), strict=True)},
            {a: float(reward[j]) for j, a in enumerate(names)},
            {a: bool(terminated[j]) for j, a in enumerate(names)},
            {a: bool(truncated[j]) for j, a in enumerate(names)},
            {
                a: {
                    "is_success": bool(success[j]),
                    "crashed": bool(crashed[j]),
                    "collided": bool(collided[j]),
                }
                for j, a in enumerate(names)
            },
        )

    def _parse_actions(self, actions: Any) -> tuple[np.ndarray, np.ndarray]:
        """Validate one action per flying agent; return ``k`` int64 [L] and the chosen
        parameter float64 [L] in the order of ``agents``."""
        if not isinstance(actions, dict):
            raise ValueError(
                f"actions must be a dict {{agent: action}} for the flying agents {self.agents}, "
                f"got {type(actions).__name__}"
            )
        extra = [a for a in actions if a not in self.agents]
        if extra:
            unknown = [a for a in extra if a not in self._index]
            if unknown:
                raise ValueError(
                    f"actions for unknown agent(s) {unknown}; agents are {self.possible_agents}"
                )
            raise ValueError(
                f"actions for agent(s) {extra} that are not flying (they finished earlier in "
                f"this episode); give actions only for the flying agents {self.agents}"
            )
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(
                f"no action for the flying agent(s) {missing}; every agent in {self.agents} "
                "needs one"
            )
        split = []
        for agent in self.agents:
            try:
                split.append(self._validators[1].split_action(actions[agent], single=True))
            except ValueError as exc:
                raise ValueError(f"agent {agent!r}: {exc}") from exc
        # Fast path: the whole batch in one call when the actions are alike; any failure
        # falls back to one call per agent, which names the faulty agent.
        if len({k.dtype for k, _ in split}) == 1 and all(len(p) == 2 for _, p in split):
            batch = self._validators[len(split)]
            try:
                return batch.parse_actions(
                    np.concatenate([k for k, _ in split]),
                    [[p[j] for _, p in split] for j in range(batch.num_actions)],
                    actions,
                )
            except ValueError:
                pass
        k = np.empty(len(split), dtype=np.int64)
        param = np.empty(len(split))
        for j, (agent, (k_j, params)) in enumerate(zip(self.agents, split, strict=True)):
            try:
                k_arr, p_arr = self._validators[1].parse_actions(
                    k_j, params, actions[agent], single=True
                )
            except ValueError as exc:
                raise ValueError(f"agent {agent!r}: {exc}") from exc
            k[j], param[j] = k_arr[0], p_arr[0]
        return k, param

    def _observe(self) -> list[dict[str, np.ndarray]]:
        """Per-agent Dict observations (list indexed like ``possible_agents``)."""
        t, h = self._task, self.config.field_half_size
        own = t.observe()
        observation = own["observation"]
        if self.n > 1:
            vel = t.speed[:, None] * np.stack([np.cos(t.heading), np.sin(t.heading)], axis=1)
            o = self._others
            rel_pos = (t.pos[o] - t.pos[:, None, :]) / h  # [N, N-1, 2]
            rel_vel = (vel[o] - vel[:, None, :]) / self.dyn.max_speed
            active = self._alive[o][..., None]  # [N, N-1, 1]
            feats = np.concatenate([rel_pos, rel_vel, np.ones_like(rel_pos[..., :1])], axis=-1)
            feats = np.where(active, feats, 0.0).reshape(self.n, -1)
            observation = np.concatenate([observation, feats.astype(np.float32)], axis=1)
        return [
            {
                "observation": observation[i],
                "achieved_goal": own["achieved_goal"][i],
                "desired_goal": own["desired_goal"][i],
            }
            for i in range(self.n)
        ]

    def state(self) -> np.ndarray:
        """float32 [9 N]: the global state (see class docstring, Observation Space)."""
        t = self._task
        own = t.observe()["observation"]
        extra = np.concatenate(
            [t.goal / self.config.field_half_size, self._alive[:, None]], axis=1
        ).astype(np.float32)
        return np.concatenate([own, extra], axis=1).reshape(-1)

    # ------------------------------------------------------------------ rendering
    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            logger.warn(
                "render() called without a render_mode; pass render_mode='rgb_array' or "
                "'human' to parallel_env()"
            )
            return None
        frame = self._frame()
        if self.render_mode == "rgb_array":
            return frame
        if self._window is None:
            self._window = HumanWindow(self.metadata["name"], self.metadata["render_fps"])
        self._window.show(frame)
        return None

    def _frame(self, size: int = 400) -> np.ndarray:
        """uint8 [size, size, 3]: field, target areas, trails, UAVs (colour per agent)."""
        t, half = self._task, self.config.field_half_size
        extent = half * 1.05
        px = 2.0 * extent / size
        c = Canvas(size, extent)
        c.fill(OUTSIDE)
        c.rect(-half, -half, half, half, BACKGROUND)
        colours = [PALETTE[i % len(PALETTE)] for i in range(self.n)]
        for i, colour in enumerate(colours):
            tint = tuple(int(255 - 0.3 * (255 - v)) for v in colour)
            c.disk(t.goal[i, 0], t.goal[i, 1], self.config.goal_radius, tint)
        for i, colour in enumerate(colours):
            c.disk(t.goal[i, 0], t.goal[i, 1], extent * 0.012, colour)
            for a, b in itertools.pairwise(self._trails[i]):
                c.line(a, b, 0.8 * px, colour)
        for i, colour in enumerate(colours):
            body = colour if self._alive[i] else LANDED if self._success[i] else CRASHED
            pos = t.pos[i]
            tip = pos + extent * 0.06 * np.array([np.cos(t.heading[i]), np.sin(t.heading[i])])
            c.line(pos, tip, 1.2 * px, body)
            c.disk(pos[0], pos[1], extent * 0.02, body)
        return c.frame

    def close(self) -> None:
        if self._window is not None:
            self._window.close()
            self._window = None


def _collisions(old: np.ndarray, new: np.ndarray, distance: float) -> np.ndarray:
    """bool [L]: during the step from ``old`` to ``new`` (float64 [L, 2]) the UAV came within
    ``distance`` of another one. Both move linearly within a step, so the closest approach is
    that of their relative position along one segment: two fast UAVs cannot pass through
    each other between two positions."""
    r0x = old[None, :, 0] - old[:, None, 0]
    r0y = old[None, :, 1] - old[:, None, 1]
    dx = new[None, :, 0] - new[:, None, 0] - r0x
    dy = new[None, :, 1] - new[:, None, 1] - r0y
    dd = dx * dx + dy * dy
    s = np.clip(-(r0x * dx + r0y * dy) / np.where(dd > 0.0, dd, 1.0), 0.0, 1.0)
    cx = r0x + s * dx
    cy = r0y + s * dy
    close = cx * cx + cy * cy <= distance * distance
    np.fill_diagonal(close, False)
    return np.any(close, axis=1)


def parallel_env(**kwargs: Any) -> MultiUAVNavEnv:
    """The PettingZoo ``ParallelEnv`` (options: :class:`MultiUAVNavConfig`, render_mode)."""
    return MultiUAVNavEnv(**kwargs)


def raw_env(**kwargs: Any) -> AECEnv:
    """The AEC version without PettingZoo's order-enforcing wrapper."""
    return parallel_to_aec_wrapper(MultiUAVNavEnv(**kwargs))


def env(**kwargs: Any) -> AECEnv:
    """The AEC version (``pettingzoo.utils.parallel_to_aec``, order-enforcing)."""
    return parallel_to_aec(MultiUAVNavEnv(**kwargs))
