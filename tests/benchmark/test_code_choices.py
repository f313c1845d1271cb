"""Experiment standard_mpdqn_code_choices and its classes (variants/mpdqn_code.py): each run is
standard_mpdqn's MP-DQN on Platform with one class swapped in, the first is that experiment's
own job, and each class changes what it says and nothing else: unclipped parameters change
what is stored, not what the env receives; the terminal time limit marks only a truncated
episode's last step."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from algorithms.mpdqn import MPDQN
from benchmark import experiments
from benchmark.checker import check_algorithm
from benchmark.episodes import empty_batch
from benchmark.loop import LoopConfig, Trainer, make_agent
from variants.mpdqn_code import (
    MPDQNOUNoise,
    TerminalTimeLimit,
    UnclippedParameters,
)

BASE = "MP-DQN (Platform)"


def test_each_run_is_standard_mpdqns_mpdqn_with_one_class() -> None:
    (base,) = [r for r in experiments.load("standard_mpdqn").runs if r.label == BASE]
    runs = experiments.load("standard_mpdqn_code_choices").runs
    assert [r.algo for r in runs] == [
        "mpdqn",
        "variants.mpdqn_code:MPDQNUnclipped",
        "variants.mpdqn_code:MPDQNTerminalTimeLimit",
        "variants.mpdqn_code:MPDQNOUNoise",
        "variants.mpdqn_code:MPDQNBoth",
    ]
    for run in runs:
        assert run.algo_config == base.algo_config, run.label
        for field in ("envs", "seeds", "episodes", "loop", "env_options"):
            assert getattr(run, field) == getattr(base, field), (run.label, field)


def test_the_first_run_is_standard_mpdqns_own_job() -> None:
    (ours,) = [j for j in experiments.load("standard_mpdqn").jobs() if j.label == BASE]
    jobs = experiments.load("standard_mpdqn_code_choices").jobs()
    assert jobs[0].label == BASE and jobs[0].hash == ours.hash
    assert len({j.hash for j in jobs}) == 5
    for job in jobs[1:]:  # the variants are outside code: their own digest, ours unchanged
        assert job.config["code"]["training"] == ours.config["code"]["training"]
        assert "variants.mpdqn_code" in job.config["code"]["outside"]


class Captured(MPDQN):
    """MP-DQN that keeps the last batch handed to its replay buffer."""

    def store_episode(self, batch):  # type: ignore[no-untyped-def]
        self.stored = batch
        super().store_episode(batch)


class CapturedUnclipped(UnclippedParameters, Captured):
    pass


def _one_episode(cls: type, noise_std: float) -> tuple[Trainer, object]:
    (run,) = [r for r in experiments.load("standard_mpdqn").runs if r.label == BASE]
    # a start at the parameters' edge and a large noise, so that the noised parameters leave
    # [-1, 1] on most steps
    config = dataclasses.replace(
        run.algo_config, noise_std=noise_std, passthrough_bias=[0.95, 0.95, 0.95]
    )
    loop = LoopConfig(episodes=1, updates_per_episode=0, env_options={"scaled": True})
    trainer = Trainer("PAMDP/Platform-v0", cls, config, [0, 1], loop)
    trainer.train_episode(0)
    return trainer, trainer.agent.stored


def test_unclipped_parameters_are_stored_unbounded_and_the_env_gets_the_same() -> None:
    plain_trainer, plain = _one_episode(Captured, 0.3)
    mine_trainer, mine = _one_episode(CapturedUnclipped, 0.3)
    live = np.arange(plain.k.shape[2]) < plain.length[..., None]
    # the same episodes: same actions taken, same rewards and states
    np.testing.assert_array_equal(mine.length, plain.length)
    np.testing.assert_array_equal(mine.k[live], plain.k[live])
    np.testing.assert_array_equal(mine.reward[live], plain.reward[live])
    np.testing.assert_array_equal(mine.observation, plain.observation)
    # what is stored: ours clipped, the variant's unbounded, equal once clipped
    assert np.abs(plain.x[live]).max() <= 1.0
    assert np.abs(mine.x[live]).max() > 1.0
    np.testing.assert_array_equal(np.clip(mine.x[live], -1.0, 1.0), plain.x[live])
    assert "unclipped_steps" not in vars(mine_trainer.agent)  # handed over, not kept
    # greedy acting (evaluation) is unchanged
    obs = {
        key: v.reshape(2, 1, *v.shape[1:]) for key, v in plain_trainer.envs.reset([5, 6]).items()
    }
    for a, b in zip(
        plain_trainer.agent.act(obs, False), mine_trainer.agent.act(obs, False), strict=True
    ):
        np.testing.assert_array_equal(a, b)
    plain_trainer.close()
    mine_trainer.close()


def test_the_terminal_time_limit_marks_only_a_truncated_episodes_last_step() -> None:
    batch = empty_batch(1, 3, 5, 2, 0, 3)
    length = np.array([[5, 3, 2]])
    terminated = np.zeros((1, 3, 5), dtype=bool)
    terminated[0, 1, 2] = True  # slot 1 terminated at its last step; slots 0 and 2 truncated
    batch = batch._replace(length=length, terminated=terminated)
    seen = []

    class Base:
        def store_episode(self, b):  # type: ignore[no-untyped-def]
            seen.append(b)

    class Marked(TerminalTimeLimit, Base):
        pass

    Marked().store_episode(batch)
    want = terminated.copy()
    want[0, 0, 4] = want[0, 2, 1] = True
    np.testing.assert_array_equal(seen[0].terminated, want)
    assert not batch.terminated[0, 0, 4]  # the caller's batch is not changed


@pytest.mark.parametrize("algo", ["MPDQNUnclipped", "MPDQNTerminalTimeLimit", "MPDQNBoth"])
def test_each_variant_passes_the_algorithm_contract_on_platform(algo: str) -> None:
    report = check_algorithm(f"variants.mpdqn_code:{algo}", {}, None, "PAMDP/Platform-v0")
    assert report.passed, report.text()


def test_ou_noise_follows_the_process_on_the_chosen_parameters_only() -> None:
    """Two exploring steps with hand-made draws: the noise is X1 = d1, X2 = 0.85 X1 + d2 on
    the chosen action's parameters (the epsilon action's when the coin says so), nothing on
    the others; and the state carries over to the next call."""
    (run,) = [r for r in experiments.load("standard_mpdqn").runs if r.label == BASE]
    agent = make_agent(MPDQNOUNoise, run.algo_config, "PAMDP/Platform-v0", [0], {"scaled": True})
    mask = agent.actions.action_mask()  # [K=3, P=3] on Platform: one parameter per action
    rng = np.random.default_rng(0)
    x = np.zeros((1, 2, 3), dtype=np.float32)
    k = np.array([[0, 2]])
    d1, d2 = rng.normal(0, 0.01, (2, 1, 2, 3))
    draws = {"coin": np.array([[0.5, 0.0]]), "k": np.array([[1, 1]]), "x": np.zeros((1, 2, 3))}
    k1, x1 = agent.explore(k, x, {**draws, "noise": d1}, eps=0.1)  # copy 1 takes epsilon's k
    np.testing.assert_array_equal(k1, [[0, 1]])
    np.testing.assert_allclose(x1, np.where(mask[k1], d1, 0.0), rtol=1e-6)
    k2, x2 = agent.explore(k, x, {**draws, "noise": d2}, eps=0.1)
    np.testing.assert_allclose(x2, np.where(mask[k2], 0.85 * d1 + d2, 0.0), rtol=1e-6)
    plain = make_agent(MPDQN, run.algo_config, "PAMDP/Platform-v0", [0], {"scaled": True})
    _, gauss = plain.explore(k, x, {**draws, "noise": d2}, eps=0.1)
    np.testing.assert_allclose(gauss, d2, rtol=1e-6)  # ours: every parameter, no memory
