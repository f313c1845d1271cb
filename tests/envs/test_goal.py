"""``PAMDP/Goal-v0`` against the original gym-goal, and its own contract.

Fidelity: every episode recorded from gym-goal (``tests/envs/data/goal_reference.json``, its
header names the commit and the protocol) is replayed with the same seed and actions:
observations, rewards, terminations, sub-step counts, the full state after every step, the
number of random draws and MP-DQN's 17-d scaled observation must agree (tolerances in
``tests.helpers.standard_envs``). Then: the vector env copy for copy against
``SyncVectorEnv``, the spaces, seeding, every ending, the documented quirks and action
validation.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils import seeding
from gymnasium.utils.env_checker import check_env

import envs
from envs.goal import GoalEnv, GoalVectorEnv
from tests.helpers.standard_envs import (
    STATE_RTOL,
    assert_draws,
    assert_obs,
    assert_replays_mpdqn_observations,
    assert_state,
    assert_vector_matches_sync,
    load_reference,
    one_action,
    random_actions,
    recorded_action,
)

ENV_ID = "PAMDP/Goal-v0"
REFERENCE = load_reference("goal")
EPISODES = REFERENCE["episodes"]
ZERO1 = np.zeros(1, np.float32)
ZERO2 = np.zeros(2, np.float32)


def _kick_to(x: float, y: float = 0.0) -> tuple[int, tuple[np.ndarray, ...]]:
    return 0, (np.array([x, y], np.float32), ZERO1, ZERO1)


def _shoot(k: int, y: float) -> tuple[int, tuple[np.ndarray, ...]]:
    params = [ZERO2, ZERO1, ZERO1]
    params[k] = np.array([y], np.float32)
    return k, tuple(params)


# ---------------------------------------------------------------------------------- fidelity
def test_reference_header_names_the_original() -> None:
    source = REFERENCE["source"]
    assert source["repo"] == "cycraig/gym-goal"
    assert source["commit"] == "8e142bed61324c38d14295ed0e00f2de3fea9881"
    assert source["versions"]["gym"] == "0.10.5"
    assert {e["ending"] for e in EPISODES} == {"caught", "goal", "out", "time_limit"}


@pytest.mark.parametrize("episode", EPISODES, ids=lambda e: f"{e['episode']}-{e['kind']}")
def test_replays_the_recorded_episode(episode: dict) -> None:
    env = gym.make(ENV_ID)
    seed = episode["env_seed"]
    obs, _ = env.reset(seed=seed)
    batch = env.unwrapped.batch
    assert_obs(obs, episode["start"]["obs"], "reset")
    assert_state(batch.snapshot(0), episode["start"]["state"], "reset")
    draws = episode["start"]["draws"]
    assert draws == 1  # the start's y, the only draw of a reset
    assert_draws(env.unwrapped.np_random, seed, draws, "uniform", "reset")
    time_limit = episode["ending"] == "time_limit"
    total = 0.0
    for t, step in enumerate(episode["steps"]):
        where = f"episode {episode['episode']} step {t + 1}"
        last = t + 1 == len(episode["steps"])
        obs, reward, terminated, truncated, info = env.step(recorded_action(step))
        assert_obs(obs, step["obs"], where)
        np.testing.assert_allclose(reward, step["reward"], rtol=STATE_RTOL, err_msg=where)
        assert_state(batch.snapshot(0), step["state"], where)
        # gym-goal's 100th step is done; here it is the time limit's truncation.
        expected = (False, True) if time_limit and last else (step["terminal"], False)
        assert (terminated, truncated) == expected, where
        assert info["substeps"] == step["substeps"], where
        draws += step["draws"]
        assert_draws(env.unwrapped.np_random, seed, draws, "uniform", where)
        total += reward
    # the recording ends where the original episode ended: ours must end there too
    assert terminated or truncated, (
        f"episode {episode['episode']}: still running after the last step"
    )
    np.testing.assert_allclose(total, episode["return"], rtol=STATE_RTOL)
    expected_info = {
        "goal": {"is_success": True, "crashed": False, "caught": False},
        "caught": {"is_success": False, "crashed": True, "caught": True},
        "out": {"is_success": False, "crashed": True, "caught": False},
        "time_limit": {"is_success": False, "crashed": False, "caught": False},
    }[episode["ending"]]
    assert {key: info[key] for key in expected_info} == expected_info


@pytest.mark.parametrize("episode", EPISODES[10:20], ids=lambda e: str(e["episode"]))
def test_scaled_observation_is_mpdqns(episode: dict) -> None:
    assert_replays_mpdqn_observations(ENV_ID, episode)


# ---------------------------------------------------------------------------------- vector env
@pytest.mark.parametrize(("mode", "steps"), [("NextStep", 60), ("SameStep", 40), ("Disabled", 1)])
def test_vector_env_equals_single_envs_copy_for_copy(mode: str, steps: int) -> None:
    space = gym.make(ENV_ID).action_space
    ended = assert_vector_matches_sync(
        ENV_ID, [3, 1, 4, 1, 5], steps, mode, lambda rng, n: random_actions(space, rng, n)
    )
    assert mode == "Disabled" or ended > 10


def test_vector_env_reaches_the_time_limit_step() -> None:
    # kick-to x = 0 from a start near y = 0 barely moves the ball: the episode lasts (the
    # seeds of the recorded time-limit episodes), and its 100th step is gym-goal's no-op.
    seeds = [e["env_seed"] for e in EPISODES if e["ending"] == "time_limit"]
    still = (np.zeros(2, np.int64), (np.zeros((2, 2), np.float32), *(np.zeros((2, 1)),) * 2))
    ended = assert_vector_matches_sync(ENV_ID, seeds, 101, "NextStep", lambda rng, n: still)
    assert ended == 2


def test_vector_seed_int_seeds_copy_i_with_seed_plus_i() -> None:
    a, b = GoalVectorEnv(3), GoalVectorEnv(3)
    obs_a, _ = a.reset(seed=10)
    obs_b, _ = b.reset(seed=[10, 11, 12])
    np.testing.assert_array_equal(obs_a, obs_b)


# ---------------------------------------------------------------------------------- spaces
# Gymnasium's checker advises [-1, 1] actions and finite observation bounds; these envs keep
# the original's units, and positions and the player's orientation are unbounded.
@pytest.mark.filterwarnings("ignore:.*symmetric and normalized")
@pytest.mark.filterwarnings("ignore:.*observation space m.* value is -?infinity")
@pytest.mark.parametrize("scaled", [False, True])
def test_spaces(scaled: bool) -> None:
    env = gym.make(ENV_ID, scaled=scaled)
    space = env.action_space
    assert isinstance(space, gym.spaces.Tuple) and space[0] == gym.spaces.Discrete(3)
    lows, highs = [(0.0, -15.0), (-7.01,), (-7.01,)], [(40.0, 15.0), (7.01,), (7.01,)]
    for box, low, high in zip(space[1], lows, highs, strict=True):
        assert box.dtype == np.float32 and box.shape == (len(low),)
        np.testing.assert_array_equal(box.low, np.float32(low))
        np.testing.assert_array_equal(box.high, np.float32(high))
    obs_space = env.observation_space
    assert obs_space.shape == ((17,) if scaled else (14,)) and obs_space.dtype == np.float32
    obs, _ = env.reset(seed=0)
    rng = np.random.default_rng(1)
    for _ in range(40):
        assert obs_space.contains(obs)
        obs, _, terminated, truncated, _ = env.step(one_action(random_actions(space, rng, 1), 0))
        if terminated or truncated:
            assert obs_space.contains(obs)
            obs, _ = env.reset()
    check_env(env.unwrapped, skip_render_check=True)
    assert gym.spec(ENV_ID).max_episode_steps == 100
    assert ENV_ID in envs.STANDARD_ENV_IDS and ENV_ID not in envs.ENV_IDS


def test_seeded_determinism_and_the_start() -> None:
    env = gym.make(ENV_ID)
    a, _ = env.reset(seed=42)
    b, _ = env.reset(seed=42)
    c, _ = env.reset(seed=43)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    # The start's only draw is the first of the seeded generator (no hidden draw by seed()).
    y0 = seeding.np_random(42)[0].uniform(-15.0, 15.0)
    assert (a[0], a[1]) == (0.0, np.float32(y0))
    assert a[5] == np.float32(14.5)


def test_invalid_actions_raise_with_the_bounds() -> None:
    env = GoalEnv()
    env.reset(seed=0)
    for bad in [
        (3, (ZERO2, ZERO1, ZERO1)),
        (0, (ZERO1, ZERO1, ZERO1)),
        (1, (ZERO2, np.array([np.inf], np.float32), ZERO1)),
        (1.0, (ZERO2, ZERO1, ZERO1)),
    ]:
        with pytest.raises(ValueError, match=r"7\.01"):
            env.step(bad)


# ---------------------------------------------------------------------------------- quirks
def _outcome(action: tuple, seed: int = 12, steps: int = 1) -> list:
    env = gym.make(ENV_ID)
    env.reset(seed=seed)
    out = []
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(action)
        out.append((obs.tolist(), reward, terminated, truncated, info))
    return out


def test_kick_to_ignores_y_and_targets_x_x() -> None:
    assert _outcome(_kick_to(6.0, -12.0)) == _outcome(_kick_to(6.0, 9.0))
    # Player at (5, -5) with the ball at rest in front of it and the goalie far away:
    # kick-to (10, -5) aims at (10, 10): the ball travels about (10, 10) - player = (5, 15)
    # (the kick stops it there relative to the player), to about (11, 10), not (11, -5).
    env = GoalEnv()
    env.reset(seed=12)
    env.batch.pos[0] = [(5.0, -5.0), (19.0, -14.0), (6.0, -5.0)]
    env.batch.ori[0, 0] = 0.0
    *_, info = env.step(_kick_to(10.0, -5.0))
    assert not info["crashed"]
    np.testing.assert_allclose(env.batch.pos[0, 2], (11.0, 10.0), atol=1.0)


def test_both_shoot_actions_are_one_action() -> None:
    assert _outcome(_shoot(1, 4.0)) == _outcome(_shoot(2, 4.0))
    assert _outcome(_shoot(1, 4.0)) != _outcome(_shoot(1, -4.0))


def test_a_shoot_step_runs_until_the_episode_ends() -> None:
    for seed in range(5):
        ((_, _, terminated, _, info),) = _outcome(_shoot(1, 3.0), seed=seed)
        assert terminated and info["substeps"] > 1


def test_hundredth_step_simulates_nothing_and_returns_minus_the_distance() -> None:
    env = GoalEnv()  # no TimeLimit: the env's own counter
    env.reset(seed=0)
    batch = env.batch
    batch.time[0] = 99
    batch.pos[0, 2] = (21.0, -9.0)  # behind the goal line, below the goal
    before = batch.snapshot(0)
    _, reward, terminated, truncated, info = env.step(_shoot(1, 0.0))
    after = batch.snapshot(0)
    before.pop("time")  # set to 99 above
    assert after.pop("time") == 100
    assert after == before and info["substeps"] == 0
    # The sign quirk: 7.01 - y = 7.01 + 9 (|y| - 7.01 = 1.99 was presumably meant).
    assert (reward, terminated, truncated) == (-(7.01 - -9.0), False, False)
    assert not (info["is_success"] or info["crashed"])


def test_goal_distance() -> None:
    env = GoalEnv()
    env.reset(seed=0)
    cases = [
        ((15.0, 2.0), 5.0),  # in front of the goal: to the goal line
        ((19.0, -10.0), np.hypot(1.0, 10.0 - 7.01)),  # in front, beside it: to the post
        ((19.0, -7.01), 1.0),
        ((20.0, 10.01), 10.01 - 7.01),  # behind the line, above: to the post's y
        ((21.0, 3.0), 0.0),  # in the net
    ]
    for ball, distance in cases:
        env.batch.time[0] = 99
        env.batch.pos[0, 2] = ball
        _, reward, *_ = env.step(_kick_to(0.0))
        np.testing.assert_allclose(reward, -distance, rtol=1e-12)
