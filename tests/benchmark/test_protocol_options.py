"""The settings the published Platform and Goal protocols need (docs/hyperparameters.md,
"Published protocols"): ``updates_per_step``, ``learning_starts`` and ``final_eval_goals`` of
the loop, and ``tau_actor``, ``reward_scale``, ``warmup_episodes`` and ``inverting_gradients``
of the off-policy algorithms. Each does what it says, stays member-independent, and is refused
in one line when malformed; their defaults reproducing today's numbers is
tests/golden/test_golden.py."""

from __future__ import annotations

import copy
import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

from algorithms import REGISTRY
from algorithms.base import OffPolicyConfig
from algorithms.dqn_discrete import DQNDiscreteConfig
from algorithms.off_policy import DRAW_BLOCK, invert_gradients
from benchmark import experiments
from benchmark.config import ConfigError, algo_config, job_parts
from benchmark.evaluate import Evaluator
from benchmark.jobs import Job
from benchmark.loop import LoopConfig, Trainer, train

PLATFORM = "PAMDP/Platform-v0"
SMALL = {"hidden": (16,), "batch_size": 8, "buffer_size": 400, "her": "none"}


def _config(algo: str = "pdqn", **params: Any) -> Any:
    return algo_config(REGISTRY[algo], {**SMALL, **params}, "test")


def _loop(**kwargs: Any) -> LoopConfig:
    return LoopConfig(**{"episodes": 6, "eval_every": 3, "eval_goals": 2, **kwargs})


def _trained(loop: LoopConfig, seeds: list[int], algo: str = "pdqn", **params: Any) -> Trainer:
    trainer = Trainer(PLATFORM, REGISTRY[algo], _config(algo, **params), seeds, loop)
    for episode in range(loop.episodes):
        trainer.train_episode(episode)
    return trainer


# ------------------------------------------------------------------ updates per step, warm-up
def test_updates_per_step_gives_each_member_one_step_per_env_step() -> None:
    trainer = _trained(_loop(updates_per_step=1.0), [0, 1, 2])
    steps = trainer.agent.critic_opt.member_steps
    assert steps.tolist() == trainer.collected.tolist()
    assert len(set(steps.tolist())) > 1  # members took different numbers of steps
    assert trainer.agent.actor_opt.member_steps.tolist() == steps.tolist()


def test_learning_starts_counts_only_the_steps_after_the_threshold() -> None:
    """MP-DQN's initial memory threshold: one update after every step once the memory holds
    learning_starts transitions, so collected - learning_starts + 1 in all."""
    trainer = _trained(_loop(updates_per_step=1.0, learning_starts=9), [0, 1, 2])
    expected = np.maximum(trainer.collected - 9 + 1, 0)
    assert trainer.agent.critic_opt.member_steps.tolist() == expected.tolist()


def test_fractional_rates_carry_over_between_episodes() -> None:
    trainer = _trained(_loop(updates_per_step=0.5), [0, 1])
    expected = np.floor(0.5 * trainer.collected + 0.5)
    assert trainer.agent.critic_opt.member_steps.tolist() == expected.tolist()


def test_learning_starts_holds_back_updates_per_episode_per_member() -> None:
    loop = _loop(updates_per_episode=2, learning_starts=6)
    trainer = Trainer(PLATFORM, REGISTRY["pdqn"], _config(), [0, 1, 2], loop)
    given = np.zeros(3, dtype=np.int64)
    for episode in range(loop.episodes):
        trainer.train_episode(episode)
        given += np.where(trainer.collected >= 6, 2, 0)
    assert trainer.agent.critic_opt.member_steps.tolist() == given.tolist()
    assert 0 < given.min() < given.max()  # the members crossed the threshold apart


@pytest.mark.parametrize(
    "options",
    [
        {"loop": {"updates_per_step": 1.0, "learning_starts": 5}},
        {"loop": {"updates_per_step": 1.0}, "params": {"warmup_episodes": 2}},
        {"loop": {"updates_per_episode": 3, "learning_starts": 7}},
    ],
)
def test_a_member_trains_alone_as_in_its_population(options: dict[str, Any]) -> None:
    """Per-member counts through the whole loop: seed 1 of seeds 0-2 = seed 1 alone, in
    train.csv, eval.csv and every weight."""
    loop, params = _loop(**options.get("loop", {})), options.get("params", {})
    pop = train(PLATFORM, REGISTRY["mpdqn"], _config("mpdqn", **params), [0, 1, 2], loop)
    alone = train(PLATFORM, REGISTRY["mpdqn"], _config("mpdqn", **params), [1], loop)
    for table in ("train", "evaluation"):
        mine, theirs = getattr(pop, table), getattr(alone, table)
        for column in mine:
            if column == "member":
                continue
            np.testing.assert_array_equal(mine[column][mine["member"] == 1], theirs[column])
    for name, net in pop.agent.networks().items():
        for key, value in net.state_dict().items():
            assert torch.equal(value[1], alone.agent.networks()[name].state_dict()[key][0])


def test_warmup_episodes_act_uniformly_then_start_the_schedule() -> None:
    cfg = dataclasses.replace(OffPolicyConfig(), warmup_episodes=3, epsilon_episodes=10)
    assert [cfg.epsilon(e) for e in range(3)] == [1.0, 1.0, 1.0]
    base = OffPolicyConfig(epsilon_episodes=10)
    assert [cfg.epsilon(e + 3) for e in range(12)] == [base.epsilon(e) for e in range(12)]
    # a warm-up step is the uniform action of the member's exploration draws (every coin of
    # [0, 1) is below epsilon 1)
    agent = Trainer(PLATFORM, REGISTRY["pdqn"], _config(warmup_episodes=1), [0], _loop()).agent
    rng = copy.deepcopy(agent._explore_rngs[0])
    obs = {"observation": np.zeros((1, 5, 9), np.float32), "desired_goal": np.zeros((1, 5, 0))}
    k, x = agent.act(obs, explore=True)
    draws = agent.draw_exploration(rng, DRAW_BLOCK, 5)
    assert np.array_equal(k[0], draws["k"][0]) and np.array_equal(
        x[0], draws["x"][0].astype(np.float32)
    )


@pytest.mark.parametrize("algo", ["pdqn", "paddpg"])
def test_random_actions_can_keep_the_actors_noised_parameters(algo: str) -> None:
    """epsilon_uniform_params = false (MP-DQN): a random action is a random k (PA-DDPG:
    random scores) with the actor's parameters plus the noise; the draws are the same."""
    loop = _loop()
    obs = {"observation": np.zeros((1, 6, 9), np.float32), "desired_goal": np.zeros((1, 6, 0))}
    agents = {
        flag: Trainer(
            PLATFORM,
            REGISTRY[algo],
            _config(algo, epsilon_uniform_params=flag, noise_std=0.0),
            [0],
            loop,
        ).agent
        for flag in (True, False)
    }
    greedy_x = agents[False].act(obs, explore=False)[1]
    (k_u, x_u), (k_a, x_a) = (agents[flag].act(obs, explore=True) for flag in (True, False))
    assert np.array_equal(k_u, k_a)  # epsilon 1 at episode 0: the same random actions
    assert np.array_equal(x_a, greedy_x) and not np.array_equal(x_u, greedy_x)
    for agent in agents.values():
        agent._episode_draws.discard()
    with pytest.raises(ValueError, match="epsilon_uniform_params must stay true for dqn-discrete"):
        DQNDiscreteConfig(epsilon_uniform_params=False)


# ------------------------------------------------------------------ reward scale, tau_actor
def test_reward_scale_scales_what_is_learned_not_what_is_logged() -> None:
    loop = _loop(episodes=1)
    plain = _trained(loop, [0])
    scaled = _trained(loop, [0], reward_scale=0.02)
    state = plain.agent._replay_rngs[0].bit_generator.state
    scaled.agent._replay_rngs[0].bit_generator.state = state
    a, b = plain.agent.sample_steps(1)[0], scaled.agent.sample_steps(1)[0]
    assert b.reward.dtype == torch.float32
    assert torch.equal(b.reward, a.reward * np.float32(0.02))
    run = {
        s: train(PLATFORM, REGISTRY["pdqn"], _config(reward_scale=s), [0], loop) for s in (1, 0.02)
    }
    np.testing.assert_array_equal(run[1].train["return"], run[0.02].train["return"])


@pytest.mark.parametrize("algo", ["pdqn", "paddpg"])
def test_tau_actor_moves_the_actor_target_at_its_own_rate(algo: str) -> None:
    trainer = _trained(
        _loop(episodes=1, updates_per_episode=0), [0, 1], algo, tau=0.5, tau_actor=0.0
    )
    agent = trainer.agent
    actor_before = [p.clone() for p in agent.actor_target.parameters()]
    critic_before = [p.clone() for p in agent.critic_target.parameters()]
    agent.update(1)
    for p, q in zip(agent.actor_target.parameters(), actor_before, strict=True):
        assert torch.equal(p, q)  # tau_actor 0: the actor's target stays
    online = list(agent.critic.parameters())
    for p, q, o in zip(agent.critic_target.parameters(), critic_before, online, strict=True):
        assert torch.equal(p, torch.lerp(q, o, 0.5))  # tau 0.5: the critic's moves


# ------------------------------------------------------------------ inverting gradients
def test_invert_gradients_vanish_at_the_bound_they_point_to() -> None:
    grad = torch.tensor([1.0, 1.0, 1.0, -1.0, -1.0, -1.0, 2.0])
    x = torch.tensor([-1.0, 0.0, 1.0, -1.0, 0.0, 1.0, 1.5])
    assert invert_gradients(grad, x).tolist() == [1.0, 0.5, 0.0, -0.0, -0.5, -1.0, -0.5]


def test_inverted_actor_loss_has_the_inverted_gradient() -> None:
    """The P-DQN actor loss with inverting gradients: d loss / d raw = -invert(dQ/dx)."""
    agent = _trained(
        _loop(episodes=1, updates_per_episode=0), [0, 1], inverting_gradients=True
    ).agent
    b = agent.sample_steps(1)[0]
    raw = agent.actor(b.obs, b.goal).detach().requires_grad_(True)
    x = raw.detach().requires_grad_(True)
    (dq,) = torch.autograd.grad(
        agent.q_values(agent.critic, b.obs, b.goal, x).sum(-1).mean(1).sum(), x
    )
    loss = agent.inverted_gradient_loss(
        raw, lambda a: agent.q_values(agent.critic, b.obs, b.goal, a).sum(-1).mean(1)
    )
    (got,) = torch.autograd.grad(loss.sum(), raw)
    assert torch.equal(got, -invert_gradients(dq, raw.detach()))


@pytest.mark.parametrize("algo", ["pdqn", "mpdqn", "paddpg"])
def test_unbounded_actor_acts_inside_the_bounds(algo: str) -> None:
    agent = _trained(
        _loop(episodes=1, updates_per_episode=0), [0], algo, inverting_gradients=True
    ).agent
    with torch.no_grad():
        agent.actor.layers[-1].bias.fill_(5.0)  # raw outputs far outside [-1, 1]
    obs = {
        "observation": np.zeros((1, 4, 9), np.float32),
        "desired_goal": np.zeros((1, 4, 0), np.float32),
    }
    for explore in (False, True):
        _, x = agent.act(obs, explore)
        assert np.all(np.abs(x) <= 1.0)
    agent._episode_draws.discard()


# ------------------------------------------------------------------ final evaluation
def test_final_evaluation_has_its_own_number_of_goals() -> None:
    loop = _loop(episodes=3, updates_per_episode=1, final_eval_goals=5)
    result = train(PLATFORM, REGISTRY["pdqn"], _config(), [0, 1], loop)
    last = result.evaluation["episode"] == 3
    final = Evaluator(PLATFORM, 2, 5)(result.agent)
    np.testing.assert_array_equal(result.evaluation["mean_return"][last], final["return"])
    assert not np.array_equal(final["return"], Evaluator(PLATFORM, 2, 2)(result.agent)["return"])
    assert loop.goals_after(3) == 5 and loop.goals_after(0) == loop.goals_after(2) == 2


# ------------------------------------------------------------------ a budget in env steps
def _by_member(table: dict[str, np.ndarray], member: int) -> dict[str, np.ndarray]:
    return {k: v[table["member"] == member] for k, v in table.items() if k != "member"}


def test_max_env_steps_ends_each_members_training_at_its_budget() -> None:
    loop = _loop(
        episodes=40, updates_per_step=1.0, eval_every=4, final_eval_goals=3, max_env_steps=25
    )
    result = train(PLATFORM, REGISTRY["pdqn"], _config(), [0, 1, 2], loop)
    last_episodes = []
    for m in range(3):
        rows = _by_member(result.train, m)
        steps = np.cumsum(rows["length"])
        assert steps[-1] >= 25 > steps[-2]  # the episode that reaches the budget is its last
        assert rows["episode"].tolist() == list(range(len(steps)))
        last_episodes.append(int(rows["episode"][-1]))
        evals = _by_member(result.evaluation, m)
        assert evals["episode"][-1] == last_episodes[-1] + 1  # evaluated after its last episode
        assert set(evals["episode"][:-1]) <= {0, 4, 8, 12, 16, 20, 24, 28, 32, 36}
    assert result.agent.critic_opt.member_steps.tolist() == [
        int(_by_member(result.train, m)["length"].sum()) for m in range(3)
    ]
    assert len(set(last_episodes)) > 1  # members finished apart
    assert len(result.episode_wall_s) == max(last_episodes) + 1  # then the loop stopped
    # each member's last evaluation is on final_eval_goals goals of its final policy
    final = Evaluator(PLATFORM, 3, 3)(result.agent)
    for m in range(3):
        assert _by_member(result.evaluation, m)["mean_return"][-1] == final["return"][m]


def test_a_member_with_a_step_budget_trains_alone_as_in_its_population() -> None:
    loop = _loop(episodes=40, updates_per_step=1.0, eval_every=3, max_env_steps=20)
    pop = train(PLATFORM, REGISTRY["paddpg"], _config("paddpg"), [0, 1, 2], loop)
    alone = train(PLATFORM, REGISTRY["paddpg"], _config("paddpg"), [2], loop)
    for table in ("train", "evaluation"):
        mine, theirs = _by_member(getattr(pop, table), 2), _by_member(getattr(alone, table), 0)
        for column, values in mine.items():
            np.testing.assert_array_equal(values, theirs[column])
    for name, net in pop.agent.networks().items():
        for key, value in net.state_dict().items():
            assert torch.equal(value[2], alone.agent.networks()[name].state_dict()[key][0])


def test_episodes_caps_a_step_budget() -> None:
    loop = _loop(episodes=3, max_env_steps=10_000)
    result = train(PLATFORM, REGISTRY["random"], REGISTRY["random"].Config(), [0, 1], loop)
    assert result.train["episode"].tolist() == [0, 0, 1, 1, 2, 2]
    assert result.evaluation["episode"].tolist() == [0, 0, 3, 3]


# ------------------------------------------------------------------ validation, one line each
@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"updates_per_step": -1.0}, "updates_per_step must be a finite number >= 0"),
        ({"updates_per_step": float("inf")}, "updates_per_step must be a finite number >= 0"),
        ({"learning_starts": -1}, "learning_starts must be an integer >= 0"),
        ({"learning_starts": 2.5}, "learning_starts must be an integer >= 0"),
        ({"final_eval_goals": 0}, "final_eval_goals must be an integer >= 1"),
        ({"max_env_steps": 0}, "max_env_steps must be an integer >= 1"),
    ],
)
def test_loop_options_are_validated(kwargs: dict[str, Any], message: str) -> None:
    with pytest.raises(ValueError, match=message) as info:
        LoopConfig(**kwargs)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(
    ("params", "message"),
    [
        ({"tau_actor": 1.5}, r"tau_actor must be a number in \[0, 1\]"),
        ({"tau_actor": "fast"}, "tau_actor: expected a number"),
        ({"reward_scale": 0.0}, "reward_scale must be a finite number > 0"),
        ({"warmup_episodes": -2}, "warmup_episodes must be an integer >= 0"),
        ({"inverting_gradients": 1}, "inverting_gradients: expected true or false"),
    ],
)
def test_algorithm_options_are_validated(params: dict[str, Any], message: str) -> None:
    with pytest.raises(ConfigError, match=message) as info:
        _config(**params)
    assert "\n" not in str(info.value)


def test_dqn_discrete_refuses_actor_options() -> None:
    for params in ({"inverting_gradients": True}, {"tau_actor": 0.1}):
        with pytest.raises(ValueError, match="dqn-discrete: it has no actor"):
            DQNDiscreteConfig(**params)


def _experiment(tmp_path: Path, text: str) -> experiments.Experiment:
    path = tmp_path / "protocol.toml"
    path.write_text(
        f'envs = ["{PLATFORM}"]\nseeds = 2\nepisodes = 3\n{text}\n'
        '[[runs]]\nlabel = "P-DQN"\nalgo = "pdqn"\nher = "none"\n'
        "params = { tau_actor = 0.001, reward_scale = 0.02, inverting_gradients = true }\n"
    )
    return experiments.load(str(path))


@pytest.mark.parametrize(
    ("loop", "message"),
    [
        ('updates_per_step = "one"', r"loop.updates_per_step: expected a number >= 0"),
        ("updates_per_step = -0.5", r"loop.updates_per_step: expected a number >= 0"),
        ("learning_starts = -1", r"loop.learning_starts: expected an integer >= 0"),
        ("final_eval_goals = 0", r"loop.final_eval_goals: expected an integer >= 1"),
        ("max_env_steps = 2.5", r"loop.max_env_steps: expected an integer >= 1"),
    ],
)
def test_the_loader_refuses_bad_loop_options(tmp_path: Path, loop: str, message: str) -> None:
    with pytest.raises(ConfigError, match=message) as info:
        _experiment(tmp_path, f"[loop]\n{loop}")
    assert "\n" not in str(info.value)


def test_options_reach_the_job_and_back_from_its_config(tmp_path: Path) -> None:
    exp = _experiment(
        tmp_path,
        "[loop]\nupdates_per_step = 1\nlearning_starts = 500\nfinal_eval_goals = 1000\n"
        "max_env_steps = 200000",
    )
    (job,) = exp.jobs()
    _, cfg, loop = job_parts(job.config)
    assert (cfg.tau_actor, cfg.reward_scale, cfg.inverting_gradients) == (0.001, 0.02, True)
    assert (loop.updates_per_step, loop.learning_starts, loop.final_eval_goals) == (1.0, 500, 1000)
    assert loop.max_env_steps == 200_000
    plain = Job.create("e", PLATFORM, "P", "pdqn", _config(), LoopConfig(), [0])
    assert plain.config["algo_config"]["tau_actor"] is None  # written as null, read back as None
    assert job_parts(plain.config)[1].tau_actor is None


# ------------------------------------------------------------------ how the protocols are listed
def test_list_names_every_registered_env_and_the_step_budgets(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """``benchmark list`` shows every env an experiment can name (the standard and peer envs
    too) and counts a step-budgeted job in seed-steps, as its episode count is only a cap."""
    import argparse

    import envs
    from benchmark.commands import cmd_list

    assert cmd_list(argparse.Namespace()) == 0
    out = capsys.readouterr().out
    listed = out.split("envs:\n", 1)[1]
    for env_id in envs.all_env_ids():
        assert f"  {env_id}\n" in listed
    jobs = experiments.load("standard_hyar").jobs()
    stepped = [j for j in jobs if j.config["loop"].get("max_env_steps") is not None]
    assert stepped, "standard_hyar budgets its learners in env steps"
    steps = sum(len(j.seeds) * j.config["loop"]["max_env_steps"] for j in stepped)
    row = next(line for line in out.splitlines() if line.startswith("  standard_hyar "))
    assert f"{steps:,} seed-steps" in row
    mpdqn = next(line for line in out.splitlines() if line.startswith("  standard_mpdqn "))
    assert "seed-steps" not in mpdqn  # episode budgets only


def test_reproduce_standard_runs_both_published_protocols() -> None:
    """The make target trains exactly the two protocol files, the start experiment and the
    experiment of MP-DQN's code choices, refusing a dirty tree."""
    makefile = (Path(__file__).resolve().parents[2] / "Makefile").read_text()
    assert (
        "STANDARD     := standard_mpdqn standard_start standard_mpdqn_code_choices "
        "standard_hyar\n" in makefile
    )
    recipe = makefile.split("\nreproduce-standard: $(STAMP)\n", 1)[1].split("\n\n", 1)[0]
    assert "$(PY) -m benchmark run $(STANDARD) $(RUN_FLAGS) $(CLEAN_FLAG)" in recipe
    assert set(experiments.available()) >= {
        "standard_mpdqn",
        "standard_start",
        "standard_mpdqn_code_choices",
        "standard_hyar",
    }


def test_hyars_pa_ddpg_explores_as_its_scripts() -> None:
    """HyAR's PA-DDPG scripts noise the scores and the parameters at every step, std 0.1 on
    Platform and 1.0 -> 0.1 over the first 1000 episodes on Goal; no epsilon-greedy."""
    runs = {run.label: run.algo_config for run in experiments.load("standard_hyar").runs}
    platform, goal = runs["PA-DDPG (Platform)"], runs["PA-DDPG (Goal)"]
    assert platform.score_noise and goal.score_noise
    assert {platform.noise(e) for e in (0, 500, 10**5)} == {0.1}
    assert goal.noise(0) == 1.0 and goal.noise(500) == pytest.approx(0.55)
    assert goal.noise(1000) == goal.noise(10**5) == 0.1
    for label in ("P-DQN (Goal)", "MP-DQN (Platform)"):  # Q-value actions: epsilon-greedy
        assert not runs[label].score_noise
