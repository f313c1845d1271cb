"""The public HER-MPDQN code's reading of HER and its TD-target clamp, as options that each
change one thing (algorithms/her.py, ``OffPolicyConfig.td_target_range``): relabelled copies
that keep the real termination, future goals that never take the final state (and no copies
of an episode's last transition), critic targets clamped to a range, and critic targets
bootstrapped through a crash (``OffPolicyConfig.bootstrap_crashes``). The defaults are left as
they were (the golden tests hold the numbers)."""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest
import torch

from algorithms.base import OffPolicyConfig
from algorithms.her import HERConfig
from algorithms.mpdqn import MPDQN
from algorithms.off_policy import TrainBatch
from algorithms.pdqn import PDQN
from benchmark.batched import SingleAgentEnvs
from benchmark.episodes import AgentPolicy, play
from tests.algorithms.test_replay import (
    decode,
    get_env,
    make_buffer,
    rngs,
    stored,
    synthetic,
)


# ---------------------------------------------------------------------------- the config
def test_the_options_parse_from_a_spec_and_a_mapping_and_round_trip() -> None:
    spec = "future:4@store,terminal=keep,final_goal=false"
    her = HERConfig.parse(spec)
    assert (her.terminal, her.final_goal) == ("keep", False)
    assert her.to_spec() == spec and HERConfig.parse(her.to_spec()) == her
    mapping = {"strategy": "future", "m": 4, "mode": "store", "terminal": "keep"}
    assert HERConfig.parse(mapping) == HERConfig.parse("future:4@store,terminal=keep")
    assert HERConfig.parse("future:4@store").to_spec() == "future:4@store"  # defaults unsaid
    assert HERConfig("future", 0, terminal="keep") == HERConfig("none")  # no HER is one value


@pytest.mark.parametrize(
    ("spec", "match"),
    [
        ("future:4@store,terminal=sometimes", "terminal 'sometimes' is not allowed"),
        ("future:4@store,final_goal=maybe", "expected true or false"),
        ("future:4@store,colour=red", "'colour=red' is not an option; allowed"),
        ("future:4@store,terminal", "'terminal' is not an option"),
        ("future:4@sample,final_goal=false", "needs strategy 'future' and mode 'store'"),
        ("episode:4@store,final_goal=false", "needs strategy 'future' and mode 'store'"),
    ],
)
def test_bad_options_are_refused_with_what_is_allowed(spec: str, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        HERConfig.parse(spec)


# ---------------------------------------------------------------------------- relabelling
def _rows(her: str, lengths: np.ndarray, horizon: int, seed: int = 1) -> dict[str, np.ndarray]:
    env = get_env()
    eps = synthetic(env, np.random.default_rng(seed), lengths, horizon, crash_prob=0.0)
    buf = make_buffer(env, 1, 100_000, her)
    buf.store(eps, rngs(5))
    return stored(buf, 0)


def test_without_the_final_goal_future_draws_t_plus_1_to_l_minus_1() -> None:
    length, m = 6, 8
    lengths = np.full((1, 40), length)
    rows = _rows(f"future:{m}@store,final_goal=false", lengths, length)
    d, rel = decode(rows), rows["relabelled"]
    assert np.array_equal(d["goal_uid"][rel], d["uid"][rel])
    for t in range(length - 1):
        seen = set(d["goal_t"][rel & (d["t"] == t)].tolist())
        assert seen == set(range(t + 1, length)), (t, seen)  # never the final state L
    last = d["t"] == length - 1
    assert last.any() and not (rel & last).any()  # the last transition has no copies
    # each real row is followed by its own copies: m of them, or none for the last step
    real = np.flatnonzero(~rel)
    copies = np.diff(np.append(real, len(rel))) - 1
    assert np.array_equal(copies, np.where(d["t"][real] == length - 1, 0, m))
    assert len(rel) == 40 * (length + m * (length - 1))


def test_with_the_final_goal_every_transition_has_m_copies() -> None:
    lengths = np.array([[1, 3, 5]])
    rows = _rows("future:4@store", lengths, 5)
    assert len(rows["relabelled"]) == 9 * 5 and rows["relabelled"].sum() == 9 * 4
    # and a one-step episode without the final goal stores only its real transition
    rows = _rows("future:4@store,final_goal=false", np.array([[1, 3]]), 3)
    assert rows["relabelled"].sum() == 2 * 4 and len(rows["relabelled"]) == 4 + 2 * 4
    d = decode(rows)
    assert set(d["uid"][rows["relabelled"]].tolist()) == {2}  # only the 3-step episode's


@pytest.mark.parametrize("mode", ["store", "sample"])
def test_keep_leaves_the_real_termination_on_relabelled_successes(mode: str) -> None:
    env = get_env()
    lengths = np.full((1, 30), 4)
    eps = synthetic(env, np.random.default_rng(2), lengths, 4, crash_prob=0.0)
    rows = {}
    for terminal in ("keep", "recompute"):
        buf = make_buffer(env, 1, 10_000, f"future:4@{mode},terminal={terminal}")
        buf.store(eps, rngs(0))
        if mode == "store":
            rows[terminal] = stored(buf, 0)
        else:
            batch = buf.sample(512, rngs(3))._asdict()
            rows[terminal] = {k: v[0] for k, v in batch.items() if v is not None}
    kept, recomputed = rows["keep"], rows["recompute"]
    # the same rows, goals and rewards (one rng stream): only the termination differs
    for name in ("desired_goal", "reward", "relabelled"):
        assert np.array_equal(kept[name], recomputed[name]), name
    rel = kept["relabelled"]
    before_end = decode(kept)["t"] < 3  # the real transition did not end its episode
    success = rel & (kept["reward"] == 0.0) & before_end
    assert success.any()
    assert recomputed["terminated"][success].all()  # recomputed: a relabelled success ends
    assert not kept["terminated"][rel & before_end].any()  # kept: the real flag, False


# ---------------------------------------------------------------------------- the TD clamp
def _batch(reward: float, terminated: float) -> TrainBatch:
    z = torch.zeros(1, 3, 1)
    r = torch.full((1, 3), reward)
    return TrainBatch(
        z, z, torch.zeros(1, 3, dtype=torch.int64), z, r, z, torch.full_like(r, terminated)
    )


@pytest.mark.parametrize(
    ("q_next", "expected"),
    [(-500.0, -100.0), (5.0, 0.0), (-50.0, -1.0 + 0.9 * -50.0), (-111.0, -100.0)],
)
def test_td_target_range_clamps_the_critic_target(q_next: float, expected: float) -> None:
    agent = object.__new__(PDQN)  # bellman reads only cfg
    agent.cfg = OffPolicyConfig(gamma=0.9, td_target_range=(-100.0, 0.0))
    y = agent.bellman(_batch(-1.0, 0.0), torch.full((1, 3), q_next))
    assert torch.allclose(y, torch.full((1, 3), expected))
    agent.cfg = OffPolicyConfig(gamma=0.9)  # unset: the plain target, unclamped
    y = agent.bellman(_batch(-1.0, 0.0), torch.full((1, 3), q_next))
    assert torch.allclose(y, torch.full((1, 3), -1.0 + 0.9 * q_next))


@pytest.mark.parametrize("bad", [(0.0, -100.0), (-1.0, -1.0), (float("nan"), 0.0), (1.0,)])
def test_td_target_range_must_be_an_increasing_pair(bad: tuple) -> None:
    with pytest.raises(ValueError, match="td_target_range must be two finite numbers"):
        OffPolicyConfig(td_target_range=bad)


# ---------------------------------------------------------------------------- crashes
def _explored_peer_moving(her: str) -> MPDQN:
    """An MP-DQN population of 2 on PeerMoving-v0 that has stored 8 uniformly random
    episodes each (random accelerations leave the field within a few dozen steps)."""
    env = SingleAgentEnvs("PAMDP/PeerMoving-v0", 2, {})
    obs_space, act_space = env.spaces()
    config = OffPolicyConfig(
        hidden=(16, 16), batch_size=256, buffer_size=20_000, her=HERConfig.parse(her),
        epsilon_start=1.0, epsilon_end=1.0,
    )  # fmt: skip
    agent = MPDQN(obs_space, act_space, config, [0, 1], goal_fns=env.goal_functions())
    for e in range(8):
        policy = AgentPolicy(agent, env, explore=True)
        episode = play(env, policy, [10 * e, 10 * e + 1], record_members=2)
        agent.store_episode(episode.transitions)
    return agent


@pytest.mark.parametrize("her", ["none", "future:4@store", "future:4@store,terminal=keep"])
def test_bootstrap_crashes_drops_only_the_crashes_termination(her: str) -> None:
    """The same minibatches with and without the option: only ``terminated`` differs, and
    exactly on the crashed rows, whose flag it clears (relabelled copies included)."""
    agent = _explored_peer_moving(her)
    bootstrapping, raw = copy.deepcopy(agent), copy.deepcopy(agent)
    bootstrapping.cfg = dataclasses.replace(agent.cfg, bootstrap_crashes=True)
    plain, boot = agent.sample_steps(2), bootstrapping.sample_steps(2)
    rows = raw.replay.sample_steps(2, agent.cfg.batch_size, raw._replay_rngs)
    crashed = torch.as_tensor(rows.crashed)
    assert crashed.any()  # the random episodes did leave the field
    for u, (a, b) in enumerate(zip(plain, boot, strict=True)):
        for name in a._fields:
            if name != "terminated" and getattr(a, name) is not None:
                assert torch.equal(getattr(a, name), getattr(b, name)), name
        assert torch.equal(a.terminated, torch.as_tensor(rows.terminated[u]))
        assert a.terminated[crashed[u]].eq(1.0).all()  # a crash ends the episode: terminal
        assert torch.equal(b.terminated, a.terminated * ~crashed[u])
    if her != "none":
        relabelled_crash = torch.as_tensor(rows.relabelled) & crashed
        assert relabelled_crash.any()


def test_bootstrap_crashes_must_be_a_bool() -> None:
    with pytest.raises(ValueError, match="bootstrap_crashes must be true or false, got 'yes'"):
        OffPolicyConfig(bootstrap_crashes="yes")
