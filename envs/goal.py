"""``PAMDP/Goal-v0``: the Robot Soccer Goal domain (Masson et al. 2016), as gym-goal has it.

The dynamics live once, in :class:`GoalBatch` (``B`` copies, their state in NumPy arrays,
each copy's action stepped on Python floats); :class:`GoalEnv` is a batch of one and
:class:`GoalVectorEnv` a batch of ``num_envs`` (``envs.batch_env``).
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces

from envs.batch_env import BatchEnv, BatchVectorEnv, HybridBatch, clip_float

# Constants of gym-goal (config.py:7-50), with its names. The field is x in [0, 20],
# y in [-15, 15]; the goal line is x = 20.
PITCH_LENGTH, PITCH_WIDTH = 40, 30
HALF_LENGTH = PITCH_LENGTH / 2
HALF_WIDTH = PITCH_WIDTH / 2
GOAL_WIDTH, GOAL_DEPTH = 14.02, 2.44
GOAL_HALF = GOAL_WIDTH / 2
GOAL_AREA_LENGTH, GOAL_AREA_WIDTH = 5.5, 18.32
KICKABLE = 0.9 + 0.7
CATCHABLE = 2.0
CATCH_PROBABILITY = 1.0
INERTIA_MOMENT = 5.0
MAX_POWER = 100
MAX_TIME = 100
"""gym-goal's ``max_time``: its 100th step call returns at once (see the env's Quirks)."""


class Body:
    """Constants of one kind of entity (config.py PLAYER_CONFIG / BALL_CONFIG)."""

    def __init__(self, power_rate: float, size: float, rand: float, limit: float, decay: float):
        self.power_rate, self.size, self.rand, self.decay = power_rate, size, rand, decay
        self.accel_max = self.speed_max = limit


PLAYER = Body(power_rate=0.006, size=0.9, rand=0.1, limit=1.0, decay=0.4)
"""The player and the goalie."""
BALL = Body(power_rate=0.027, size=0.4, rand=0.05, limit=2.7, decay=0.94)

KICK_TO, SHOOT_LEFT = 0, 1
"""Action indices (2 is shoot-goal-right)."""
PARAM_LOW = ((0.0, -HALF_WIDTH), (-GOAL_HALF,), (-GOAL_HALF,))
PARAM_HIGH = ((float(PITCH_LENGTH), HALF_WIDTH), (GOAL_HALF,), (GOAL_HALF,))
_DECAYS = (PLAYER.decay, PLAYER.decay, BALL.decay)
_SIZES = (PLAYER.size, PLAYER.size, BALL.size)

# gym-goal's nominal observation bounds (config.py:43-50), used by MP-DQN's scaling.
SCALE_VECTOR = np.array(
    [HALF_LENGTH, PITCH_WIDTH, 2.0, 2.0, 2 * np.pi] * 2 + [HALF_LENGTH, PITCH_WIDTH, 6.0, 6.0]
)
SHIFT_VECTOR = np.array([0.0, HALF_WIDTH, 1.0, 1.0, np.pi] * 2 + [0.0, HALF_WIDTH, 3, 3])
LOW_VECTOR = -SHIFT_VECTOR
HIGH_VECTOR = SCALE_VECTOR - SHIFT_VECTOR
# MP-DQN's GoalObservationWrapper bounds (goal_domain.py:76-92), float32 as gym's Box stores them.
FEATURES17_LOW = np.concatenate([LOW_VECTOR, [-1.0, -1.0, -GOAL_HALF]]).astype(np.float32)
FEATURES17_HIGH = np.concatenate([HIGH_VECTOR, [1.0, 1.0, GOAL_WIDTH]]).astype(np.float32)


class GoalBatch(HybridBatch):
    """``num`` copies of Goal; see :class:`GoalEnv` for the rules.

    State, float64: ``pos`` [B, 3, 2], ``vel`` [B, 3, 2] of player, goalie and ball (entity
    axis in that order), ``ori`` [B, 2] of player and goalie; ``time`` int64 [B] (step calls
    this episode, gym-goal's counter).
    """

    action_names = ("kick-to", "shoot-goal-left", "shoot-goal-right")
    param_low = PARAM_LOW
    param_high = PARAM_HIGH
    info_keys: ClassVar[dict[str, type]] = {
        "is_success": bool,
        "crashed": bool,
        "caught": bool,
        "substeps": np.int64,
    }

    def __init__(self, num: int, *, scaled: bool = False) -> None:
        super().__init__(num, scaled=scaled)
        self.observation_space = _observation_space(scaled)
        self.pos = np.zeros((num, 3, 2))
        self.vel = np.zeros((num, 3, 2))
        self.ori = np.zeros((num, 2))
        self.time = np.zeros(num, dtype=np.int64)

    def reset(self, idx: np.ndarray, rngs: list[np.random.Generator]) -> None:
        """Player at x = 0 and y uniform in [-15, 15] (the only draw), facing (20, 0); the
        ball just kickable in front of it; the goalie on the ball's line to the goal centre."""
        y0 = np.array([rng.uniform(-HALF_WIDTH, HALF_WIDTH) for rng in rngs])
        player = np.stack([np.zeros(idx.size), y0], axis=1)
        facing = _angle(player, np.array([HALF_LENGTH, 0.0]))
        # gym-goal's MACHINE_EPSILON keeps the ball kickable despite cos/sin rounding.
        ball = player + (KICKABLE - 1e-12) * _unit(facing)
        goalie = _keeper_target(ball)
        self.pos[idx] = np.stack([player, goalie, ball], axis=1)
        self.vel[idx] = 0.0
        self.ori[idx] = np.stack([facing, _angle(goalie, ball)], axis=1)
        self.time[idx] = 0

    def snapshot(self, i: int) -> dict[str, Any]:
        """Copy ``i``'s state under gym-goal's names (as the reference recordings store it)."""
        out: dict[str, Any] = {}
        for e, name in enumerate(("player", "goalie", "ball")):
            out[f"{name}_position"] = self.pos[i, e].tolist()
            out[f"{name}_velocity"] = self.vel[i, e].tolist()
            if e < 2:
                out[f"{name}_orientation"] = float(self.ori[i, e])
        out["time"] = int(self.time[i])
        return out

    # ------------------------------------------------------------------ step
    def step(
        self, idx: np.ndarray, k: np.ndarray, params: tuple[np.ndarray, ...], rngs: list
    ) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        m = idx.size
        # The target of the kick: kick-to passes only its x as the target, so numpy
        # broadcasting makes it (x, x); both shoots aim at (20.4, y) with y within the posts.
        kick_x = np.clip(params[0][:, 0], PARAM_LOW[0][0], PARAM_HIGH[0][0])
        shoot_y = np.clip(
            np.where(k == SHOOT_LEFT, params[1][:, 0], params[2][:, 0]), -GOAL_HALF, GOAL_HALF
        )
        reward = np.zeros(m)
        terminated = np.zeros(m, dtype=bool)
        caught = np.zeros(m, dtype=bool)
        substeps = np.zeros(m, dtype=np.int64)
        success = np.zeros(m, dtype=bool)
        actions = zip(idx.tolist(), k.tolist(), kick_x.tolist(), shoot_y.tolist(), strict=True)
        for r, (i, k_i, x_i, y_i) in enumerate(actions):
            shoot = k_i != KICK_TO
            target = (HALF_LENGTH + BALL.size, y_i) if shoot else (x_i, x_i)
            out = self._act(i, shoot, target, rngs[r])
            reward[r], terminated[r], caught[r], substeps[r], success[r] = out
        info = {
            "is_success": success,
            "crashed": terminated & ~success,
            "caught": caught,
            "substeps": substeps,
        }
        return reward, terminated, info

    def _act(
        self, i: int, shoot: bool, target: tuple[float, float], rng: np.random.Generator
    ) -> tuple[float, bool, bool, int, bool]:
        """One action of copy ``i`` towards ``target``: gym-goal's ``step``
        (goal_env.py:107-144) sub-step by sub-step, on Python floats. Returns the last
        sub-step's reward, terminated, caught, the number of sub-steps and scored."""
        self.time[i] += 1
        pos, vel, ori = self.pos[i].tolist(), self.vel[i].tolist(), self.ori[i].tolist()
        if self.time[i] == MAX_TIME:
            # The 100th step call simulates nothing and returns minus the ball's distance.
            return -_goal_distance(*pos[2]), False, False, 0, False
        substeps = 0
        while True:
            reward, end, caught, goal = _substep(pos, vel, ori, target, rng)
            substeps += 1
            # A kick-to lasts until the ball is slow and kickable, a shoot until the end.
            if end or not (shoot or not _can_kick(pos) or _length(*vel[2]) > 0.1):
                break
        self.pos[i], self.vel[i], self.ori[i] = pos, vel, ori
        return reward, end, caught, substeps, goal

    # ------------------------------------------------------------------ observation
    def state14(self) -> np.ndarray:
        """float64 [B, 14]: gym-goal's state (goal_env.py:232-244)."""
        p, v, o = self.pos, self.vel, self.ori
        return np.concatenate(
            [p[:, 0], v[:, 0], o[:, :1], p[:, 1], v[:, 1], o[:, 1:], p[:, 2], v[:, 2]], axis=1
        )

    def observe(self) -> np.ndarray:
        state = self.state14()
        if self.scaled:
            state = mpdqn_scaled(mpdqn_features17(state))
        return state.astype(np.float32)


def mpdqn_features17(state: np.ndarray) -> np.ndarray:
    """float64 [B, 17]: MP-DQN's GoalObservationWrapper (goal_domain.py:66-135) of gym-goal's
    state [B, 14]: the state, the unit vector from goalie to ball, and where the line through
    goalie and ball crosses the goal line, clipped to [-7.01, 14.02]."""
    goalie, ball = state[:, 5:7], state[:, 10:12]
    diff = ball - goalie
    unit = diff / np.linalg.norm(diff, axis=1, keepdims=True)
    same_x = goalie[:, 0] == ball[:, 0]
    dx = np.where(same_x, 1.0, goalie[:, 0] - ball[:, 0])
    grad = (goalie[:, 1] - ball[:, 1]) / dx
    y_int = ball[:, 1] - grad * ball[:, 0]
    proj = np.clip(grad * PITCH_LENGTH / 2 + y_int, -GOAL_HALF, GOAL_WIDTH)
    proj = np.where(same_x, np.where(goalie[:, 1] < ball[:, 1], -GOAL_HALF, GOAL_HALF), proj)
    return np.concatenate([state, unit, proj[:, None]], axis=1)


def mpdqn_scaled(features: np.ndarray) -> np.ndarray:
    """MP-DQN's ScaledStateWrapper (wrappers.py:7-51) over the 17-d features' float32 Box."""
    low = FEATURES17_LOW.astype(np.float64)
    high = FEATURES17_HIGH.astype(np.float64)
    return 2.0 * (features - low) / (high - low) - 1.0


def _observation_space(scaled: bool) -> spaces.Box:
    """Bounds that hold: velocities are clipped per component and the goalie's orientation is
    an atan2; positions and the player's orientation (never wrapped) are unbounded."""
    inf = np.inf
    speed = [-1.0, -1.0], [1.0, 1.0]
    if not scaled:
        low = [-inf, -inf, *speed[0], -inf, -inf, -inf, *speed[0], -np.pi]
        low += [-inf, -inf, -BALL.speed_max, -BALL.speed_max]
        low_a = np.array(low, dtype=np.float32)
        high_a = -low_a
        return spaces.Box(low_a, high_a, dtype=np.float32)
    # Scaled: the bounded entries map into [-1, 1], and so do the two unit-vector entries
    # and the clipped goal-line projection.
    low_a = np.full(17, -np.inf, dtype=np.float32)
    low_a[[2, 3, 7, 8, 9, 12, 13, 14, 15, 16]] = -1.0
    return spaces.Box(low_a, -low_a, dtype=np.float32)


# ---------------------------------------------------------------------- one copy's sub-step
# State of one copy as Python lists: pos and vel [[x, y]] * 3 (player, goalie, ball), ori
# [player, goalie]; the functions below change them in place. Scalar ``math`` on floats: a
# sub-step is a few dozen operations, where NumPy's per-call cost outweighs the arithmetic
# (docs/envs.md, "Vector envs").
Vec = list[float]


def _substep(
    pos: list[Vec], vel: list[Vec], ori: Vec, target: tuple[float, float], rng: np.random.Generator
) -> tuple[float, bool, bool, bool]:
    """One ``_update`` of gym-goal (goal_env.py:146-163) and its terminal check
    (goal_env.py:291-309). Returns reward, end, caught and goal."""
    _player_kick_to(pos, vel, ori, target, rng)
    _goalie_move(pos, vel, ori, rng)
    for e, decay in enumerate(_DECAYS):
        (x, y), (vx, vy) = pos[e], vel[e]
        pos[e] = [x + vx, y + vy]
        vel[e] = [vx * decay, vy * decay]
    for a, b in ((0, 1), (0, 2), (1, 2)):
        _decollide(pos, vel, a, b)
    # A goal first; otherwise the catch test draws (always, even far from the ball), then the
    # field bounds.
    bx, by = pos[2]
    goal = _in_net(bx, by)
    u = 1.0 if goal else rng.random()
    gx, gy = pos[1]
    caught = not goal and u <= CATCH_PROBABILITY and _length(gx - bx, gy - by) < CATCHABLE
    end = goal or caught or not _in_field(bx, by)
    reward = 50.0 if goal else (-_goal_distance(bx, by) if end else 0.0)
    return reward, end, caught, goal


def _player_kick_to(
    pos: list[Vec], vel: list[Vec], ori: Vec, target: tuple[float, float], rng: np.random.Generator
) -> None:
    """Player.kick_to (goal_env.py:639-654): kick the ball towards ``target`` if it is
    kickable, else turn towards it or, already facing it, dash at it."""
    (px, py), (bx, by) = pos[0], pos[2]
    to_ball = math.atan2(by - py, bx - px)
    if _can_kick(pos):
        # Player.kick_power: 1 - 0.25 |angle off| / π - 0.25 distance / KICKABLE.
        off = abs(_norm_angle(to_ball - ori[0]))
        power_w = 1 - 0.25 * off / np.pi - 0.25 * _length(px - bx, py - by) / KICKABLE
        ax = (1 - BALL.decay) * (target[0] - px) - vel[2][0]
        ay = (1 - BALL.decay) * (target[1] - py) - vel[2][1]
        power = _length(ax, ay) / (power_w * BALL.power_rate)
        theta = math.atan2(ay, ax)
        # kick_towards(theta) = kick_ball(theta - orientation), aimed at orientation + that.
        power = clip_float(power, -MAX_POWER, MAX_POWER) * power_w
        aim = ori[0] + (theta - ori[0])
        vel[2] = _accelerate(vel[2], power, aim, BALL, rng)
    elif abs(_norm_angle(ori[0] - to_ball)) < np.pi / 8:
        vel[0] = _accelerate(vel[0], 10.0, ori[0], PLAYER, rng)
    else:
        moment = _norm_angle(to_ball - ori[0])
        ori[0] = ori[0] + moment / (1 + INERTIA_MOMENT * _length(*vel[0]))


def _goalie_move(pos: list[Vec], vel: list[Vec], ori: Vec, rng: np.random.Generator) -> None:
    """Goalie.move (goal_env.py:688-711): intercept a ball heading for the goal, else chase
    where the ball will stop."""
    (gx, gy), (bx, by), (bvx, bvy) = pos[1], pos[2], vel[2]
    end_x, end_y = bx + bvx / (1 - BALL.decay), by + bvy / (1 - BALL.decay)
    dx, dy = end_x - bx, end_y - by
    grad = dy / dx if dx != 0.0 else 0.0
    yint = by - grad * bx
    goal_y = grad * PITCH_LENGTH / 2 + yint
    if (
        end_x > HALF_LENGTH
        and -GOAL_HALF - CATCHABLE <= goal_y <= GOAL_HALF + CATCHABLE
        and grad != 0
    ):
        # The foot of the perpendicular from the goalie onto the ball's path.
        grad2 = -1 / grad
        yint2 = gy - grad2 * gx
        tx = (yint2 - yint) / (grad - grad2)
        ty, power = grad * tx + yint, 20.0
    else:
        tx, ty, power = end_x, end_y, 8.0
    theta = math.atan2(ty - gy, tx - gx)
    vel[1] = _accelerate(vel[1], power, theta, PLAYER, rng)
    ori[1] = theta


def _accelerate(vel: Vec, power: float, theta: float, body: Body, rng: np.random.Generator) -> Vec:
    """Entity.accelerate (goal_env.py:143-153) from three uniform doubles: the angle noise is
    multiplicative, the velocity noise proportional to the speed, and acceleration and
    velocity are clipped per component."""
    rand = body.rand
    theta = (1 + (-rand + (rand - -rand) * rng.random())) * theta
    rmax = rand * _length(*vel)
    noise_x = -rmax + (rmax - -rmax) * rng.random()
    noise_y = -rmax + (rmax - -rmax) * rng.random()
    a, top, speed = power * body.power_rate, body.accel_max, body.speed_max
    vx = vel[0] + clip_float(a * math.cos(theta) + noise_x, -top, top)
    vy = vel[1] + clip_float(a * math.sin(theta) + noise_y, -top, top)
    return [clip_float(vx, -speed, speed), clip_float(vy, -speed, speed)]


def _decollide(pos: list[Vec], vel: list[Vec], a: int, b: int) -> None:
    """Entity.decollide (goal_env.py:155-163) of entities ``a`` and ``b`` if they overlap:
    each moves half the overlap apart along the line of centres; both velocities reverse."""
    reach = _SIZES[a] + _SIZES[b]
    (ax, ay), (bx, by) = pos[a], pos[b]
    dist = _length(ax - bx, ay - by)
    if not dist < reach:
        return
    overlap = (reach - dist) / 2
    away_a, away_b = math.atan2(ay - by, ax - bx), math.atan2(by - ay, bx - ax)
    pos[a] = [ax + overlap * math.cos(away_a), ay + overlap * math.sin(away_a)]
    pos[b] = [bx + overlap * math.cos(away_b), by + overlap * math.sin(away_b)]
    vel[a] = [vel[a][0] * -1, vel[a][1] * -1]
    vel[b] = [vel[b][0] * -1, vel[b][1] * -1]


def _length(x: float, y: float) -> float:
    """goal_env.norm: sqrt(x² + y²)."""
    return math.sqrt(x * x + y * y)


def _norm_angle(a: float) -> float:
    """util.norm_angle: into [-π, π] by repeated ±2π, as its while loops do."""
    while a > np.pi:
        a -= 2 * np.pi
    while a < -np.pi:
        a += 2 * np.pi
    return a


def _can_kick(pos: list[Vec]) -> bool:
    """Player.can_kick: ball within KICKABLE (inclusive) of the player."""
    (px, py), (bx, by) = pos[0], pos[2]
    return _length(px - bx, py - by) <= KICKABLE


def _in_net(x: float, y: float) -> bool:
    return HALF_LENGTH <= x <= HALF_LENGTH + GOAL_DEPTH and -GOAL_HALF <= y <= GOAL_HALF


def _in_field(x: float, y: float) -> bool:
    return 0 <= x <= HALF_LENGTH and -HALF_WIDTH <= y <= HALF_WIDTH


def _goal_distance(x: float, y: float) -> float:
    """Ball.goal_distance (goal_env.py:731-748), with its sign quirk for x >= 20, y < -7.01."""
    if x >= HALF_LENGTH:
        return GOAL_HALF - y if y < -GOAL_HALF else (y - GOAL_HALF if y > GOAL_HALF else 0.0)
    if y < -GOAL_HALF:
        return _length(x - HALF_LENGTH, y - -GOAL_HALF)
    if y > GOAL_HALF:
        return _length(x - HALF_LENGTH, y - GOAL_HALF)
    return HALF_LENGTH - x


# ---------------------------------------------------------------------- the start (arrays)
def _angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """util.angle_between: the direction from ``a`` to ``b`` (atan2)."""
    d = b - a
    return np.arctan2(d[..., 1], d[..., 0])


def _unit(theta: np.ndarray) -> np.ndarray:
    """util.angle_position: (cos, sin) [..., 2]."""
    return np.stack([np.cos(theta), np.sin(theta)], axis=-1)


def _keeper_target(ball: np.ndarray) -> np.ndarray:
    """GoalEnv._keeper_target (goal_env.py:211-230): the goalie's start on the line from the
    ball to the goal centre, within the goal area."""
    bx, by = ball[:, 0], ball[:, 1]
    grad = -by / (HALF_LENGTH - bx)
    yint = by - grad * bx
    edge = np.where(by < -GOAL_AREA_WIDTH / 2, -GOAL_AREA_WIDTH / 2, GOAL_AREA_WIDTH / 2)
    far = bx >= HALF_LENGTH - GOAL_AREA_LENGTH
    xval = np.where(far, (edge - yint) / np.where(far, grad, 1.0), bx)
    xval = np.clip(xval, HALF_LENGTH - GOAL_AREA_LENGTH, HALF_LENGTH)
    yval = np.clip(grad * xval + yint, -GOAL_AREA_WIDTH / 2, GOAL_AREA_WIDTH / 2)
    return np.stack([xval, yval], axis=1)


class GoalEnv(BatchEnv):
    """
    ## Description

    Robot Soccer Goal of Masson, Singh & Konidaris, *Reinforcement Learning with Parameterized
    Actions* (AAAI 2016), as implemented in **gym-goal** by Craig Bester
    (github.com/cycraig/gym-goal at commit 8e142bed61324c38d14295ed0e00f2de3fea9881,
    ``gym_goal/envs/goal_env.py``, ``config.py``, ``util.py``; MIT licence, © 2019 Craig
    Bester), a port of Warwick Masson's aaai-goal (github.com/WarwickMasson/aaai-goal). This is
    a re-implementation that reproduces that code's dynamics, rewards, endings and random
    draws (``tests/envs/test_goal.py`` replays recorded episodes of the original); the code is
    our own.

    A player must score past a goalkeeper on half a pitch (x in [0, 20], y in [-15, 15], the
    goal line at x = 20, the posts at y = ±7.01). The player, the goalie and the ball are
    circles with simplified RoboCup soccer-server physics (unit time steps).

    ## Action Space

    ``Tuple((Discrete(3), Tuple((Box([0, -15], [40, 15]), Box(-7.01, 7.01, (1,)),
    Box(-7.01, 7.01, (1,))))))``, float32 parameters in pitch units. Action ``k`` uses only
    parameter ``k``.

    | k | action            | parameter                        | min          | max        | unit |
    |---|-------------------|----------------------------------|--------------|------------|------|
    | 0 | kick-to           | target (x, y); see Quirks        | (0, -15)     | (40, 15)   | m    |
    | 1 | shoot-goal-left   | y on the goal line aimed at      | -7.01        | 7.01       | m    |
    | 2 | shoot-goal-right  | y on the goal line aimed at      | -7.01        | 7.01       | m    |

    Parameters outside the bounds are clipped, as the original does; a wrong shape, a
    non-finite parameter or ``k`` outside 0..2 raises ValueError. Agents that work in [-1, 1]
    rescale with the Box bounds (as MP-DQN's ``ScaledParameterisedActionWrapper`` does).

    ## Observation Space

    ``Box(14,)``, float32: gym-goal's state, unscaled (its ``scale_state`` is never called).
    gym-goal declared the nominal bounds of the last two columns; the values can leave them,
    so the Box has bounds that hold (infinite where nothing bounds the value).

    | index | observation            | min   | max   | gym-goal's bounds | unit |
    |-------|------------------------|-------|-------|-------------------|------|
    | 0, 1  | player position x, y   | -inf  | inf   | [0, 20], ±15      | m    |
    | 2, 3  | player velocity        | -1    | 1     | ±1                | m/step |
    | 4     | player orientation     | -inf  | inf   | ±π                | rad  |
    | 5, 6  | goalie position x, y   | -inf  | inf   | [0, 20], ±15      | m    |
    | 7, 8  | goalie velocity        | -1    | 1     | ±1                | m/step |
    | 9     | goalie orientation     | -π    | π     | ±π                | rad  |
    | 10, 11| ball position x, y     | -inf  | inf   | [0, 20], ±15      | m    |
    | 12, 13| ball velocity          | -2.7  | 2.7   | ±3                | m/step |

    With ``scaled=True`` it is MP-DQN's observation, ``Box(17,)``: its
    ``GoalObservationWrapper`` appends the unit vector from goalie to ball [14, 15] and where
    the line through goalie and ball crosses the goal line, clipped to [-7.01, 14.02] [16];
    its ``ScaledStateWrapper`` then maps every entry by ``2 (s - low) / (high - low) - 1``
    with gym-goal's bounds above and those of the three features (as float32). Entries 2, 3,
    7-9 and 12-16 lie in [-1, 1]; the others are unbounded.

    The original returned ``(state, substeps)``; the number of sub-steps is
    ``info["substeps"]`` here.

    ## Transition Dynamics

    One action runs sub-steps until it is done: a kick-to until the ball is kickable again
    and slower than 0.1 per step, a shoot **until the episode ends**. Each sub-step:

    1. The player: if the ball is within 1.6 of it, it kicks the ball towards the target
       (the velocity change that would stop the ball there, power at most 100 x kick power,
       ``1 - 0.25 |angle off| / π - 0.25 distance / 1.6``); otherwise it turns towards the ball
       or, already facing it (within π/8), dashes at it.
    2. The goalie: if the ball will cross the goal line between the posts ± 2, it moves
       (power 20) to the nearest point of the ball's path; otherwise it chases the point where
       the ball will stop (power 8), anywhere on the pitch.
    3. Everything moves (position += velocity; velocity × 0.4 for players, × 0.94 for the
       ball); overlapping pairs are pushed apart and their velocities reversed.

    An acceleration gets multiplicative angle noise U(±rand) and velocity noise U(±rand ×
    speed) (rand 0.1 players, 0.05 ball); acceleration and velocity are clipped per component.

    ## Reward

    +50 on a goal; minus the ball's distance to the goal when the episode ends otherwise (see
    Quirks for its sign quirk); 0 on every other step. The time-limit step returns minus the
    distance too.

    ## Starting State

    The player at (0, y0) with y0 uniform in [-15, 15] (the only draw), at rest, facing the
    goal centre (20, 0); the ball 1.6 - 1e-12 in front of it (just kickable); the goalie on
    the line from the ball to the goal centre at x = 14.5, facing the ball.

    ## Episode End

    * Termination: a goal (ball in the net: 20 <= x <= 22.44, |y| <= 7.01;
      ``info["is_success"]``); the goalie catches the ball (within 2 of it;
      ``info["caught"]``); the ball leaves the pitch. A catch or the ball leaving is
      ``info["crashed"]``.
    * Truncation: 100 steps (``max_episode_steps`` at registration). gym-goal has the limit
      inside: its 100th step call simulates nothing and returns ``done`` with minus the
      distance, and MP-DQN's agents treated it as terminal. Here that step keeps its reward and
      is a truncation (``terminated`` False), so an agent can bootstrap. With a larger
      ``max_episode_steps`` the env simulates again after that step, as gym-goal's code would.

    ``info`` on every step: ``is_success``, ``crashed``, ``caught`` (bool) and ``substeps``
    (int; 0 on the time-limit step).

    ## Arguments

    ``gymnasium.make("PAMDP/Goal-v0", scaled=False)``: ``scaled=True`` gives MP-DQN's 17-d
    [-1, 1] observation (above). ``render_mode`` must be None: there is no render.

    ## Quirks of the original, kept

    * **Kick-to targets (x, x):** gym-goal passes only the x parameter as the target, and
      NumPy broadcasting makes it the point (x, x); the y parameter is ignored. Masson's
      aaai-goal code has the same line. Its x bound of 40 puts the target beyond the goal.
    * **Both shoot actions are one action:** actions 1 and 2 run the same code with the same
      bounds; only the parameter slot differs ("left" and "right" exist in agents'
      initialisations only).
    * A shoot step chases and re-kicks until the episode ends; random actions end almost every
      episode within one step.
    * The 100th step call returns minus the distance without simulating (above).
    * The distance behind the goal line below the goal is ``7.01 - y`` (= 7.01 + |y|) where
      ``|y| - 7.01`` was presumably meant.
    * The goalie's catch test draws a random number on every sub-step the ball is not in the
      net, even when far away (the catch probability is 1).
    * The player's orientation is never wrapped; angle noise is proportional to the angle, so
      kicks at angle 0 have none.

    ## Randomness

    All draws come from ``self.np_random`` (seeded by ``reset(seed=...)``): the same
    ``uniform`` and ``random`` draws, in the same order, as gym-goal makes (the start's y0;
    per sub-step the player's kick or dash, the goalie, the catch test). gym-goal's ``seed(s)``
    called ``reset()`` itself, consuming one draw before the caller's first reset, from a
    ``RandomState`` built from a hash of ``s``. Here ``reset(seed=s)`` seeds Gymnasium's
    ``Generator(PCG64(s))`` and the reset's own draw is the first; the reference recordings
    ran the original with that Generator (its ``random_sample`` as ``Generator.random``).

    ## Example

    Kick the ball to (0, 0) (drawing the goalie out), then shoot low past it (run by
    ``make test``):

    >>> import gymnasium as gym
    >>> import numpy as np
    >>> import envs  # registers the PAMDP/ ids
    >>> env = gym.make("PAMDP/Goal-v0")
    >>> obs, info = env.reset(seed=0)
    >>> obs[[0, 1, 5, 6, 10, 11]].round(2)  # player, goalie and ball positions
    array([ 0.  ,  4.11, 14.5 ,  1.13,  1.57,  3.79], dtype=float32)
    >>> zeros = np.zeros(1, np.float32)
    >>> kick_to = (0, (np.array([0.0, 0.0], np.float32), zeros, zeros))
    >>> obs, reward, terminated, truncated, info = env.step(kick_to)
    >>> reward, terminated, info
    (0.0, False, {'is_success': False, 'crashed': False, 'caught': False, 'substeps': 35})
    >>> obs[[5, 6]].round(2)  # the goalie came out
    array([11.81,  0.9 ], dtype=float32)
    >>> shoot = (2, (np.zeros(2, np.float32), zeros, np.array([-5.0], np.float32)))
    >>> obs, reward, terminated, truncated, info = env.step(shoot)
    >>> reward, terminated, info
    (50.0, True, {'is_success': True, 'crashed': False, 'caught': False, 'substeps': 60})

    ## Version History

    * v0: initial version (PAMDP-Bench 0.1), faithful to gym-goal at 8e142be.
    """

    batch_cls = GoalBatch


class GoalVectorEnv(BatchVectorEnv):
    """``num_envs`` copies of :class:`GoalEnv` stepped in one call.

    The dynamics are :class:`GoalBatch`'s: one call runs every copy's action, copy after copy,
    each drawing from its own generator exactly as the single env would. Copy ``i`` of a
    vector env reset with seeds ``[s_0, ..., s_{B-1}]`` is the single env reset with ``s_i``,
    step for step; ``reset(seed=s)`` seeds copy ``i`` with ``s + i``, as ``SyncVectorEnv``
    does. ``info`` holds the single env's keys as arrays with
    ``_key`` masks.

    No reference controller is provided: the simple rules tried (kick-to, then shoot to the
    side the goalie leaves open) scored in about 30% of episodes.

    Args:
        num_envs: number of copies.
        max_episode_steps: time limit per copy (truncation); 100 as registered.
        autoreset_mode: ``"NextStep"`` (default, as ``SyncVectorEnv``), ``"SameStep"`` or
            ``"Disabled"`` (see :class:`envs.batch_env.BatchVectorEnv`).
        scaled: MP-DQN's 17-d [-1, 1] observation (see :class:`GoalEnv`).

    Example (run by ``make test``): copy ``i`` of a vector env reset with ``seed`` is the single
    env reset with ``seed + i``:

    >>> import gymnasium as gym
    >>> import numpy as np
    >>> import envs  # registers the PAMDP/ ids
    >>> vec = gym.make_vec("PAMDP/Goal-v0", num_envs=3, vectorization_mode="vector_entry_point")
    >>> obs, info = vec.reset(seed=0)
    >>> obs.shape
    (3, 14)
    >>> single, _ = gym.make("PAMDP/Goal-v0").reset(seed=2)
    >>> bool(np.array_equal(obs[2], single))
    True
    >>> k = np.array([0, 1, 2])
    >>> y = np.full((3, 1), 5.0, np.float32)
    >>> kick_to = np.zeros((3, 2), np.float32)
    >>> obs, reward, terminated, truncated, info = vec.step((k, (kick_to, y, -y)))
    >>> info["substeps"], terminated
    (array([35, 12, 14]), array([False,  True,  True]))
    """

    batch_cls = GoalBatch

    def __init__(
        self, num_envs: int = 1, max_episode_steps: int | None = MAX_TIME, **kwargs: Any
    ) -> None:
        super().__init__(num_envs, max_episode_steps, **kwargs)
