"""The outside cross-check (benchmark.sb3_crosscheck): Stable-Baselines3's DQN with its
HerReplayBuffer trains on our discretised env and is scored by our evaluator (stable-baselines3
is pinned in requirements.lock, so these run in CI)."""

from __future__ import annotations

import tempfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from algorithms.base import SelfTraining, is_self_training
from benchmark.loop import LoopConfig, Trainer, train
from benchmark.sb3_crosscheck import SB3HerDQN, SB3HerDQNConfig, make_sb3_env

ENV_ID = "PAMDP/UAVNav-v0"


def test_sb3_meets_the_self_training_contract() -> None:
    """SB3's learn() collects, stores and updates inside one call: the cross-check is a
    SelfTraining subclass, which benchmark.loop.train hands the whole job, and the suite's
    own loop refuses it (it has no store_episode / update)."""
    assert issubclass(SB3HerDQN, SelfTraining) and is_self_training(SB3HerDQN)
    assert not SB3HerDQN.__abstractmethods__
    with pytest.raises(TypeError, match="trains itself"):
        Trainer(ENV_ID, SB3HerDQN, SB3HerDQNConfig(), [0], LoopConfig(episodes=1))


def test_scaled_goals_keep_the_envs_rewards() -> None:
    """SB3 relabels with the wrapper's goal functions: on scaled goals they must give the
    env's rewards and terminations on the real ones."""
    env = make_sb3_env(ENV_ID, {}, bins=5)
    raw = gym.make(ENV_ID)
    rng = np.random.default_rng(0)
    achieved = rng.uniform(-100, 100, (50, 2))
    desired = achieved + rng.normal(0, 8, (50, 2))
    info = [{"crashed": bool(c)} for c in rng.random(50) < 0.2]
    for name in ("compute_reward", "compute_terminated"):
        ours = getattr(env, name)(achieved / env.scale, desired / env.scale, info)
        real = raw.get_wrapper_attr(name)(achieved, desired, info)
        np.testing.assert_array_equal(ours, real)
    obs, _ = env.reset(seed=3)
    raw_obs, _ = raw.reset(seed=3)
    np.testing.assert_allclose(obs["desired_goal"] * env.scale, raw_obs["desired_goal"], rtol=1e-6)


def test_sb3_trains_on_our_wrapper_and_is_evaluated_by_ours(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # where SB3's logger would write
    monkeypatch.delenv("SB3_LOGDIR", raising=False)
    config = SB3HerDQNConfig(batch_size=16, gradient_steps=3, hidden=(16,))
    loop = LoopConfig(episodes=4, eval_every=2, eval_goals=5)
    a = train(ENV_ID, SB3HerDQN, config, [0, 1], loop)
    assert a.evaluation["episode"].tolist() == [0, 0, 2, 2, 4, 4]
    assert a.train["episode"].tolist() == [0, 0, 1, 1, 2, 2, 3, 3]
    assert np.all((a.train["length"] >= 1) & (a.train["length"] <= 100))
    ev = a.evaluation
    for key in ("success_rate", "crash_rate", "timeout_rate"):  # 5 goals: multiples of 1/5
        np.testing.assert_allclose(ev[key] * 5, np.round(ev[key] * 5), atol=1e-9, err_msg=key)
        assert np.all((ev[key] >= 0.0) & (ev[key] <= 1.0)), key
    k, x = a.agent.act(
        {
            key: np.zeros((2, 3, *space.shape), np.float32)
            for key, space in gym.make(ENV_ID).observation_space.spaces.items()
        },
        False,
    )
    assert k.shape == (2, 3) and x.shape == (2, 3, 2) and np.all(np.abs(x) <= 1.0)
    b = train(ENV_ID, SB3HerDQN, config, [0, 1], loop)  # SB3 seeded: the same numbers
    for key in a.train:
        np.testing.assert_array_equal(a.train[key], b.train[key], err_msg=key)
    for key in a.evaluation:
        np.testing.assert_array_equal(a.evaluation[key], b.evaluation[key], err_msg=key)
    assert list(tmp_path.glob("SB3-*")) == []  # SB3 logged nowhere: no SB3-<time> folder
