"""H-PPO (algorithms.hppo): the contract on a goal env and a plain env, members that update at
different episodes staying bitwise independent, the state round trip, GAE and the clipped
surrogate against hand-computed numbers, the continuous ratio over the chosen action's
parameters only, the update trigger, the HER refusal, and a short learning run on Platform."""

from __future__ import annotations

import dataclasses
import doctest
import io
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

import algorithms
import algorithms.hppo
from algorithms.hppo import HPPO, HPPOConfig, clipped_surrogate, gae_advantages, policy_terms
from benchmark import experiments
from benchmark.checker import CHECKS, check_algorithm
from benchmark.config import ConfigError, algo_config
from benchmark.loop import LoopConfig, Trainer, train

ROOT = Path(__file__).resolve().parents[2]
PLATFORM = "PAMDP/Platform-v0"
UAV = "PAMDP/UAVNav-v0"
SMALL = HPPOConfig(hidden=(16, 16), rollout_steps=4, minibatch_size=3)
"""Rollouts of a few Platform episodes (1 to 5 steps each at first), split into minibatches:
members complete their rollouts at different episodes and run different numbers of steps."""
LOOP = LoopConfig(episodes=6, updates_per_episode=1, eval_every=6, eval_goals=2)


def test_registered() -> None:
    assert algorithms.REGISTRY["hppo"] is HPPO


@pytest.mark.parametrize(
    ("env", "overrides"),
    [
        (UAV, {}),
        (PLATFORM, {}),
        (PLATFORM, {"rollout_steps": 4, "minibatch_size": 3}),
        (UAV, {"rollout_steps": 150, "minibatch_size": 16, "entropy_coef": 0.01}),
    ],
)
def test_the_checker_passes(env: str, overrides: dict) -> None:
    """UAVNav is goal-conditioned, Platform a plain env (empty goals); the small rollouts make
    members train at different episodes, on several minibatches."""
    report = check_algorithm("hppo", overrides, env=env)
    assert [c.name for c in report.checks] == [name for name, _ in CHECKS]
    report.raise_for_failures()


def _trained(seeds: list[int], episodes: int, config: HPPOConfig = SMALL) -> tuple[HPPO, list]:
    """A population trained on Platform, and each episode's ``updated`` flags [S]."""
    trainer = Trainer(PLATFORM, HPPO, config, seeds, LOOP)
    updated = []
    for episode in range(episodes):
        ep = trainer.collect(episode)
        trainer.agent.store_episode(ep.transitions)
        updated.append(trainer.agent.update(1)["updated"])
    trainer.close()
    assert isinstance(trainer.agent, HPPO)
    return trainer.agent, updated


def _member_state(agent: HPPO, m: int) -> dict[str, torch.Tensor]:
    out = {
        f"{name}.{key}": value[m]
        for name, net in agent.networks().items()
        for key, value in net.state_dict().items()
    }
    for name, opt in (("actor", agent.actor_opt), ("critic", agent.critic_opt)):
        for key in ("exp_avg", "exp_avg_sq"):
            out[f"{name}_opt.{key}"] = getattr(opt, key)[opt._elements[m]]
    return out


def test_a_member_in_a_population_is_bitwise_the_member_alone() -> None:
    """Members that complete their rollouts at different episodes and run different numbers
    of minibatches: seed 7 inside [5, 6, 7, 8] ends with the weights, Adam moments and step
    counts it has alone."""
    population, updates = _trained([5, 6, 7, 8], 12)
    alone, updates_alone = _trained([7], 12)
    flags = np.asarray(updates)
    assert not (flags == flags[:, :1]).all(), "the members should update at different episodes"
    assert np.array_equal(flags[:, 2], np.asarray(updates_alone)[:, 0])
    steps = population.critic_opt.member_steps
    assert len(set(steps)) > 1 and steps[2] == alone.critic_opt.member_steps[0]
    a, b = _member_state(population, 2), _member_state(alone, 0)
    for key, value in a.items():
        assert torch.equal(value, b[key]), key


def test_state_round_trip_continues_exactly() -> None:
    """Networks, Adam states, generators and the unfinished rollout all travel through
    ``state_dict`` (and ``torch.save`` / ``torch.load(weights_only=True)``): a restored agent
    trains on to the same numbers."""
    config = dataclasses.replace(SMALL, rollout_steps=12)
    trainer = Trainer(PLATFORM, HPPO, config, [0, 1], LOOP)
    agent = trainer.agent
    for episode in range(4):
        trainer.train_episode(episode)
    assert agent.buffered_steps().any(), "the state should carry an unfinished rollout"
    blob = io.BytesIO()
    torch.save(agent.state_dict(), blob)
    blob.seek(0)
    restored = Trainer(PLATFORM, HPPO, config, [0, 1], LOOP)
    restored.agent.load_state_dict(torch.load(blob, weights_only=True))
    steps_at_restore = agent.actor_opt.member_steps.copy()
    for episode in range(4, 8):
        for t in (trainer, restored):
            t.train_episode(episode)
    for m in range(2):
        a, b = _member_state(agent, m), _member_state(restored.agent, m)
        assert all(torch.equal(value, b[key]) for key, value in a.items())
    assert np.array_equal(agent.actor_opt.member_steps, restored.agent.actor_opt.member_steps)
    assert np.all(agent.actor_opt.member_steps > steps_at_restore)  # both trained on after it
    trainer.close()
    restored.close()


def test_gae_by_hand_termination_and_truncation() -> None:
    """gamma 0.9, lambda 0.5; rewards (1, 2), values V(s0) 0.5, V(s1) 1, final state 4.

    Terminated: delta1 = 2 - 1 = 1, A1 = 1; delta0 = 1 + 0.9 - 0.5 = 1.4, A0 = 1.4 + 0.45 * 1
    = 1.85. Truncated by the time limit (the final state's value bootstraps): delta1 = 2 + 3.6
    - 1 = 4.6, A1 = 4.6; A0 = 1.4 + 0.45 * 4.6 = 3.47. A one-step episode padded to two steps
    (padding 99 / 77 must not matter): delta0 = 3 + 0.9 * 2 - 1 = 3.8."""
    reward = [[1.0, 2.0], [1.0, 2.0], [3.0, 99.0]]
    value = [[0.5, 1.0, 4.0], [0.5, 1.0, 4.0], [1.0, 2.0, 77.0]]
    terminated = [[False, True], [False, False], [False, False]]
    adv = gae_advantages(reward, value, terminated, [2, 2, 1], gamma=0.9, lam=0.5)
    np.testing.assert_allclose(adv, [[1.85, 1.0], [3.47, 4.6], [3.8, 0.0]], rtol=1e-12)
    alone = gae_advantages(reward[1:2], value[1:2], terminated[1:2], [2], gamma=0.9, lam=0.5)
    assert np.array_equal(alone[0], adv[1])  # rows never mix


def test_docstring_examples() -> None:
    assert doctest.testmod(algorithms.hppo).failed == 0


def test_the_agent_bootstraps_a_truncation_with_the_final_state() -> None:
    """UAVNav episodes of the untrained policy run into the 100-step time limit: the value
    target of the last step is r + gamma V(final state), not r."""
    config = HPPOConfig(hidden=(16, 16), rollout_steps=10_000)
    trainer = Trainer(UAV, HPPO, config, [0], LOOP)
    ep = trainer.collect(0)
    agent = trainer.agent
    agent.store_episode(ep.transitions)
    batch = ep.transitions
    n = int(batch.length[0, 0])
    assert n == 100 and not batch.terminated[0, 0, :n].any()
    rollout = agent._rollout(np.ones(1, dtype=bool))
    final = torch.as_tensor(batch.observation[:, :, n])
    goal = torch.as_tensor(agent.inputs.goal(batch.desired_goal))
    with torch.no_grad():
        v_final = float(agent.critic(final, goal)[0, 0, 0])
    expected = float(batch.reward[0, 0, n - 1]) + config.gamma * v_final
    assert math.isclose(float(rollout.value_target[0, n - 1]), expected, rel_tol=1e-5)
    trainer.close()


def test_clipped_surrogate_at_the_clip_boundary() -> None:
    """Clip 0.2. At r = 1 +- 0.2 the value is (1 +- 0.2) A from both sides; just past the
    boundary in the advantage's direction the gradient is 0, just inside it is A; past the
    boundary against the advantage's direction it stays A (the pessimistic bound)."""
    eps, clip = 1e-3, 0.2
    for a in (1.0, -1.0):
        at = torch.tensor([0.8, 1.2])
        assert torch.allclose(clipped_surrogate(at, torch.tensor(a), clip), at * a)
        ratio = torch.tensor(
            [0.8 - eps, 0.8 + eps, 1.2 - eps, 1.2 + eps], dtype=torch.float64, requires_grad=True
        )
        objective = clipped_surrogate(ratio, torch.tensor(a, dtype=torch.float64), clip)
        (grad,) = torch.autograd.grad(objective.sum(), ratio)
        if a > 0:  # gain capped above 1.2; below 0.8 the loss is not capped
            np.testing.assert_allclose(objective.detach(), [0.8 - eps, 0.8 + eps, 1.2 - eps, 1.2])
            assert grad.tolist() == [1.0, 1.0, 1.0, 0.0]
        else:  # gain capped below 0.8; above 1.2 not
            np.testing.assert_allclose(
                objective.detach(), [-0.8, -0.8 - eps, -1.2 + eps, -1.2 - eps]
            )
            assert grad.tolist() == [0.0, -1.0, -1.0, -1.0]


def test_continuous_log_prob_uses_the_chosen_actions_parameters_only() -> None:
    """The paper's r^c: the parameters of the actions not taken do not enter the ratio (HyAR's
    code sums all of them)."""
    mask = torch.tensor([[1.0, 1.0, 0.0], [0.0, 0.0, 1.0]])  # action 0: params 0-1, action 1: 2
    logits, mean = torch.tensor([[[0.0, 1.0], [0.0, 1.0]]]), torch.zeros(1, 2, 3)
    log_std = torch.full((1, 1, 3), -0.5)
    k = torch.tensor([[0, 1]])
    u = torch.tensor([[[0.3, -0.2, 0.9], [0.5, 0.5, -0.4]]])
    moved = u.clone()
    moved[0, 0, 2], moved[0, 1, :2] = 5.0, -5.0  # change only parameters of the other action
    a = policy_terms(logits, mean, log_std, k, u, mask)
    b = policy_terms(logits, mean, log_std, k, moved, mask)
    assert torch.equal(a.logp_continuous, b.logp_continuous)
    normal = torch.distributions.Normal(0.0, math.exp(-0.5))
    expected = [normal.log_prob(u[0, 0, :2]).sum(), normal.log_prob(u[0, 1, 2])]
    assert torch.allclose(a.logp_continuous[0], torch.stack(expected))
    # softmax of (0, 1): the chosen action's probability, action 0 then action 1
    p1 = 1.0 / (1.0 + math.exp(-1.0))
    assert torch.allclose(a.logp_discrete, torch.tensor([[math.log(1.0 - p1), math.log(p1)]]))


def test_update_waits_for_a_complete_rollout_and_n_zero_never_updates() -> None:
    config = dataclasses.replace(SMALL, rollout_steps=10)
    trainer = Trainer(PLATFORM, HPPO, config, [0], LOOP)
    agent = trainer.agent
    before = [p.detach().clone() for p in agent.actor.parameters()]
    while True:
        agent.store_episode(trainer.collect(agent.episodes).transitions)
        if agent.buffered_steps()[0] >= config.rollout_steps:
            break
        waiting = agent.update(1)  # an incomplete rollout: nothing trains
        assert waiting["updated"][0] == 0.0 and waiting["critic_loss"][0] == 0.0
    complete = agent.buffered_steps()[0]
    assert agent.update(0)["updated"][0] == 0.0  # n == 0: collect only
    assert agent.buffered_steps()[0] == complete
    assert all(torch.equal(a, b) for a, b in zip(before, agent.actor.parameters(), strict=True))
    done = agent.update(7)  # any n >= 1: the update of the complete rollout
    assert done["updated"][0] == 1.0 and done["critic_loss"][0] > 0.0
    assert agent.buffered_steps()[0] == 0
    assert not all(torch.equal(a, b) for a, b in zip(before, agent.actor.parameters(), strict=True))
    trainer.close()


def _three_episodes(rollout_steps: int) -> tuple[Trainer, int]:
    trainer = Trainer(
        PLATFORM, HPPO, dataclasses.replace(SMALL, rollout_steps=rollout_steps), [0], LOOP
    )
    for _ in range(3):
        trainer.agent.store_episode(trainer.collect(trainer.agent.episodes).transitions)
    return trainer, int(trainer.agent.buffered_steps()[0])


def test_a_rollout_of_exactly_rollout_steps_is_complete() -> None:
    """The same three episodes (seed 0) against a rollout length of their steps and one more."""
    probe, n = _three_episodes(10**6)
    probe.close()
    for rollout_steps, updated in ((n, 1.0), (n + 1, 0.0)):
        trainer, buffered = _three_episodes(rollout_steps)
        assert buffered == n
        assert trainer.agent.update(1)["updated"][0] == updated, rollout_steps
        trainer.close()


def test_divergence_is_detected_and_reported() -> None:
    """Rates that blow the networks up mark the members diverged; training goes on."""
    config = dataclasses.replace(SMALL, lr_actor=1e12, lr_critic=1e12, grad_clip=1e12)
    result = train(PLATFORM, HPPO, config, [0, 1], LOOP)
    assert result.diverged.all()


def test_an_episode_it_did_not_explore_is_refused() -> None:
    trainer = Trainer(PLATFORM, HPPO, SMALL, [0], LOOP)
    ep = trainer.collect(0)
    other = Trainer(PLATFORM, HPPO, SMALL, [0], LOOP).agent
    with pytest.raises(ValueError, match="exactly once per env step"):
        other.store_episode(ep.transitions)
    trainer.close()


# ---------------------------------------------------------------------- HER refusal
REFUSAL = "H-PPO is on-policy: HER does not apply"


@pytest.mark.parametrize("her", ["future:4", "none"])
def test_her_is_refused_in_one_line(her: str) -> None:
    with pytest.raises(ConfigError, match=REFUSAL) as info:
        algo_config(HPPO, {"her": her}, "--her")
    assert str(info.value).startswith("--her: ") and "\n" not in str(info.value)


def test_her_in_an_experiment_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "e.toml"
    path.write_text('episodes = 2\n[[runs]]\nlabel = "H-PPO"\nalgo = "hppo"\nher = "future:4"\n')
    with pytest.raises(ConfigError, match=f"runs\\[0\\] \\('H-PPO'\\).params: {REFUSAL}"):
        experiments.load(str(path))
    done = subprocess.run(
        [sys.executable, "-m", "benchmark", "train", "--algo", "hppo", "--her", "future:4"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 2 and REFUSAL in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1 and "Traceback" not in done.stderr


# ---------------------------------------------------------------------- learning
def test_learns_on_platform_within_a_short_budget() -> None:
    """Platform's reward is dense (the distance travelled), so a short run shows learning
    where UAVNav's and PeerMoving's sparse ones show nothing yet (H-PPO has no HER): 150
    episodes on 3 seeds, with a 10x actor rate and 10 actor epochs (HyAR's 1e-4 and 2 epochs
    need far longer; HyAR trains 200k steps). Each seed's training return over its last 30
    episodes beats its first 30 and the random policy's (measured when written: first 30
    0.13-0.20, last 30 0.27-0.30, random 0.16 over 150 episodes)."""
    torch.set_num_threads(1)
    config = HPPOConfig(hidden=(64, 64), lr_actor=1e-3, actor_epochs=10, minibatch_size=64)
    loop = LoopConfig(episodes=150, updates_per_episode=1, eval_every=150, eval_goals=2)
    seeds = [0, 1, 2]
    hppo = train(PLATFORM, HPPO, config, seeds, loop).train["return"].reshape(150, 3)
    random_cls = algorithms.REGISTRY["random"]
    rand = train(PLATFORM, random_cls, random_cls.Config(), seeds, loop).train["return"]
    first, last = hppo[:30].mean(0), hppo[-30:].mean(0)
    assert (last > first + 0.05).all(), (first, last)
    assert (last > rand.mean() + 0.05).all(), (last, rand.mean())
