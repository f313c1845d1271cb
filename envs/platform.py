"""``PAMDP/Platform-v0``: the Platform domain (Masson et al. 2016), as gym-platform has it.

The dynamics live once, in :class:`PlatformBatch` (``B`` copies, their state in NumPy arrays,
each copy's action stepped on Python floats); :class:`PlatformEnv` is a batch of one and
:class:`PlatformVectorEnv` a batch of ``num_envs`` (``envs.batch_env``).
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces

from envs.batch_env import BatchEnv, BatchVectorEnv, HybridBatch, clip_float

# Constants of gym-platform (platform_env.py:24-76), with its names.
PLATFORM_HEIGHT = 40.0
PLATFORM_X = np.array([0.0, 475.0, 985.0])
"""Left edge of platforms 1-3: 0, WIDTH1 + GAP1, then + WIDTH2 + GAP2."""
PLATFORM_WIDTH = np.array([250.0, 275.0, 50.0])
GAP = (225.0, 235.0)
RIGHT_BOUND = 1035.0
"""Right end of platform 3 = the total width; reaching it ends the episode (success)."""
SIZE_X, SIZE_Y = 20.0, 30.0
"""Player and enemy box (w, h), anchored at the lower-left corner."""
DT = 0.05
MAX_DX, MAX_DY, MAX_DX_ON = 100.0, 200.0, 70.0
MAX_DDX = (MAX_DX - MAX_DX_ON) / DT
MAX_DDY = MAX_DY / DT
VELOCITY_DECAY = 0.99
GRAVITY = 9.8
NOISE_STD = 0.5 * DT
"""Std of the player's and the enemies' per-sub-step speed noise (PLAYER/ENEMY_NOISE * DT)."""
TAKEOFF_DEV = 1.0
TAKEOFF_DY = (35.0, 25.0)
"""Vertical take-off speed of hop and leap."""
ENEMY_SPEED = 30.0
RUN, HOP = 0, 1
"""Action indices (2 is leap)."""
PARAM_MAX = (30.0, 720.0, 430.0)
SHIFT = np.array([SIZE_X, 0.0, 0.0, ENEMY_SPEED, 0.0, 0.0, 0.0, 0.0, 0.0])
SCALE = np.array(
    [RIGHT_BOUND + SIZE_X, MAX_DX, RIGHT_BOUND, 2 * ENEMY_SPEED, 275.0, 275.0, 235.0, 1035.0, 1.0]
)
_PX = tuple(PLATFORM_X.tolist())
_PW = tuple(PLATFORM_WIDTH.tolist())
_ENEMY_RIGHT = tuple(left + width - SIZE_X for left, width in zip(_PX[:2], _PW[:2], strict=True))
"""The step's constants as Python floats: a sub-step is a few dozen scalar operations, where
NumPy's per-call cost outweighs the arithmetic (docs/envs.md, "Vector envs")."""


class PlatformBatch(HybridBatch):
    """``num`` copies of Platform; see :class:`PlatformEnv` for the rules.

    State, float64: ``pos`` [B, 2] and ``vel`` [B, 2] of the player, ``enemy_x`` [B, 2] and
    ``enemy_dx`` [B, 2] of enemies 1 and 2 (their y is always 40), ``xpos`` [B] (player x at
    the start of the last step, for the reward).
    """

    action_names = ("run", "hop", "leap")
    param_low = ((0.0,), (0.0,), (0.0,))
    param_high = tuple((p,) for p in PARAM_MAX)
    info_keys: ClassVar[dict[str, type]] = {
        "is_success": bool,
        "crashed": bool,
        "hit_enemy": bool,
        "substeps": np.int64,
    }

    def __init__(self, num: int, *, scaled: bool = False) -> None:
        super().__init__(num, scaled=scaled)
        low = -1.0 if scaled else 0.0
        self.observation_space = spaces.Box(low, 1.0, shape=(9,), dtype=np.float32)
        self.pos = np.zeros((num, 2))
        self.vel = np.zeros((num, 2))
        self.enemy_x = np.zeros((num, 2))
        self.enemy_dx = np.zeros((num, 2))
        self.xpos = np.zeros(num)
        self.reset(np.arange(num), [])

    def reset(self, idx: np.ndarray, rngs: list[np.random.Generator]) -> None:
        """The start state is fixed and draws nothing: player at rest at (0, 40), each enemy
        at the right end of its platform moving left at full speed."""
        self.pos[idx] = (0.0, PLATFORM_HEIGHT)
        self.vel[idx] = 0.0
        self.enemy_x[idx] = PLATFORM_X[:2] + PLATFORM_WIDTH[:2] - SIZE_X
        self.enemy_dx[idx] = -ENEMY_SPEED
        self.xpos[idx] = 0.0

    def snapshot(self, i: int) -> dict[str, Any]:
        """Copy ``i``'s state under gym-platform's names (as the reference recordings store it)."""
        return {
            "player_position": self.pos[i].tolist(),
            "player_velocity": self.vel[i].tolist(),
            "enemy1_position": [float(self.enemy_x[i, 0]), PLATFORM_HEIGHT],
            "enemy1_dx": float(self.enemy_dx[i, 0]),
            "enemy2_position": [float(self.enemy_x[i, 1]), PLATFORM_HEIGHT],
            "enemy2_dx": float(self.enemy_dx[i, 1]),
            "xpos": float(self.xpos[i]),
            "on_platforms": _on_platforms(*self.pos[i].tolist()),
        }

    # ------------------------------------------------------------------ step
    def step(
        self, idx: np.ndarray, k: np.ndarray, params: tuple[np.ndarray, ...], rngs: list
    ) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        m = idx.size
        chosen = np.stack([p[:, 0] for p in params], axis=1)[np.arange(m), k]
        param = np.clip(chosen, 0.0, np.asarray(PARAM_MAX)[k])
        reward = np.zeros(m)
        terminated = np.zeros(m, dtype=bool)
        hit = np.zeros(m, dtype=bool)
        substeps = np.zeros(m, dtype=np.int64)
        actions = zip(idx.tolist(), k.tolist(), param.tolist(), strict=True)
        for r, (i, k_i, p_i) in enumerate(actions):
            reward[r], terminated[r], hit[r], substeps[r] = self._act(i, k_i, p_i, rngs[r])
        success = terminated & (self.pos[idx, 0] >= RIGHT_BOUND)
        info = {
            "is_success": success,
            "crashed": terminated & ~success,
            "hit_enemy": hit & ~success,
            "substeps": substeps,
        }
        return reward, terminated, info

    def _act(
        self, i: int, k: int, param: float, rng: np.random.Generator
    ) -> tuple[float, bool, bool, int]:
        """Action ``k`` with its clipped parameter for copy ``i``: gym-platform's ``step``
        (platform_env.py:270-306) sub-step by sub-step, on Python floats. Returns the last
        sub-step's reward, terminated, touched an enemy, and the number of sub-steps."""
        x, y = self.pos[i].tolist()
        vx, vy = self.vel[i].tolist()
        enemy_x = self.enemy_x[i].tolist()
        enemy_dx = self.enemy_dx[i].tolist()
        xpos = x
        self.xpos[i] = xpos
        normal = rng.standard_normal
        on = _on_platforms(x, y)
        time_left = 1.0
        substeps = 0
        while True:
            # One _update (platform_env.py:308-336). The action acts only from a platform; in
            # the air the player falls, whatever k is.
            if not on:
                ax, ay = 0.0, -GRAVITY
            elif k == RUN:
                ax, ay = param / DT, 0.0
            else:
                # Player.jump_to (platform_env.py:532-542): a take-off towards param ahead.
                dy0 = TAKEOFF_DY[k - 1]
                flight = 2.0 * dy0 / GRAVITY + 1.0
                dx0 = clip_float(param / flight - vx, -MAX_DDX, MAX_DY - dy0)
                noise_x = -abs(0.0 + TAKEOFF_DEV * normal())
                noise_y = -abs(0.0 + TAKEOFF_DEV * normal())
                ax, ay = (dx0 + noise_x) / DT, (dy0 + noise_y) / DT
            # Player.accelerate (platform_env.py:510-517); vx never goes negative.
            vx += clip_float(ax, -MAX_DDX, MAX_DDX) * DT
            vy += clip_float(ay, -MAX_DDY, MAX_DDY) * DT
            vx -= abs(0.0 + NOISE_STD * normal())
            vx = clip_float(vx, -MAX_DX, MAX_DX)
            vy = clip_float(vy, -MAX_DY, MAX_DY)
            if vx < 0.0:
                vx = 0.0
            if on:
                vx = clip_float(vx, 0.0, MAX_DX_ON)
            # Only the enemy of the player's half moves (chosen before the player moves).
            j = 1 if x > _PX[1] else 0
            x = clip_float(x + vx * DT, 0.0, RIGHT_BOUND)
            y += vy * DT
            vx *= VELOCITY_DECAY
            enemy_x[j], enemy_dx[j] = _move_enemy(j, enemy_x[j], enemy_dx[j], normal())
            # Platforms in order, each tested after the previous one's push (as the original);
            # none can overlap unless y is below their top.
            if 0.0 - SIZE_Y < y < 0.0 + PLATFORM_HEIGHT:
                for p in range(3):
                    if _inside_platform(p, x, y):
                        x, y, vy = _decollide_platform(p, x, y, vy)
                        vx = 0.0
            e1, e2 = enemy_x
            hit = PLATFORM_HEIGHT - SIZE_Y < y < PLATFORM_HEIGHT + SIZE_Y and (
                e1 - SIZE_X < x < e1 + SIZE_X or e2 - SIZE_X < x < e2 + SIZE_X
            )
            right = x >= RIGHT_BOUND
            reward = ((RIGHT_BOUND - xpos) if right else (x - xpos)) / RIGHT_BOUND
            terminated = y < 0.0 + PLATFORM_HEIGHT or hit or right
            on = _on_platforms(x, y)
            substeps += 1
            # A run lasts 20 sub-steps (1.0 - 20 * 0.05 <= 0); a hop or leap until it lands.
            if k == RUN:
                time_left -= DT
                running = time_left > 0
            else:
                running = not on
            if terminated or not running:
                break
        self.pos[i] = x, y
        self.vel[i] = vx, vy
        self.enemy_x[i] = enemy_x
        self.enemy_dx[i] = enemy_dx
        return reward, terminated, hit, substeps

    # ------------------------------------------------------------------ observation
    def raw_features(self) -> np.ndarray:
        """float64 [B, 9]: gym-platform's state before scaling (platform_env.py:354-402)."""
        x = self.pos[:, 0]
        second = x > PLATFORM_X[1]
        seg = np.where(x < PLATFORM_X[1], 0, np.where(x < PLATFORM_X[2], 1, 2))
        segments = np.array(
            [
                [250.0, 275.0, GAP[0], 0.0, 0.0],
                [275.0, 50.0, GAP[1], PLATFORM_X[1], 0.0],
                [50.0, 0.0, 0.0, PLATFORM_X[2], 0.0],
            ]
        )
        j = second.astype(np.int64)
        rows = np.arange(self.num)
        basic = np.stack([x, self.vel[:, 0], self.enemy_x[rows, j], self.enemy_dx[rows, j]], 1)
        return np.concatenate([basic, segments[seg]], axis=1)

    def observe(self) -> np.ndarray:
        state = (self.raw_features() + SHIFT) / SCALE
        if self.scaled:
            # MP-DQN's ScaledStateWrapper over Box(0, 1): 2 (s - 0) / (1 - 0) - 1.
            state = 2.0 * (state - 0.0) / (1.0 - 0.0) - 1.0
        return state.astype(np.float32)

    # ------------------------------------------------------------------ reference controller
    def reference_action(self) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
        """The scripted controller of :meth:`PlatformVectorEnv.reference_action`: ``k`` int64
        [B] and the parameters ([B, 1] each) from each copy's own state."""
        x, vx = self.pos[:, 0], self.vel[:, 0]
        k = np.full(self.num, RUN, dtype=np.int64)
        run = np.full(self.num, PARAM_MAX[RUN])
        hop = np.full(self.num, PARAM_MAX[HOP])
        first = x < PLATFORM_X[1]
        second = (x >= PLATFORM_X[1]) & (x < PLATFORM_X[2])
        # Platform 1: a run-up, then a short hop over enemy 1 as it comes (parameter 30: the
        # jump takes 30 px/s off the run-up's speed and lands before the edge).
        over = first & (x >= REF_HOP_FROM) & (x < REF_APPROACH[0])
        k[over], hop[over] = HOP, REF_SHORT_HOP
        # Platform 2: one hop from standing (about 107 px), over enemy 2.
        k[second & (x < REF_APPROACH[1])] = HOP
        # Then creep to the take-off point and hop the gap at speed (from >= 30 px/s a full
        # hop covers over 220 px); on platform 3, run off its end.
        zones = (
            (first, REF_APPROACH[0], REF_TAKEOFF[0]),
            (second, REF_APPROACH[1], REF_TAKEOFF[1]),
        )
        for on, start, takeoff in zones:
            near = on & (x >= start)
            go = near & (x >= takeoff - REF_TOLERANCE) & (vx >= REF_MIN_SPEED)
            k[go] = HOP
            creep = near & ~go
            run[creep] = np.clip((takeoff - x[creep]) / REF_RUN_GAIN, 0.0, PARAM_MAX[RUN])
        params = (run[:, None], hop[:, None], np.zeros((self.num, 1)))
        return k, tuple(p.astype(np.float32) for p in params)


# The reference controller's constants (px, px/s): found by a small search, measured by
# tests/envs/test_platform.py.
REF_HOP_FROM = 30.0
REF_SHORT_HOP = 30.0
REF_APPROACH = (150.0, 560.0)
REF_TAKEOFF = (245.0, 740.0)
REF_TOLERANCE = 10.0
REF_MIN_SPEED = 30.0
REF_RUN_GAIN = 10.0
"""A run from standing with parameter p covers about 10 p px (p <= 3.5)."""


def _on_platforms(x: float, y: float) -> bool:
    """Standing on a platform, i.e. above it with y exactly at its top
    (platform_env.py:582-589); only a landing or the start put y there."""
    if y - 0.0 != PLATFORM_HEIGHT:
        return False
    return any(-SIZE_X <= x - left <= width for left, width in zip(_PX, _PW, strict=True))


def _inside_platform(j: int, x: float, y: float) -> bool:
    """The player's box strictly overlaps platform ``j`` (platform_env.py:596-610)."""
    return _PX[j] - SIZE_X < x < _PX[j] + _PW[j] and 0.0 - SIZE_Y < y < 0.0 + PLATFORM_HEIGHT


def _decollide_platform(j: int, x: float, y: float, vy: float) -> tuple[float, float, float]:
    """Push the player out of platform ``j``: the new x, y and vy; the caller stops it
    horizontally (Player.decollide and the ``vx = 0`` after it, platform_env.py:331-334,
    556-580)."""
    left, width = _PX[j], _PW[j]
    new_x = left - SIZE_X if x < left else (left + width if x > left + width - SIZE_X else x)
    top = 0.0 + PLATFORM_HEIGHT
    new_y = 0.0 - SIZE_Y if y < 0.0 else (top if y > top - SIZE_Y else y)
    # Move along one axis: y if x needs no shift, x if y needs none, else the smaller shift.
    if new_x == x or (new_y != y and not abs(x - new_x) < abs(y - new_y)):
        return x, new_y, 0.0
    return new_x, y, vy


def _move_enemy(j: int, ex: float, edx: float, z: float) -> tuple[float, float]:
    """Enemy.update (platform_env.py:475-483) of enemy ``j`` from one standard normal ``z``:
    its new x and dx."""
    left, right = _PX[j], _ENEMY_RIGHT[j]
    # At either end (strict bounds) it turns round; it starts at the right end.
    if not left < ex < right:
        edx = edx * -1
    edx = clip_float(edx + (0.0 + NOISE_STD * z), -ENEMY_SPEED, ENEMY_SPEED)
    return clip_float(ex + edx * DT, left, right), edx


class PlatformEnv(BatchEnv):
    """
    ## Description

    Platform, the side-scroller of Masson, Singh & Konidaris, *Reinforcement Learning with
    Parameterized Actions* (AAAI 2016), as implemented in **gym-platform** by Craig Bester
    (github.com/cycraig/gym-platform at commit e9329879dbb62badbbef89648162c97ba1e4d837,
    ``gym_platform/envs/platform_env.py``, itself based on Warwick Masson's aaai-platformer;
    MIT licence, © 2019 Craig Bester). This is a re-implementation that reproduces that code's
    dynamics, rewards, endings and random draws (``tests/envs/test_platform.py`` replays
    recorded episodes of the original); the code is our own.

    The player starts at the left of three platforms separated by two gaps and must reach the
    right end of the last one. An enemy patrols each of the first two platforms; touching one
    or falling into a gap ends the episode.

    ## Action Space

    ``Tuple((Discrete(3), Tuple((Box(0, 30, (1,)), Box(0, 720, (1,)), Box(0, 430, (1,))))))``,
    float32 parameters in gym-platform's units (px, s). Action ``k`` uses only parameter ``k``.

    | k | action | parameter                                 | min | max | unit |
    |---|--------|-------------------------------------------|-----|-----|------|
    | 0 | run    | speed added per 0.05 s sub-step          | 0   | 30  | px/s |
    | 1 | hop    | horizontal distance aimed at (high jump)  | 0   | 720 | px   |
    | 2 | leap   | horizontal distance aimed at (long jump)  | 0   | 430 | px   |

    Parameters outside the bounds are clipped, as the original does; a wrong shape, a
    non-finite parameter or ``k`` outside 0..2 raises ValueError. Agents that work in [-1, 1]
    rescale with the Box bounds (MP-DQN's ``ScaledParameterisedActionWrapper`` maps the chosen
    action's ``a`` to ``low + (high - low)(a + 1)/2``).

    ## Observation Space

    ``Box(0, 1, (9,), float32)``: gym-platform's state, ``(raw + shift) / scale``. With
    ``scaled=True`` it is MP-DQN's ``ScaledStateWrapper`` of it, ``2 s - 1``, in ``Box(-1, 1)``.

    | index | observation                                         | min | max | unit |
    |-------|-----------------------------------------------------|-----|-----|------|
    | 0     | (player x + 20) / 1055                              | 0   | 1   | -    |
    | 1     | player x speed / 100 (never negative)               | 0   | 1   | -    |
    | 2     | active enemy x / 1035 (see Transition Dynamics)     | 0   | 1   | -    |
    | 3     | (active enemy x speed + 30) / 60                    | 0   | 1   | -    |
    | 4     | width of the player's platform segment / 275        | 0   | 1   | -    |
    | 5     | width of the next platform / 275 (0 on the last)    | 0   | 1   | -    |
    | 6     | next gap / 235 (0 on the last)                      | 0   | 1   | -    |
    | 7     | x where the player's segment starts / 1035          | 0   | 1   | -    |
    | 8     | height difference to the next platform (always 0)   | 0   | 1   | -    |

    The segment of indices 4-7 changes at x = 475 and x = 985 (platform 2's and 3's left
    edges). The original returned ``(state, substeps)``; the number of sub-steps is
    ``info["substeps"]`` here.

    ## Transition Dynamics

    Platforms (x from, to; top at y = 40): [0, 250], [475, 750], [985, 1035]. The player and
    the enemies are 20 x 30 boxes anchored at their lower-left corner. One action runs several
    sub-steps of 0.05 s: a run exactly 20, a hop or leap until the player lands (about 100
    for a leap, 140 for a hop); a terminal sub-step ends the action early. Each sub-step:

    1. On a platform the action acts; in the air the player falls (vy -= 0.49), whatever the
       action. *Run*: vx += p. *Hop* / *leap*: a take-off with vy = 35 / 25 and
       vx += p / t - vx, where t = 2 vy / 9.8 + 1, each minus a |N(0, 1)| noise; the change of
       vx is limited to ±30. Every sub-step then subtracts |N(0, 0.025)| from vx, clips
       (vx, vy) to ±(100, 200) and vx to >= 0; on a platform vx is clipped to [0, 70].
    2. The active enemy is enemy 2 if the player's x > 475, else enemy 1; only it moves. It
       turns at either end of its platform, gets N(0, 0.025) speed noise, keeps |dx| <= 30.
    3. The player moves (x clipped to [0, 1035]), vx decays by 0.99. A player overlapping a
       platform is pushed out along one axis and **stops horizontally**: a landing sets
       y = 40, vy = 0 and vx = 0.

    ## Reward

    ``(x_end - x_start) / 1035`` per step, the progress over the step: the return of an
    episode is its final x / 1035 (1.0 on success). There is no penalty for dying.

    ## Starting State

    Fixed, and drawn without randomness: the player at rest at (0, 40); enemy 1 at x = 230 and
    enemy 2 at x = 730 (the right ends of their patrols), both moving left at 30 px/s.

    ## Episode End

    * Termination: reaching x >= 1035, even in mid-air (success, ``info["is_success"]``);
      falling below the platform tops off a platform, or touching an enemy (either, even the
      one that is not moving) (``info["crashed"]``; ``info["hit_enemy"]`` tells which).
    * Truncation: 200 steps (``max_episode_steps`` at registration, via ``TimeLimit``). The
      original also stopped at 200 (gym 0.10.5's ``TimeLimit``), but reported it as ``done``
      and MP-DQN's agents treated it as terminal (no bootstrapping); here it is a truncation.
      Only standing still on platform 3, which no enemy patrols, lasts that long.

    ``info`` on every step: ``is_success``, ``crashed``, ``hit_enemy`` (bool) and
    ``substeps`` (int, sub-steps the action took).

    ## Arguments

    ``gymnasium.make("PAMDP/Platform-v0", scaled=False)``: ``scaled=True`` gives MP-DQN's
    [-1, 1] observation (above). ``render_mode`` must be None: there is no render.

    ## Quirks of the original, kept

    * A chosen action acts only on the sub-step it starts on a platform; in the air it is
      ignored (the player falls), so the action set has no mid-air control.
    * Every landing (and every side push off a platform) sets vx to 0: each jump starts from
      the speed the previous step built up on the ground.
    * The enemy frozen on the other half still ends the episode if touched; an enemy starts at
      the end of its patrol, so its first update turns it round and it stays put one sub-step.
    * The vx clip to 70 uses the position before the sub-step, so it also binds on take-off.
    * Reaching the end counts in mid-air; the return can drop within an episode when a push
      off a platform moves the player left.
    * The observation's "height difference" is always 0 (all platforms have the same height).

    ## Randomness

    All draws come from ``self.np_random`` (seeded by ``reset(seed=...)``): the same
    ``normal`` draws, in the same order, as gym-platform makes from its ``np_random`` (a
    take-off's two, then the player's, then the active enemy's, every sub-step). The start
    draws nothing. gym-platform's ``seed(s)`` built a ``RandomState`` from a hash of ``s``;
    ``reset(seed=s)`` gives Gymnasium's ``Generator(PCG64(s))`` instead, so seed numbers do
    not carry over; the reference recordings ran the original with that Generator.

    ## Example

    A seeded reset, a full-speed run (20 sub-steps), then a short hop (run by ``make test``):

    >>> import gymnasium as gym
    >>> import numpy as np
    >>> import envs  # registers the PAMDP/ ids
    >>> env = gym.make("PAMDP/Platform-v0")
    >>> obs, info = env.reset(seed=0)
    >>> obs.round(3)
    array([0.019, 0.   , 0.222, 0.   , 0.909, 1.   , 0.957, 0.   , 0.   ],
          dtype=float32)
    >>> none = np.zeros(1, np.float32)
    >>> run = (0, (np.array([30.0], np.float32), none, none))
    >>> obs, reward, terminated, truncated, info = env.step(run)
    >>> round(reward, 4), terminated, truncated
    (0.0652, False, False)
    >>> info
    {'is_success': False, 'crashed': False, 'hit_enemy': False, 'substeps': 20}
    >>> hop = (1, (none, np.array([30.0], np.float32), none))
    >>> obs, reward, terminated, truncated, info = env.step(hop)
    >>> round(reward, 4), info["substeps"], obs[1]  # landed: vx is 0
    (0.1363, 138, np.float32(0.0))

    ## Version History

    * v0: initial version (PAMDP-Bench 0.1), faithful to gym-platform at e932987.
    """

    batch_cls = PlatformBatch


class PlatformVectorEnv(BatchVectorEnv):
    """``num_envs`` copies of :class:`PlatformEnv` stepped in one call.

    The dynamics are :class:`PlatformBatch`'s: one call runs every copy's action, copy after
    copy, each drawing from its own generator exactly as the single env would. Copy ``i`` of
    a vector env reset with seeds ``[s_0, ..., s_{B-1}]`` is the single env reset with
    ``s_i``, step for step; ``reset(seed=s)`` seeds copy ``i`` with ``s + i``, as
    ``SyncVectorEnv`` does. ``info`` holds the single env's keys as arrays with ``_key``
    masks.

    Args:
        num_envs: number of copies.
        max_episode_steps: time limit per copy (truncation); 200 as registered.
        autoreset_mode: ``"NextStep"`` (default, as ``SyncVectorEnv``), ``"SameStep"`` or
            ``"Disabled"`` (see :class:`envs.batch_env.BatchVectorEnv`).
        scaled: MP-DQN's [-1, 1] observation (see :class:`PlatformEnv`).

    Example (run by ``make test``): the reference controller drives every copy to the end in
    nine steps:

    >>> import gymnasium as gym
    >>> import numpy as np
    >>> import envs  # registers the PAMDP/ ids
    >>> vec = gym.make_vec("PAMDP/Platform-v0", num_envs=3, vectorization_mode="vector_entry_point")
    >>> obs, info = vec.reset(seed=0)
    >>> obs.shape
    (3, 9)
    >>> returns = np.zeros(3)
    >>> for _ in range(9):
    ...     obs, reward, terminated, truncated, info = vec.step(vec.unwrapped.reference_action())
    ...     returns += reward
    >>> returns.round(6), terminated, info["is_success"]
    (array([1., 1., 1.]), array([ True,  True,  True]), array([ True,  True,  True]))
    """

    batch_cls = PlatformBatch

    def __init__(
        self, num_envs: int = 1, max_episode_steps: int | None = 200, **kwargs: Any
    ) -> None:
        super().__init__(num_envs, max_episode_steps, **kwargs)

    def reference_action(
        self, live: np.ndarray | None = None
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
        """A scripted controller's action for every copy, computed from the copy's own state:
        ``k`` int64 [B] and the three parameter arrays, float32 [B, 1]. ``live`` (the copies
        still in their episode, as the navigation envs take it) changes nothing: the
        controller keeps no plan, so every copy gets its action.

        On platform 1 it runs up, hops short over enemy 1 as it comes, runs to x = 245 and
        hops the gap at speed; on platform 2 it hops once from standing over enemy 2, runs to
        x = 740 and hops to platform 3; there it runs off the end. Nine steps per episode.
        It reaches the end in 1000 of 1000 episodes (seeds 0-999, first episode of each copy;
        ``tests/envs/test_platform.py`` measures it).
        """
        return self._batch.reference_action()
