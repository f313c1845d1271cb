"""The contract of docs/architecture.md section 3, checked for every registered algorithm.

A new algorithm is done when it passes these: shapes and dtypes of ``act``, actions inside the
env's space after rescaling, determinism, member independence (seed i trained inside a
population equals seed i trained alone), ``state_dict`` round trip, no NaN after training.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch

import algorithms
from algorithms.base import GoalFunctions, HybridActionSpec, OffPolicyConfig
from algorithms.her import HERConfig
from benchmark.loop import LoopConfig, make_agent, train

ENV_ID = "PAMDP/UAVNav-v0"
ALGORITHMS = sorted(algorithms.REGISTRY)
SMALL_LOOP = LoopConfig(episodes=3, updates_per_episode=4, eval_every=3, eval_goals=4)


def small_config(cls: type, her_mode: str | None = None) -> Any:
    """The algorithm's default config with small networks and batches, for speed; with
    ``her_mode``, HER future:4 relabelled at that time ("store" or "sample")."""
    config = cls.Config()
    if isinstance(config, OffPolicyConfig):
        config = dataclasses.replace(config, hidden=(32, 32), batch_size=32, buffer_size=2_000)
        if her_mode is not None:
            config = dataclasses.replace(config, her=HERConfig("future", 4, her_mode))
    return config


CASES = [(name, None) for name in ALGORITHMS] + [
    (name, mode)
    for name in ALGORITHMS
    if issubclass(algorithms.REGISTRY[name].Config, OffPolicyConfig)
    for mode in ("store", "sample")
]
"""(algorithm, HER mode): every algorithm's defaults, and each off-policy one with HER
relabelled at store time and at sample time."""


def random_obs(space: gym.spaces.Dict, s: int, e: int, seed: int) -> dict[str, np.ndarray]:
    space = gym.spaces.Dict(space.spaces)
    space.seed(seed)
    samples = [space.sample() for _ in range(s * e)]
    return {
        key: np.stack([x[key] for x in samples]).reshape(s, e, *space[key].shape)
        for key in space.spaces
    }


def parameters_of_member(agent: Any, member: int) -> dict[str, torch.Tensor]:
    nets = agent.networks() if hasattr(agent, "networks") else {}
    return {
        f"{name}.{key}": value[member].clone()
        for name, net in nets.items()
        for key, value in net.state_dict().items()
    }


@pytest.fixture(scope="module")
def env() -> gym.Env:
    return gym.make(ENV_ID)


def test_registry_resolves_names_and_paths() -> None:
    assert algorithms.resolve("pdqn") is algorithms.REGISTRY["pdqn"]
    assert algorithms.resolve("algorithms.pdqn:PDQN") is algorithms.REGISTRY["pdqn"]
    with pytest.raises(ValueError, match="registered"):
        algorithms.resolve("no-such-algorithm")
    with pytest.raises(ValueError, match="cannot import"):
        algorithms.resolve("no_such_package.mod:Algo")
    with pytest.raises(ValueError, match="has no"):
        algorithms.resolve("algorithms.pdqn:Missing")


@pytest.mark.parametrize("name", ALGORITHMS)
@pytest.mark.parametrize("explore", [True, False])
def test_act_shapes_dtypes_and_bounds(name: str, explore: bool, env: gym.Env) -> None:
    cls = algorithms.REGISTRY[name]
    agent = make_agent(cls, small_config(cls), ENV_ID, [0, 1, 2], {})
    obs = random_obs(env.observation_space, 3, 5, seed=1)
    k, x = agent.act(obs, explore)
    spec = HybridActionSpec(env.action_space)
    assert k.dtype == np.int64 and k.shape == (3, 5)
    assert x.dtype == np.float32 and x.shape == (3, 5, spec.num_params)
    assert np.all((k >= 0) & (k < spec.num_actions))
    assert np.all(np.abs(x) <= 1.0)
    batch_space = gym.vector.utils.batch_space(env.action_space, 15)
    assert batch_space.contains(spec.to_env(k.reshape(-1), x.reshape(15, -1)))


@pytest.mark.parametrize(("name", "her_mode"), CASES)
def test_same_seeds_give_identical_numbers(name: str, her_mode: str | None) -> None:
    cls = algorithms.REGISTRY[name]
    a = train(ENV_ID, cls, small_config(cls, her_mode), [3, 4], SMALL_LOOP)
    b = train(ENV_ID, cls, small_config(cls, her_mode), [3, 4], SMALL_LOOP)
    for key in a.train:
        if key != "wall_s":
            np.testing.assert_array_equal(a.train[key], b.train[key], err_msg=key)
    for key in a.evaluation:
        np.testing.assert_array_equal(a.evaluation[key], b.evaluation[key], err_msg=key)
    for key, value in parameters_of_member(a.agent, 1).items():
        torch.testing.assert_close(value, parameters_of_member(b.agent, 1)[key], rtol=0, atol=0)


@pytest.mark.parametrize(("name", "her_mode"), CASES)
def test_member_trained_in_a_population_equals_member_trained_alone(
    name: str, her_mode: str | None
) -> None:
    cls = algorithms.REGISTRY[name]
    config = small_config(cls, her_mode)
    population = train(ENV_ID, cls, config, [5, 6, 7, 8], SMALL_LOOP)
    alone = train(ENV_ID, cls, config, [7], SMALL_LOOP)
    in_pop = population.train["member"] == 2
    for key in ("return", "success", "length"):
        np.testing.assert_array_equal(population.train[key][in_pop], alone.train[key], err_msg=key)
    ev = population.evaluation["member"] == 2
    np.testing.assert_array_equal(
        population.evaluation["success_rate"][ev], alone.evaluation["success_rate"]
    )
    solo = parameters_of_member(alone.agent, 0)
    for key, value in parameters_of_member(population.agent, 2).items():
        assert torch.equal(value, solo[key]), key


@pytest.mark.parametrize("name", ALGORITHMS)
def test_state_dict_round_trip(name: str, env: gym.Env) -> None:
    cls = algorithms.REGISTRY[name]
    trained = train(ENV_ID, cls, small_config(cls), [0, 1], SMALL_LOOP).agent
    fresh = make_agent(cls, small_config(cls), ENV_ID, [0, 1], {})
    fresh.load_state_dict(trained.state_dict())
    obs = random_obs(env.observation_space, 2, 7, seed=3)
    k1, x1 = trained.act(obs, False)
    k2, x2 = fresh.act(obs, False)
    np.testing.assert_array_equal(k1, k2)
    np.testing.assert_array_equal(x1, x2)
    # Exploration streams are restored too.
    np.testing.assert_array_equal(trained.act(obs, True)[1], fresh.act(obs, True)[1])
    wrong = make_agent(cls, small_config(cls), ENV_ID, [0, 9], {})
    with pytest.raises(ValueError, match="seeds"):
        wrong.load_state_dict(trained.state_dict())


@pytest.mark.parametrize("name", ALGORITHMS)
def test_no_nan_after_training(name: str) -> None:
    cls = algorithms.REGISTRY[name]
    result = train(ENV_ID, cls, small_config(cls), [0, 1], SMALL_LOOP)
    assert not result.diverged.any()
    for key, value in result.train.items():
        assert np.all(np.isfinite(value)), key
    metrics = result.agent.update(3)
    for key, value in metrics.items():
        assert value.shape == (2,) and np.all(np.isfinite(value)), key
    for value in parameters_of_member(result.agent, 0).values():
        assert torch.isfinite(value).all()


def test_her_without_goal_functions_is_refused(env: gym.Env) -> None:
    cls = algorithms.REGISTRY["pdqn"]
    with pytest.raises(ValueError, match="goal"):
        cls(env.observation_space, env.action_space, small_config(cls), [0])
    fns = GoalFunctions(env.unwrapped.compute_reward, env.unwrapped.compute_terminated)
    cls(env.observation_space, env.action_space, small_config(cls), [0], goal_fns=fns)


def test_divergence_is_detected_and_reported() -> None:
    """A learning rate that blows the critic up marks the member diverged, not averaged in."""
    cls = algorithms.REGISTRY["pdqn"]
    config = dataclasses.replace(small_config(cls), lr_critic=1e12, grad_clip=1e12)
    result = train(
        ENV_ID,
        cls,
        config,
        [0],
        LoopConfig(episodes=3, updates_per_episode=20, eval_every=3, eval_goals=2),
    )
    assert result.diverged.all()
