"""The training loop's bookkeeping: the evaluation schedule and the diverged flag."""

from __future__ import annotations

import numpy as np

from algorithms import REGISTRY
from algorithms.base import OffPolicyConfig
from algorithms.her import HERConfig
from benchmark.loop import LoopConfig, train


def test_evaluation_schedule_is_before_training_every_n_and_the_last() -> None:
    loop = LoopConfig(episodes=7, updates_per_episode=1, eval_every=3, eval_goals=2)
    assert [e for e in range(7) if loop.evaluates_after(e)] == [2, 5, 6]
    config = OffPolicyConfig(hidden=(8,), batch_size=4, her=HERConfig("none"))
    result = train("PAMDP/UAVNav-v0", REGISTRY["pdqn"], config, [0], loop)
    assert result.evaluation["episode"].tolist() == [0, 3, 6, 7]
    assert result.train["episode"].tolist() == list(range(7))
    assert len(result.episode_wall_s) == 7 and np.all(np.diff(result.episode_wall_s) >= 0)


def test_diverged_flag_is_recorded_as_it_was_at_each_evaluation() -> None:
    """A learning rate of 1e30 blows the weights up after the first updates; the evaluation
    before training must still say 'not diverged' (a row is a snapshot, not a live view)."""
    config = OffPolicyConfig(
        hidden=(8,), batch_size=4, lr_critic=1e30, lr_actor=1e30, her=HERConfig("none")
    )
    loop = LoopConfig(episodes=3, updates_per_episode=5, eval_every=1, eval_goals=2)
    result = train("PAMDP/UAVNav-v0", REGISTRY["pdqn"], config, [0, 1], loop)
    ev = result.evaluation
    assert result.diverged.all()
    assert not ev["diverged"][ev["episode"] == 0].any()
    assert ev["diverged"][ev["episode"] == 3].all()


def test_evaluation_outcomes_partition_the_episodes() -> None:
    """Every evaluation episode ends in exactly one of success, crash, timeout; on the
    obstacle ring, random flight crashes often (docs/envs.md: 0.32 of first episodes)."""
    from algorithms.random_agent import RandomConfig

    loop = LoopConfig(episodes=1, updates_per_episode=0, eval_every=1, eval_goals=50)
    result = train("PAMDP/UAVNavObstacles-v0", REGISTRY["random"], RandomConfig(), [0, 1], loop)
    ev = result.evaluation
    total = ev["success_rate"] + ev["crash_rate"] + ev["timeout_rate"]
    np.testing.assert_allclose(total, 1.0)
    assert (ev["crash_rate"] > 0.1).all() and (ev["timeout_rate"] > 0.1).all()
    assert list(ev)[:6] == [
        "member",
        "seed",
        "episode",
        "success_rate",
        "crash_rate",
        "timeout_rate",
    ]
