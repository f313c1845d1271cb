"""``PAMDP/Platform-v0`` against the original gym-platform, and its own contract.

Fidelity: every episode recorded from gym-platform (``tests/envs/data/platform_reference.json``,
its header names the commit and the protocol) is replayed with the same seed and actions:
observations, rewards, terminations, sub-step counts, the full state after every step and the
number of random draws must agree (tolerances in ``tests.helpers.standard_envs``). Then: the
vector env copy for copy against ``SyncVectorEnv``, the spaces, seeding, every ending, the
documented quirks, action validation and the reference controller's success rate.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import envs
from envs.platform import PlatformBatch, PlatformEnv, PlatformVectorEnv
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

ENV_ID = "PAMDP/Platform-v0"
REFERENCE = load_reference("platform")
EPISODES = REFERENCE["episodes"]
NONE = np.zeros(1, np.float32)


def _action(k: int, p: float) -> tuple[int, tuple[np.ndarray, ...]]:
    params = [NONE, NONE, NONE]
    params[k] = np.array([p], np.float32)
    return k, tuple(params)


RUN_UP = _action(0, 30.0)


# ---------------------------------------------------------------------------------- fidelity
def test_reference_header_names_the_original() -> None:
    source = REFERENCE["source"]
    assert source["repo"] == "cycraig/gym-platform"
    assert source["commit"] == "e9329879dbb62badbbef89648162c97ba1e4d837"
    assert source["versions"]["gym"] == "0.10.5"
    assert {e["ending"] for e in EPISODES} == {"enemy", "end", "fall", "time_limit"}


@pytest.mark.parametrize("episode", EPISODES, ids=lambda e: f"{e['episode']}-{e['kind']}")
def test_replays_the_recorded_episode(episode: dict) -> None:
    env = gym.make(ENV_ID)
    seed = episode["env_seed"]
    obs, info = env.reset(seed=seed)
    batch = env.unwrapped.batch
    assert_obs(obs, episode["start"]["obs"], "reset")
    assert_state(_state(batch), episode["start"]["state"], "reset")
    draws = 0
    total = 0.0
    for t, step in enumerate(episode["steps"]):
        where = f"episode {episode['episode']} step {t + 1}"
        obs, reward, terminated, truncated, info = env.step(recorded_action(step))
        assert_obs(obs, step["obs"], where)
        np.testing.assert_allclose(reward, step["reward"], rtol=STATE_RTOL, err_msg=where)
        assert_state(_state(batch), step["state"], where)
        assert (terminated, truncated) == (step["terminal"], step["time_limit"]), where
        assert info["substeps"] == step["substeps"], where
        draws += step["draws"]
        assert_draws(env.unwrapped.np_random, seed, draws, "normal", where)
        total += reward
    # the recording ends where the original episode ended: ours must end there too
    assert terminated or truncated, (
        f"episode {episode['episode']}: still running after the last step"
    )
    np.testing.assert_allclose(total, episode["return"], rtol=STATE_RTOL)
    # The return telescopes to the final x / 1035 (no death penalty).
    np.testing.assert_allclose(total, batch.pos[0, 0] / 1035.0, rtol=STATE_RTOL)
    expected = {
        "end": {"is_success": True, "crashed": False, "hit_enemy": False},
        "enemy": {"is_success": False, "crashed": True, "hit_enemy": True},
        "fall": {"is_success": False, "crashed": True, "hit_enemy": False},
        "time_limit": {"is_success": False, "crashed": False, "hit_enemy": False},
    }[episode["ending"]]
    assert {key: info[key] for key in expected} == expected


@pytest.mark.parametrize("episode", EPISODES[10:16], ids=lambda e: str(e["episode"]))
def test_scaled_observation_is_mpdqns(episode: dict) -> None:
    assert_replays_mpdqn_observations(ENV_ID, episode)


def _state(batch: PlatformBatch) -> dict:
    state = batch.snapshot(0)
    del state["on_platforms"]
    return state


# ---------------------------------------------------------------------------------- vector env
@pytest.mark.parametrize(("mode", "steps"), [("NextStep", 40), ("SameStep", 25), ("Disabled", 1)])
def test_vector_env_equals_single_envs_copy_for_copy(mode: str, steps: int) -> None:
    space = gym.make(ENV_ID).action_space
    ended = assert_vector_matches_sync(
        ENV_ID, [7, 3, 7, 11], steps, mode, lambda rng, n: random_actions(space, rng, n)
    )
    assert mode == "Disabled" or ended > 4


def test_vector_env_truncates_as_time_limit() -> None:
    # Standing still for 5 steps: nothing ends it before the limit.
    stand = (np.zeros(3, np.int64), (np.zeros((3, 1), np.float32),) * 3)
    ended = assert_vector_matches_sync(
        ENV_ID, [0, 1, 2], 6, "NextStep", lambda rng, n: stand, max_episode_steps=5
    )
    assert ended == 3


def test_vector_seed_int_seeds_copy_i_with_seed_plus_i() -> None:
    a, b = PlatformVectorEnv(3), PlatformVectorEnv(3)
    a.reset(seed=10)
    b.reset(seed=[10, 11, 12])
    actions = random_actions(a.single_action_space, np.random.default_rng(0), 3)
    for x, y in zip(a.step(actions), b.step(actions), strict=True):
        if isinstance(x, np.ndarray):
            np.testing.assert_array_equal(x, y)


# ---------------------------------------------------------------------------------- spaces
# Gymnasium's checker advises [-1, 1] actions; the env keeps the original's units.
@pytest.mark.filterwarnings("ignore:.*symmetric and normalized")
@pytest.mark.parametrize("scaled", [False, True])
def test_spaces(scaled: bool) -> None:
    env = gym.make(ENV_ID, scaled=scaled)
    space = env.action_space
    assert isinstance(space, gym.spaces.Tuple) and space[0] == gym.spaces.Discrete(3)
    for box, high in zip(space[1], (30.0, 720.0, 430.0), strict=True):
        assert box.dtype == np.float32 and box.shape == (1,)
        assert (box.low[0], box.high[0]) == (0.0, high)
    obs_space = env.observation_space
    assert obs_space.shape == (9,) and obs_space.dtype == np.float32
    assert (obs_space.low.min(), obs_space.high.max()) == ((-1.0 if scaled else 0.0), 1.0)
    obs, _ = env.reset(seed=0)
    rng = np.random.default_rng(1)
    for _ in range(30):
        assert obs_space.contains(obs)
        obs, _, terminated, truncated, _ = env.step(one_action(random_actions(space, rng, 1), 0))
        if terminated or truncated:
            obs, _ = env.reset()
    check_env(env.unwrapped, skip_render_check=True)
    assert gym.spec(ENV_ID).max_episode_steps == 200
    assert ENV_ID in envs.STANDARD_ENV_IDS and ENV_ID not in envs.ENV_IDS


def test_seeded_determinism() -> None:
    def rollout(seed: int) -> list[float]:
        env = gym.make(ENV_ID)
        env.reset(seed=seed)
        rng = np.random.default_rng(5)
        out = []
        for _ in range(12):
            obs, reward, terminated, truncated, _ = env.step(
                one_action(random_actions(env.action_space, rng, 1), 0)
            )
            out += [*obs.tolist(), reward]
            if terminated or truncated:
                env.reset()
        return out

    assert rollout(4) == rollout(4)
    assert rollout(4) != rollout(5)


def test_invalid_actions_raise_with_the_bounds() -> None:
    env = PlatformEnv()
    env.reset(seed=0)
    for bad in [
        (3, (NONE, NONE, NONE)),
        (0, (NONE, NONE)),
        (0, (np.zeros(2, np.float32), NONE, NONE)),
        (0, (np.array([np.nan], np.float32), NONE, NONE)),
        (np.array([0]), (NONE, NONE, NONE)),
    ]:
        with pytest.raises(ValueError, match="720"):
            env.step(bad)


# ---------------------------------------------------------------------------------- quirks
def _env_at(x: float, y: float, vx: float = 0.0) -> PlatformEnv:
    env = PlatformEnv()
    env.reset(seed=0)
    env.batch.pos[0] = (x, y)
    env.batch.vel[0] = (vx, 0.0)
    return env


def test_mid_air_actions_are_ignored() -> None:
    # Just above the first gap, the player falls in within a run's 20 sub-steps, whatever it
    # chose: the three actions give one outcome.
    results = []
    for action in (RUN_UP, _action(1, 700.0), _action(2, 400.0)):
        env = _env_at(300.0, 41.0, vx=20.0)
        obs, reward, terminated, _, info = env.step(action)
        results.append((obs.tolist(), reward, terminated, info, env.batch.pos.tolist()))
    assert results[0] == results[1] == results[2]
    assert results[0][2] and results[0][3]["crashed"] and results[0][3]["substeps"] < 20


def test_landing_stops_the_player() -> None:
    env = gym.make(ENV_ID)
    env.reset(seed=0)
    env.step(RUN_UP)
    assert env.unwrapped.batch.vel[0, 0] > 60
    *_, info = env.step(_action(1, 30.0))
    batch = env.unwrapped.batch
    assert not info["crashed"] and info["substeps"] > 100
    assert (batch.pos[0, 1], batch.vel[0, 0], batch.vel[0, 1]) == (40.0, 0.0, 0.0)


def test_a_run_is_twenty_substeps_and_clips_its_parameter() -> None:
    a, b = gym.make(ENV_ID), gym.make(ENV_ID)
    a.reset(seed=3)
    b.reset(seed=3)
    out_a = a.step(_action(0, 30.0))
    out_b = b.step(_action(0, 500.0))  # clipped to 30, as the original
    assert out_a[4]["substeps"] == 20
    np.testing.assert_array_equal(out_a[0], out_b[0])
    assert out_a[1:] == out_b[1:]


def test_enemies_frozen_and_first_update_turns_round() -> None:
    env = gym.make(ENV_ID)
    env.reset(seed=0)
    env.step(_action(0, 0.0))
    batch = env.unwrapped.batch
    # Enemy 1 turned round on its first sub-step and stood, then walked 19 sub-steps left.
    assert abs(batch.enemy_x[0, 0] - (230.0 - 19 * 30.0 * 0.05)) < 0.2
    # Enemy 2 does not move while the player is on the first half.
    assert (batch.enemy_x[0, 1], batch.enemy_dx[0, 1]) == (730.0, -30.0)


def test_success_counts_in_mid_air() -> None:
    """The recorded episode that reaches the end does so in mid-air (y > 40, the platforms'
    top), so the replay above, which checks our termination step for step, covers a success
    in the air: this checks that the recording holds that case, it does not run the env."""
    episode = next(e for e in EPISODES if e["ending"] == "end")
    assert episode["steps"][-1]["state"]["player_position"][1] > 40.0


def test_start_state_draws_nothing() -> None:
    env = gym.make(ENV_ID)
    obs_a, _ = env.reset(seed=1)
    obs_b, _ = env.reset(seed=2)
    np.testing.assert_array_equal(obs_a, obs_b)
    assert_draws(env.unwrapped.np_random, 2, 0, "normal", "reset")


# ---------------------------------------------------------------------------------- controller
def test_reference_controller_reaches_the_end_in_every_episode() -> None:
    """The success rate PlatformVectorEnv.reference_action's docstring states."""
    n = 1000
    vec = PlatformVectorEnv(n)
    vec.reset(seed=list(range(n)))
    done = np.zeros(n, dtype=bool)
    success = np.zeros(n, dtype=bool)
    for _ in range(200):
        k, params = vec.reference_action()
        assert vec.action_space.contains((k, params))
        _, _, terminated, truncated, info = vec.step((k, params))
        success |= ~done & info["is_success"]
        done |= terminated | truncated
        if done.all():
            break
    assert int(success.sum()) == n
