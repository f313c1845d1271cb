"""Env step throughput (``make bench``): the single env and the native vector env.

Each benchmark records ``extra_info["env_steps_per_call"]``, so env steps per second is
``env_steps_per_call * ops``; compare the rows of one run (ratios), never absolute times.
The actions are valid, precomputed and varied (turns, full power, braking), and the envs are
warmed up so copies are desynchronised and autoresets happen inside the timed calls.
``make test`` runs these once (``--benchmark-disable``) as plain correctness tests.
"""

from __future__ import annotations

import itertools
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import envs
from envs.vector import UAVNavVectorEnv

ENV_IDS = sorted(envs.ENV_IDS)
N_ACTION_BATCHES = 64
WARMUP_STEPS = 150


def _action_batches(space: gym.spaces.Tuple, n: int, count: int, seed: int) -> list[Any]:
    """``count`` valid batched actions (k int64 [n], parameters float32 [n, 1]); about a
    quarter of the parameters at full power, so episodes also end by crashes."""
    rng = np.random.default_rng(seed)
    highs = [box.high[0] for box in space[1]]
    batches = []
    for _ in range(count):
        k = rng.integers(0, len(highs), size=n, dtype=np.int64)
        params = []
        for h in highs:
            p = rng.uniform(-h, h, size=(n, 1)).astype(np.float32)
            p[rng.random((n, 1)) < 0.25] = h
            params.append(p)
        batches.append((k, tuple(params)))
    return batches


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_single_env_step(benchmark: Any, env_id: str) -> None:
    benchmark.group = f"env-step {env_id}"
    env = gym.make(env_id)
    env.reset(seed=0)
    actions = [
        (np.int64(k[0]), (p[0][0], p[1][0]))
        for k, p in _action_batches(env.action_space, 1, N_ACTION_BATCHES, 0)
    ]
    assert all(env.action_space.contains(a) for a in actions)
    cycle = itertools.cycle(actions)
    episodes = 0

    def step() -> dict[str, np.ndarray]:
        nonlocal episodes
        obs, _, terminated, truncated, _ = env.step(next(cycle))
        if terminated or truncated:
            episodes += 1
            obs, _ = env.reset()
        return obs

    for _ in range(WARMUP_STEPS):
        step()
    assert episodes > 0, "the warm-up must span episode ends"
    benchmark.extra_info["env_steps_per_call"] = 1
    obs = benchmark(step)
    assert env.observation_space.contains(obs)


@pytest.mark.parametrize("num_envs", [1, 64, 1024])
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_vector_env_step(benchmark: Any, env_id: str, num_envs: int) -> None:
    benchmark.group = f"env-step {env_id}"
    vec = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point")
    assert isinstance(vec, UAVNavVectorEnv)
    vec.reset(seed=0)
    actions = _action_batches(vec.single_action_space, num_envs, N_ACTION_BATCHES, 1)
    assert all(vec.action_space.contains(a) for a in actions)
    cycle = itertools.cycle(actions)
    finished = 0
    for _ in range(WARMUP_STEPS):
        _, _, terminated, truncated, _ = vec.step(next(cycle))
        finished += int((terminated | truncated).sum())
    assert finished >= num_envs, "the warm-up must span autoresets"

    def step() -> tuple[Any, ...]:
        return vec.step(next(cycle))

    benchmark.extra_info["env_steps_per_call"] = num_envs
    obs, reward, terminated, truncated, _ = benchmark(step)
    assert vec.observation_space.contains(obs)
    assert reward.shape == terminated.shape == truncated.shape == (num_envs,)
