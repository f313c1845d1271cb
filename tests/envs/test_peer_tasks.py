"""The ports of the public HER-MPDQN tasks (``PAMDP/PeerMoving-v0``, ``PAMDP/PeerCatching-v0``).

**Fidelity.** ``tests/envs/data/peer_{moving,catching}_reference.json`` hold 20 episodes per
task recorded from the peer's own envs under gym 0.17.1 (their ``source`` header says how;
docs/envs.md, "Recording the reference trajectories"). Each is replayed from its recorded
start (the ``state`` reset option) with its recorded actions; observations, headings, goals,
rewards, endings and the peer's ``compute_reward`` must agree at every step. Tolerance
``ATOL = RTOL = 1e-12`` on floats, none on the discrete outcomes: the port repeats the peer's
float64 operations in the peer's order, and on the development machine the replay is
bit-identical (numpy 2.4 against the recorder's numpy 1.26); the tolerance only admits
last-bits differences of ``sin`` / ``cos`` / ``sqrt`` between numpy builds and platforms,
which the dynamics do not amplify (positions are sums of step vectors, the heading a sum of
clipped turns).

The rest: spaces, seeding, vector copy == single env, the goal functions against ``step()``,
``goal_in_observation=False``, every episode ending, the reset-state option and errors, and
the scripted reference controller's success.
"""

from __future__ import annotations

import functools
import json
import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import envs
from envs import peer_base, peer_catching
from envs.peer_catching import CATCH, PeerCatchingVectorEnv
from envs.peer_moving import PeerMovingVectorEnv

MOVING, CATCHING = "PAMDP/PeerMoving-v0", "PAMDP/PeerCatching-v0"
IDS = (MOVING, CATCHING)
DATA = Path(__file__).parent / "data"
REFERENCE = {MOVING: "peer_moving_reference.json", CATCHING: "peer_catching_reference.json"}
ATOL = RTOL = 1e-12
MIN_REFERENCE_SUCCESS = 0.95
"""Stated minimum success of ``reference_action`` (measured 1.000 on 1000 seeded episodes of
each task: docs/envs.md)."""


@functools.cache
def _recording(env_id: str) -> dict[str, Any]:
    return json.loads((DATA / REFERENCE[env_id]).read_text())


def _params(env_id: str, p0: float, p1: float) -> tuple[np.ndarray, ...]:
    """A recorded ``[p0, p1]`` (the peer's one Box) as our per-action parameters, float64."""
    params = (np.array([p0]), np.array([p1]))
    return (*params, np.array([0.0])) if env_id == CATCHING else params


def _peer_goals(env_id: str, ob: list[float]) -> tuple[list[float], list[float]]:
    """The peer's 2-d goals, which its recorded observation holds (the header's ``goals``)."""
    if env_id == MOVING:
        return ob[0:2], ob[5:7]
    return (ob[7:9], ob[5:7]) if ob[10] == 1 else (ob[0:2], ob[7:9])


def _close(ours: np.ndarray, peer: Any, where: str) -> None:
    np.testing.assert_allclose(ours, np.asarray(peer), rtol=RTOL, atol=ATOL, err_msg=where)


def _random_action(
    rng: np.random.Generator, env_id: str, n: int | None = None
) -> tuple[Any, tuple[np.ndarray, ...]]:
    """A hybrid action (a batch of ``n`` if given): id uniform, parameters uniform in their
    Box, with probability 0.15 uniform in [-3, 3] instead (the env clips them)."""
    size = 1 if n is None else n
    num = 2 if env_id == MOVING else 3
    lows = (0.0, -1.0) if env_id == MOVING else (-1.0, -1.0, -1.0)
    k = rng.integers(0, num, size=size)
    params = []
    for lo in lows:
        p = rng.uniform(lo, 1.0, size=(size, 1))
        p = np.where(rng.random((size, 1)) < 0.15, rng.uniform(-3.0, 3.0, (size, 1)), p)
        params.append(p.astype(np.float32))
    if n is None:
        return int(k[0]), tuple(p[0] for p in params)
    return k, tuple(params)


def _single_reference(env: gym.Env) -> tuple[int, tuple[np.ndarray, ...]]:
    """The reference controller's action for a single env (its task is a batch of one)."""
    k, params = env.unwrapped.task.reference_action()
    return int(k[0]), tuple(p[0] for p in params)


# ---------------------------------------------------------------------------------- fidelity
@pytest.mark.parametrize("env_id", IDS)
def test_recorded_constants_are_ours(env_id: str) -> None:
    params = _recording(env_id)["env_params"]
    assert params["max_turn"] == peer_base.MAX_TURN
    assert params["max_acceleration"] == peer_base.MAX_ACCELERATION
    assert params["delta_t"] == peer_base.DT
    assert params["field_size"] == peer_base.FIELD_SIZE
    assert params["target_radius"] == peer_base.TARGET_RADIUS
    if env_id == CATCHING:
        assert params["goods_radius"] == peer_catching.GOODS_RADIUS
        assert params["agent_radius"] == peer_catching.AGENT_RADIUS
        assert params["use_goal_switch"] is True


@pytest.mark.parametrize("env_id", IDS)
def test_recorded_peer_episodes_replay_step_for_step(env_id: str) -> None:
    rec = _recording(env_id)
    max_step = rec["env_params"]["max_step"]
    # The peer's scripts pass max_step=100: 101 steps in the simple task (t > max_step),
    # 100 in the complex one (t == max_step).
    limit = max_step + 1 if env_id == MOVING else max_step
    env = gym.make(env_id, max_step=max_step, max_episode_steps=limit)
    compute_reward = env.get_wrapper_attr("compute_reward")
    endings = set()
    for ep in rec["episodes"]:
        obs, _ = env.reset(seed=ep["episode"], options={"state": ep["start"]})
        _close(obs["observation"], ep["reset_observation"], f"episode {ep['episode']} reset")
        task = env.unwrapped.task
        recorded = zip(ep["actions"], ep["observation"], strict=True)
        for t, ((k, p0, p1), peer_ob) in enumerate(recorded):
            where = f"episode {ep['episode']} step {t + 1}"
            obs, reward, terminated, truncated, info = env.step((k, _params(env_id, p0, p1)))
            _close(obs["observation"], peer_ob, where)
            _close(task.theta[0], ep["theta"][t], f"{where}: heading")
            ag, dg = _peer_goals(env_id, peer_ob)
            _close(obs["achieved_goal"][:2], ag, f"{where}: achieved_goal")
            _close(obs["desired_goal"][:2], dg, f"{where}: desired_goal")
            assert reward == ep["reward"][t], where
            assert (terminated or truncated) == ep["done"][t], where
            # The peer's compute_reward has no stage: it is ours with the desired stage 0.
            peer_dg = obs["desired_goal"].copy()
            if env_id == CATCHING:
                peer_dg[2] = 0.0
                assert info["caught"] == (peer_ob[10] == 1), where
            assert compute_reward(obs["achieved_goal"], peer_dg, info) == ep["compute_reward"][t]
        assert terminated or truncated, f"episode {ep['episode']}: the recording ends early"
        kind = {
            "success": terminated and info["is_success"],
            "out_of_field": terminated and info["crashed"],
            "step_limit": truncated and not terminated,
        }
        assert kind[ep["termination"]], (ep["episode"], ep["termination"], info)
        endings.add(ep["termination"])
    expected = {"success", "step_limit"} | ({"out_of_field"} if env_id == MOVING else set())
    assert endings == expected


# ---------------------------------------------------------------------------------- spaces
def test_registered_apart_from_the_navigation_envs() -> None:
    assert set(envs.PEER_ENV_IDS) == set(IDS)
    assert not set(envs.PEER_ENV_IDS) & set(envs.ENV_IDS)
    assert gym.spec(MOVING).max_episode_steps == 200
    assert gym.spec(CATCHING).max_episode_steps == 100
    moving = gym.make_vec(MOVING, num_envs=2, vectorization_mode="vector_entry_point")
    catching = gym.make_vec(CATCHING, num_envs=2, vectorization_mode="vector_entry_point")
    assert isinstance(moving, PeerMovingVectorEnv) and moving.max_episode_steps == 200
    assert isinstance(catching, PeerCatchingVectorEnv) and catching.max_episode_steps == 100


@pytest.mark.parametrize(
    ("env_id", "lows", "shapes"),
    [
        (MOVING, (0.0, -1.0), {"observation": (10,), "achieved_goal": (2,), "desired_goal": (2,)}),
        (
            CATCHING,
            (-1.0, -1.0, -1.0),
            {"observation": (12,), "achieved_goal": (3,), "desired_goal": (3,)},
        ),
    ],
)
def test_spaces(env_id: str, lows: tuple[float, ...], shapes: dict[str, tuple[int]]) -> None:
    env = gym.make(env_id)
    discrete, boxes = env.action_space
    assert discrete.n == len(lows) == len(boxes)
    for box, low in zip(boxes, lows, strict=True):
        assert box.dtype == np.float32 and box.shape == (1,)
        assert box.low[0] == low and box.high[0] == 1.0
    space = env.observation_space
    assert {key: s.shape for key, s in space.spaces.items()} == shapes
    for s in space.spaces.values():
        assert s.dtype == np.float64
        assert np.all(np.isfinite(s.low)) and np.all(np.isfinite(s.high)) and np.all(s.low < s.high)
    goal = space["desired_goal"]
    np.testing.assert_array_equal(goal.low[:2], [-0.9, -0.9])
    np.testing.assert_array_equal(goal.high[:2], [0.9, 0.9])
    check_env(env.unwrapped, skip_render_check=True)


@pytest.mark.parametrize("env_id", IDS)
def test_observations_stay_in_their_space(env_id: str) -> None:
    """Random actions, the reference controller and full acceleration for a whole episode
    (the largest speed and, in the catching task, distance the bounds must hold)."""
    env = gym.make(env_id)
    rng = np.random.default_rng(3)
    full = (0, _params(env_id, 1.0, 0.0))
    for episode in range(30):
        obs, _ = env.reset(seed=episode)
        assert env.observation_space.contains(obs)
        policy = episode % 3
        done = False
        while not done:
            if policy == 0:
                action = _random_action(rng, env_id)
            elif policy == 1:
                action = _single_reference(env)
            else:
                action = full
            obs, _, terminated, truncated, _ = env.step(action)
            assert env.observation_space.contains(obs), (episode, obs)
            done = terminated or truncated


# ---------------------------------------------------------------------------------- seeding
@pytest.mark.parametrize("env_id", IDS)
def test_seeded_resets_and_steps_are_deterministic(env_id: str) -> None:
    runs = []
    for seed in (5, 5, 6):
        env = gym.make(env_id)
        rng = np.random.default_rng(0)
        obs, _ = env.reset(seed=seed)
        rows = [obs["observation"]]
        for _ in range(250):
            obs, reward, terminated, truncated, _ = env.step(_random_action(rng, env_id))
            rows.append(np.append(obs["observation"], reward))
            if terminated or truncated:
                obs, _ = env.reset()
                rows.append(obs["observation"])
        runs.append(rows)
    assert all(a.tobytes() == b.tobytes() for a, b in zip(runs[0], runs[1], strict=True))
    assert runs[0][0].tobytes() != runs[2][0].tobytes()


@pytest.mark.parametrize("env_id", IDS)
def test_a_given_state_leaves_the_generator_as_a_drawn_one(env_id: str) -> None:
    set_by_hand, drawn = gym.make(env_id), gym.make(env_id)
    set_by_hand.reset(seed=1, options={"state": {"position": (0.2, 0.3), "heading": 1.0}})
    drawn.reset(seed=1)
    a, _ = set_by_hand.reset()
    b, _ = drawn.reset()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])


# ---------------------------------------------------------------------------------- vector
def _assert_step_equal(native: tuple, sync: tuple, where: str) -> None:
    names = ("obs", "reward", "terminated", "truncated")
    for a, b, name in zip(native[:4], sync[:4], names, strict=True):
        if name == "obs":
            for key in a:
                assert a[key].dtype == b[key].dtype, (where, key)
                assert a[key].tobytes() == b[key].tobytes(), (where, key)
        else:
            assert a.dtype == b.dtype and a.tobytes() == b.tobytes(), (where, name, a, b)
    info_n, info_s = native[4], sync[4]
    for key in ("is_success", "crashed"):
        mask = info_s.get(f"_{key}", np.zeros_like(native[1], dtype=bool))
        np.testing.assert_array_equal(info_n[f"_{key}"], mask, err_msg=f"{where}: _{key}")
        if mask.any():
            np.testing.assert_array_equal(info_n[key][mask], info_s[key][mask], err_msg=where)


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
@pytest.mark.parametrize("env_id", IDS)
def test_vector_copy_is_the_single_env(env_id: str, mode: AutoresetMode) -> None:
    n = 5
    native = gym.make_vec(
        env_id, num_envs=n, vectorization_mode="vector_entry_point", autoreset_mode=mode
    )
    sync = SyncVectorEnv([functools.partial(gym.make, env_id)] * n, autoreset_mode=mode)
    rng = np.random.default_rng(11)
    for seed in (17, [3, 1, 4, 1, 5]):
        obs_n, _ = native.reset(seed=seed)
        obs_s, _ = sync.reset(seed=seed)
        for key in obs_n:
            assert obs_n[key].tobytes() == obs_s[key].tobytes(), key
        for t in range(300):
            # Mostly the reference controller (successes), else random actions (the rest).
            k_ref, p_ref = native.reference_action()
            k_rnd, p_rnd = _random_action(rng, env_id, n)
            use = rng.random(n) < 0.7
            k = np.where(use, k_ref, k_rnd)
            params = tuple(np.where(use[:, None], a, b) for a, b in zip(p_ref, p_rnd, strict=True))
            _assert_step_equal(native.step((k, params)), sync.step((k, params)), f"step {t}")


def test_vector_env_refuses_a_limit_past_the_peer_horizon() -> None:
    with pytest.raises(ValueError, match="exceeds 101"):
        gym.make_vec(MOVING, num_envs=2, vectorization_mode="vector_entry_point", max_step=100)
    vec = gym.make_vec(
        MOVING,
        num_envs=2,
        vectorization_mode="vector_entry_point",
        max_step=100,
        max_episode_steps=101,
    )
    assert vec.max_episode_steps == 101


def test_vector_state_option_sets_the_reset_copies() -> None:
    vec = gym.make_vec(CATCHING, num_envs=3, vectorization_mode="vector_entry_point")
    state = {"position": np.zeros((3, 2)), "goods": np.array([[0.5, 0.5]] * 3)}
    obs, _ = vec.reset(seed=0, options={"state": state})
    np.testing.assert_array_equal(obs["observation"][:, 0:2], 0.0)
    np.testing.assert_array_equal(obs["desired_goal"][:, :2], 0.5)
    moved = {"position": np.full((3, 2), 0.1), "goods": np.array([[0.5, 0.5]] * 3)}
    mask = np.array([False, True, False])
    vec.step((np.zeros(3, np.int64), (np.zeros((3, 1), np.float32),) * 3))
    obs, _ = vec.reset(options={"reset_mask": mask, "state": moved})
    np.testing.assert_array_equal(obs["observation"][1, 0:2], 0.1)
    np.testing.assert_array_equal(obs["observation"][[0, 2], 0:2], 0.0)
    with pytest.raises(ValueError, match="leading dimension"):
        vec.reset(options={"state": {"heading": 1.0}})


# ---------------------------------------------------------------------------------- goal functions
def _transitions(env_id: str, seed: int, steps: int, **options: Any) -> dict[str, Any]:
    env = gym.make(env_id, **options)
    rng = np.random.default_rng(seed)
    rows: dict[str, list[Any]] = {"ag": [], "dg": [], "info": [], "r": [], "term": []}
    env.reset(seed=seed)
    for t in range(steps):
        reference = (t // 60) % 2 == 0
        action = _single_reference(env) if reference else _random_action(rng, env_id)
        obs, reward, terminated, truncated, info = env.step(action)
        rows["ag"].append(obs["achieved_goal"])
        rows["dg"].append(obs["desired_goal"])
        rows["info"].append(info)
        rows["r"].append(reward)
        rows["term"].append(terminated)
        if terminated or truncated:
            env.reset()
    return {"env": env, **rows}


@pytest.mark.parametrize(
    ("env_id", "options"), [(MOVING, {}), (CATCHING, {}), (CATCHING, {"goal_switch": False})]
)
def test_goal_functions_equal_step(env_id: str, options: dict[str, Any]) -> None:
    rows = _transitions(env_id, 2, 1500, **options)
    env = rows["env"]
    compute_reward = env.get_wrapper_attr("compute_reward")
    compute_terminated = env.get_wrapper_attr("compute_terminated")
    compute_truncated = env.get_wrapper_attr("compute_truncated")
    for ag, dg, info, r, term in zip(
        rows["ag"], rows["dg"], rows["info"], rows["r"], rows["term"], strict=True
    ):
        assert float(compute_reward(ag, dg, info)) == r
        assert bool(compute_terminated(ag, dg, info)) == term
        assert not compute_truncated(ag, dg, info)
        assert info["is_success"] == (r == 0.0)
    ag, dg = np.array(rows["ag"]), np.array(rows["dg"])
    r, term = np.array(rows["r"]), np.array(rows["term"])
    assert (r == 0).sum() >= 5 and (~term).sum() > 100  # both outcomes are exercised
    crashed = np.array([i["crashed"] for i in rows["info"]])
    # Vectorised over leading dimensions; info as a dict of arrays or a list of dicts.
    np.testing.assert_array_equal(compute_reward(ag, dg, {"crashed": crashed}), r)
    np.testing.assert_array_equal(compute_terminated(ag, dg, rows["info"]), term)
    half = len(r) // 2
    shaped = (2, half, ag.shape[-1])
    info = {"crashed": crashed[: 2 * half].reshape(2, half)}
    got = compute_terminated(ag[: 2 * half].reshape(shaped), dg[: 2 * half].reshape(shaped), info)
    np.testing.assert_array_equal(got, term[: 2 * half].reshape(2, half))
    # Any achieved goal, taken as the desired one, is a success (what HER relabelling needs).
    np.testing.assert_array_equal(compute_reward(ag, ag, None), 0.0)


@pytest.mark.parametrize(
    ("goods", "target", "caught", "delivered"),
    [
        ((0.09, 0.0), (0.6, 0.0), True, False),  # a catch at exactly its radius, 0.09
        ((0.0901, 0.0), (0.6, 0.0), False, False),  # ... and just beyond it
        ((0.0, 0.0), (0.6, 0.0), False, False),  # 0 < d: not on the goods itself
        ((0.08, 0.0), (-0.06, 0.0), True, True),  # delivered at exactly 0.06, on the catch step
        ((0.08, 0.0), (-0.0601, 0.0), True, False),  # ... and not just beyond it
    ],
)
def test_catching_radii_at_their_bounds(goods, target, caught, delivered) -> None:
    """The catch needs 0 < d <= 0.09 from the agent; the caught goods (at the agent's centre)
    is delivered at d <= 0.06 from the target."""
    env = gym.make(CATCHING)
    start = {"position": (0.0, 0.0), "heading": 0.0, "goods": goods, "target": target}
    env.reset(seed=0, options={"state": start})
    _, reward, terminated, _, info = env.step((CATCH, _params(CATCHING, 0.0, 0.0)))
    assert (info["caught"], info["is_success"], terminated) == (caught, delivered, delivered)
    assert reward == (0.0 if delivered else -1.0)


def test_catching_goal_switch_and_stage() -> None:
    env = gym.make(CATCHING)
    start = {"position": (0.0, 0.0), "heading": 0.0, "goods": (0.08, 0.0), "target": (0.6, 0.0)}
    obs, _ = env.reset(seed=0, options={"state": start})
    np.testing.assert_array_equal(obs["achieved_goal"], [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(obs["desired_goal"], [0.08, 0.0, 1.0])
    compute_reward = env.get_wrapper_attr("compute_reward")
    # The agent at the goods before a catch: a stage-0 (relabelled) goal is met, a real one not.
    at_goods = np.array([0.08, 0.0, 0.0])
    assert compute_reward(at_goods, obs["desired_goal"], None) == -1.0
    assert compute_reward(at_goods, np.array([0.08, 0.0, 0.0]), None) == 0.0
    catch = (CATCH, _params(CATCHING, 0.0, 0.0))
    obs, reward, terminated, _, info = env.step(catch)
    assert info["caught"] and reward == -1.0 and not terminated
    np.testing.assert_array_equal(obs["achieved_goal"], [0.0, 0.0, 1.0])
    np.testing.assert_array_equal(obs["desired_goal"], [0.6, 0.0, 1.0])
    np.testing.assert_array_equal(obs["observation"][7:9], [0.0, 0.0])  # goods on the agent
    off = gym.make(CATCHING, goal_switch=False)
    obs, _ = off.reset(seed=0, options={"state": start})
    np.testing.assert_array_equal(obs["achieved_goal"], [0.08, 0.0, 0.0])
    np.testing.assert_array_equal(obs["desired_goal"], [0.6, 0.0, 1.0])


# ---------------------------------------------------------------------------------- goal-free obs
@pytest.mark.parametrize(
    ("env_id", "kept", "goals"),
    [
        (MOVING, [0, 1, 2, 3, 4, 9], [{"target": (0.8, 0.8)}, {"target": (-0.7, 0.1)}]),
        (
            CATCHING,
            [0, 1, 2, 3, 4, 10, 11],
            [
                {"target": (0.8, 0.8), "goods": (-0.8, 0.5)},
                {"target": (-0.7, 0.1), "goods": (0.3, -0.6)},
            ],
        ),
    ],
)
def test_goal_free_observation_does_not_depend_on_the_goal(
    env_id: str, kept: list[int], goals: list[dict[str, Any]]
) -> None:
    pose = {"position": (0.0, 0.0), "heading": 0.3}
    free = [gym.make(env_id, goal_in_observation=False) for _ in goals]
    full = [gym.make(env_id) for _ in goals]
    obs_free = [
        e.reset(seed=0, options={"state": {**pose, **g}})[0]
        for e, g in zip(free, goals, strict=True)
    ]
    obs_full = [
        e.reset(seed=0, options={"state": {**pose, **g}})[0]
        for e, g in zip(full, goals, strict=True)
    ]
    assert obs_free[0]["observation"].shape == (len(kept),)
    assert free[0].observation_space["observation"].shape == (len(kept),)
    rng = np.random.default_rng(0)
    for t in range(60):
        k = int(rng.integers(0, 2))  # accelerate or turn: no catch, so the goals stay apart
        action = (k, _params(env_id, float(rng.uniform(0, 0.3)), float(rng.uniform(-1, 1))))
        if t:
            outs = [e.step(action) for e in free + full]
            assert not any(o[2] or o[3] for o in outs), t
            obs_free = [o[0] for o in outs[: len(goals)]]
            obs_full = [o[0] for o in outs[len(goals) :]]
        np.testing.assert_array_equal(obs_free[0]["observation"], obs_free[1]["observation"])
        np.testing.assert_array_equal(obs_free[0]["observation"], obs_full[0]["observation"][kept])
        assert not np.array_equal(obs_full[0]["observation"], obs_full[1]["observation"])
        assert not np.array_equal(obs_free[0]["desired_goal"], obs_free[1]["desired_goal"])


# ---------------------------------------------------------------------------------- endings
def test_moving_endings() -> None:
    env = gym.make(MOVING)
    rest = (1, _params(MOVING, 0.0, 0.0))  # a zero turn at rest: no motion
    full = (0, _params(MOVING, 1.0, 0.0))
    # Success on the last allowed step (200) counts: the committed results' horizon.
    start = {"position": (0.0, 0.0), "heading": 0.0, "target": (0.101, 0.0)}
    env.reset(seed=0, options={"state": start})
    for _ in range(199):
        _, reward, terminated, truncated, _ = env.step(rest)
        assert (reward, terminated, truncated) == (-1.0, False, False)
    _, reward, terminated, truncated, info = env.step(full)
    assert (reward, terminated, truncated, info["is_success"]) == (0.0, True, True, True)
    # At exactly the radius: in the target by the flag (d <= 0.1), not a success (d < 0.1).
    obs, _ = env.reset(seed=0, options={"state": {**start, "target": (0.1, 0.0)}})
    assert (obs["observation"][7], obs["observation"][8]) == (0.1, 1.0)
    obs, reward, terminated, _, info = env.step(rest)
    assert (reward, terminated, info["is_success"], obs["observation"][8]) == (
        -1.0,
        False,
        False,
        1,
    )
    # Truncation after exactly 200 steps.
    env.reset(seed=0, options={"state": {**start, "target": (0.5, 0.5)}})
    steps = 0
    while True:
        _, reward, terminated, truncated, info = env.step(rest)
        steps += 1
        if terminated or truncated:
            break
    assert (steps, reward, terminated, truncated, info) == (
        200,
        -1.0,
        False,
        True,
        {"crashed": False, "is_success": False},
    )
    # Leaving the field: terminated, a crash, -1.
    env.reset(seed=0, options={"state": {"position": (0.95, 0.0), "heading": 0.0}})
    steps = 0
    while True:
        obs, reward, terminated, truncated, info = env.step(full)
        steps += 1
        if terminated or truncated:
            break
    assert obs["observation"][0] > 1.0 and (reward, terminated, truncated) == (-1.0, True, False)
    assert info == {"crashed": True, "is_success": False} and steps < 20
    # The scripts' max_step=100: 101 steps, t / max_step reaching 1.01.
    scripts = gym.make(MOVING, max_step=100, max_episode_steps=101)
    scripts.reset(seed=0, options={"state": {**start, "target": (0.5, 0.5)}})
    steps, terminated, truncated = 0, False, False
    while not (terminated or truncated):
        obs, _, terminated, truncated, _ = scripts.step(rest)
        steps += 1
    assert (steps, truncated, obs["observation"][9]) == (101, True, 1.01)


def test_catching_endings() -> None:
    env = gym.make(CATCHING)
    start = {"position": (0.9, 0.0), "heading": 0.0, "goods": (-0.5, -0.5), "target": (-0.5, 0.5)}
    # Leaving the field ends nothing; the step limit does, after exactly 100 steps.
    env.reset(seed=0, options={"state": start})
    full = (0, _params(CATCHING, 1.0, 0.0))
    steps, terminated, truncated = 0, False, False
    while not (terminated or truncated):
        obs, reward, terminated, truncated, info = env.step(full)
        steps += 1
    assert (steps, reward, terminated, truncated) == (100, -1.0, False, True)
    assert info == {"crashed": False, "caught": False, "out_of_field": True, "is_success": False}
    assert obs["observation"][0] > 10 and obs["observation"][11] == 1.0
    # Backwards: a negative acceleration gives a negative speed.
    env.reset(seed=0, options={"state": start})
    obs, *_ = env.step((0, _params(CATCHING, -1.0, 0.0)))
    assert obs["observation"][2] == -0.5 and obs["observation"][0] < 0.9
    # A catch out of reach does nothing and does not move the agent (its speed is -0.5).
    x_before = float(obs["observation"][0])
    obs, _, _, _, info = env.step((CATCH, _params(CATCHING, 0.0, 0.0)))
    assert not info["caught"] and obs["observation"][0] == x_before
    # Delivery: the reference controller, from catch to target.
    env.reset(seed=0, options={"state": start})
    for _ in range(100):
        obs, reward, terminated, truncated, info = env.step(_single_reference(env))
        if terminated or truncated:
            break
    assert (reward, terminated, info["is_success"], info["caught"]) == (0.0, True, True, True)
    goods, target = obs["observation"][7:9], obs["observation"][5:7]
    assert math.dist(goods, target) <= peer_catching.DELIVER_RADIUS


# ---------------------------------------------------------------------------------- options, errors
@pytest.mark.parametrize("env_id", IDS)
def test_out_of_box_parameters_are_clipped_as_the_peer_clips(env_id: str) -> None:
    outs = []
    for p in (3.0, 1.0, -7.0, -1.0):
        env = gym.make(env_id)
        env.reset(seed=4)
        for k in (0, 1, 0):
            obs, *_ = env.step((k, _params(env_id, p, p)))
        outs.append(obs["observation"])
    np.testing.assert_array_equal(outs[0], outs[1])
    np.testing.assert_array_equal(outs[2], outs[3])


@pytest.mark.parametrize("env_id", IDS)
def test_invalid_actions_and_options_raise(env_id: str) -> None:
    env = gym.make(env_id)
    env.reset(seed=0)
    n = 2 if env_id == MOVING else 3
    good = _params(env_id, 0.5, 0.5)
    for bad in (
        (n, good),  # id out of range
        (0, good[:-1]),  # a parameter missing
        (0, (np.array([np.nan]), *good[1:])),
        (0, (np.array([0.1, 0.2]), *good[1:])),
        (0.5, good),
        "accelerate",
    ):
        with pytest.raises(ValueError, match="Allowed"):
            env.step(bad)
    for state, match in (
        ({"velocity": 1.0}, "unknown state key"),
        ({"position": (1.5, 0.0)}, "outside"),
        ({"heading": 7.0}, "outside"),
        ({"target": (0.95, 0.0)}, "outside"),
        ({"speed": 1e6}, "outside"),
        ({"position": (0.0,)}, "shape"),
    ):
        with pytest.raises(ValueError, match=match):
            env.reset(options={"state": state})
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"sate": {}})
    with pytest.raises(TypeError, match="unknown option"):
        gym.make(env_id, max_steps=100)
    with pytest.raises(ValueError, match="max_step"):
        gym.make(env_id, max_step=0)
    with pytest.raises(ValueError, match="render_mode"):
        type(env.unwrapped)(render_mode="human")


def test_catching_state_refuses_goods_already_delivered() -> None:
    env = gym.make(CATCHING)
    with pytest.raises(ValueError, match="never starts delivered"):
        env.reset(options={"state": {"goods": (0.0, 0.0), "target": (0.05, 0.0)}})


# ---------------------------------------------------------------------------------- reference
@pytest.mark.parametrize("env_id", IDS)
def test_reference_controller_success(env_id: str) -> None:
    n = 200
    vec = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point")
    vec.reset(seed=12345)
    done = np.zeros(n, dtype=bool)
    success = np.zeros(n, dtype=bool)
    while not done.all():
        _, _, terminated, truncated, info = vec.step(vec.reference_action())
        success |= info["is_success"] & ~done
        done |= terminated | truncated
    assert success.mean() >= MIN_REFERENCE_SUCCESS, success.mean()
