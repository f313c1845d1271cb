"""Parameter-shared learners on the multi-UAV PettingZoo env: per-UAV metrics add up to the
team metrics, HER keeps collision terminations, the loop learns above the random policy on a
tiny budget, and jobs run through the experiment runner."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from algorithms import REGISTRY, seeding
from algorithms.base import OffPolicyConfig
from algorithms.her import HERConfig
from algorithms.random_agent import RandomConfig
from algorithms.replay import PopulationReplay
from benchmark import experiments
from benchmark.batched import MultiAgentEnvs
from benchmark.episodes import AgentPolicy, member_metrics, play
from benchmark.loop import LoopConfig, train

ENV = "multi_uav_nav_v0"
OPTIONS = {"n_agents": 3, "start_radius": 8.0, "collision_distance": 5.0}
"""Close starts, so random flights collide often (UAVs 9.5 m apart)."""


def _random_episodes(copies: int, seed: int = 0):
    runner = MultiAgentEnvs(copies, OPTIONS)
    obs_space, act_space = runner.spaces()
    agent = REGISTRY["random"](obs_space, act_space, RandomConfig(), [seed])
    policy = AgentPolicy(agent, runner, explore=True)
    seeds = list(range(100 + seed, 100 + seed + copies))
    return runner, play(runner, policy, seeds, record_members=1)


def test_per_uav_outcomes_add_up_to_the_team_metrics() -> None:
    runner, ep = _random_episodes(copies=30)
    n = runner.agents
    collided = ep.flags["collided"].reshape(30, n)
    success = ep.success.reshape(30, n)
    assert collided.any(), "the close start should produce collisions"
    crash = runner.envs[0].config.crash_reward
    for c in range(30):
        for j in range(n):
            length, ret = int(ep.length[c * n + j]), float(ep.returns[c * n + j])
            if success[c, j]:  # -1 per step, 0 on the last
                assert ret == -(length - 1)
            elif ret < -length:  # crashed on its last step
                assert ret == -(length - 1) + crash
            else:  # flew until the time limit
                assert length == runner.horizon and ret == -length
        # a collision involves two UAVs
        assert collided[c].sum() != 1
    m = member_metrics(ep, 1, n)
    assert m["success"][0] == pytest.approx(success.mean())
    assert m["team_success"][0] == pytest.approx(success.all(axis=1).mean())
    assert m["team_success"][0] <= m["success"][0]
    assert m["collision_rate"][0] == pytest.approx(collided.mean())


def test_her_keeps_collision_terminations() -> None:
    runner, ep = _random_episodes(copies=20, seed=1)
    batch = ep.transitions
    assert batch.crashed.any()
    fns = runner.goal_functions()
    obs_space, _ = runner.spaces()
    replay = PopulationReplay(
        1,
        50_000,
        obs_space["observation"].shape[0],
        obs_space["desired_goal"].shape[0],
        runner.actions.num_params,
        HERConfig("future", 4),
        fns.compute_reward,
        fns.compute_terminated,
    )
    replay.store(batch, seeding.numpy_rngs([0], seeding.REPLAY))
    n = int(replay.sizes[0])
    crashed = replay.crashed[0, :n]
    relabelled = replay.relabelled[0, :n]
    assert (crashed & relabelled).any()
    crash = runner.envs[0].config.crash_reward
    assert replay.terminated[0, :n][crashed].all()
    assert (replay.reward[0, :n][crashed] == crash).all()
    # relabelled rewards and terminations are what the env's functions say
    info = {"crashed": crashed}
    expect_r = fns.compute_reward(
        replay.next_achieved_goal[0, :n], replay.desired_goal[0, :n], info
    )
    expect_t = fns.compute_terminated(
        replay.next_achieved_goal[0, :n], replay.desired_goal[0, :n], info
    )
    np.testing.assert_array_equal(replay.reward[0, :n], expect_r)
    np.testing.assert_array_equal(replay.terminated[0, :n], expect_t)


def test_shared_her_pdqn_learns_above_random_on_a_tiny_budget() -> None:
    torch.set_num_threads(1)
    loop = LoopConfig(episodes=40, eval_every=40, eval_goals=20, env_options={"n_agents": 2})
    seeds = [0, 1]
    her_pdqn = OffPolicyConfig(her=HERConfig("future", 4))
    learned = train(ENV, REGISTRY["pdqn"], her_pdqn, seeds, loop)
    floor = train(ENV, REGISTRY["random"], RandomConfig(), seeds, loop)

    def final(result) -> float:
        ev = result.evaluation
        return float(ev["success_rate"][ev["episode"] == ev["episode"].max()].mean())

    assert not learned.diverged.any()
    assert final(learned) > final(floor) + 0.1, (final(learned), final(floor))


def test_multi_agent_experiment_expands_to_jobs() -> None:
    exp = experiments.load("multi_agent")
    jobs = exp.jobs()
    assert {j.config["env_options"]["n_agents"] for j in jobs} == {2, 3}
    assert all(j.config["env"] == "multi_uav_nav_v0" and len(j.seeds) == 10 for j in jobs)
