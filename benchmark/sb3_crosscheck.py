"""A cross-check by an outside implementation: Stable-Baselines3's ``DQN`` with its
``HerReplayBuffer`` on ``DiscretisedActions(gym.make(env_id))``, trained by SB3's own loop at
this suite's budget and evaluated greedily on the suite's evaluation goals, so its row sits
beside our ``HER-DQN (discretised)`` (experiment ``sb3_crosscheck``; stable-baselines3 is an
optional extra: ``pip install -e '.[sb3]'``).

What is matched to our HER-DQN (discretised) and how (docs/hyperparameters.md):

- budget: 200 episodes of at most 100 steps (training stops after the 200th episode);
- updates: 40 gradient steps of batch 128 after each episode (``train_freq=(1, "episode")``);
- replay: 50,000 real transitions, HER ``future`` with m = 4 relabelled at sample time
  (``HerReplayBuffer(n_sampled_goal=4)``);
- network: 128-64 ReLU (``net_arch``); goals scaled by the field size as ours are
  (:class:`ScaledGoals`); the action grid is our dqn-discrete's (5 points per parameter);
- optimiser: Adam at 1e-2 with gradient-norm clip 1.0;
- epsilon: 1 -> 0.1 linearly over the first 5,000 env steps (ours: over 50 episodes, which
  are 100 steps while nothing is learned yet);
- target network: Polyak 0.0203 per env step (ours: 0.05 per gradient step; the same mixing
  per 100-step episode);
- loss: SB3 DQN's Huber loss (ours: squared error), the one thing left as SB3 has it.

SB3 seeds Python's, NumPy's and torch's global generators from the model's ``seed``; seeds are
trained one after another in one process, so each seed's numbers are deterministic on one
thread. This is an algorithm with its own training loop (:class:`algorithms.base.SelfTraining`):
:func:`benchmark.loop.train` hands it the whole job (:meth:`SB3HerDQN.train_population`);
evaluation is the suite's own (:class:`benchmark.evaluate.Evaluator` on :class:`SB3HerDQN`
acting greedily).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces

import envs  # noqa: F401  (registers the ids)
from algorithms.base import (
    EvaluateCallback,
    HybridActionSpec,
    SelfTraining,
    SelfTrainingResult,
    TrainingSchedule,
)
from envs.wrappers import DiscretisedActions


@dataclass(frozen=True)
class SB3HerDQNConfig:
    """SB3 DQN + HER hyperparameters, set to this suite's HER-DQN (discretised) budget."""

    learning_rate: float = 1e-2
    """Adam rate (our lr_critic)."""
    batch_size: int = 128
    buffer_size: int = 50_000
    gamma: float = 0.98
    gradient_steps: int = 40
    """Gradient steps after every episode."""
    n_sampled_goal: int = 4
    """HER's m (SB3 relabels a share m / (m + 1) of each batch)."""
    hidden: tuple[int, ...] = (128, 64)
    max_grad_norm: float = 1.0
    epsilon_start: float = 1.0
    epsilon_end: float = 0.1
    epsilon_steps: int = 5_000
    """Env steps of the linear epsilon decay (50 episodes of 100 steps)."""
    tau: float = 0.0203
    """Polyak rate per env step: 1 - 0.95 ** 0.4, our 40 steps of 0.05 over 100 env steps."""
    bins: int = 5
    """Grid points per parameter (our dqn-discrete's)."""


class ScaledGoals(gym.ObservationWrapper):
    """Goals divided by ``scale`` (the field half size) in observations, and multiplied back
    before the env's goal functions, so SB3's network sees goals on the same scale as ours
    while HER's relabelled rewards stay the env's."""

    def __init__(self, env: gym.Env, scale: float) -> None:
        super().__init__(env)
        self.scale = float(scale)
        boxes = dict(env.observation_space.spaces)
        for key in ("achieved_goal", "desired_goal"):
            box = boxes[key]
            boxes[key] = spaces.Box(box.low / self.scale, box.high / self.scale, dtype=box.dtype)
        self.observation_space = spaces.Dict(boxes)

    def observation(self, observation: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        out = dict(observation)
        for key in ("achieved_goal", "desired_goal"):
            out[key] = (np.asarray(out[key]) / self.scale).astype(np.float32)
        return out

    def compute_reward(self, achieved_goal: Any, desired_goal: Any, info: Any) -> Any:
        fn = self.env.get_wrapper_attr("compute_reward")
        return fn(
            np.asarray(achieved_goal) * self.scale, np.asarray(desired_goal) * self.scale, info
        )

    def compute_terminated(self, achieved_goal: Any, desired_goal: Any, info: Any) -> Any:
        fn = self.env.get_wrapper_attr("compute_terminated")
        return fn(
            np.asarray(achieved_goal) * self.scale, np.asarray(desired_goal) * self.scale, info
        )


def make_sb3_env(env_id: str, env_options: dict[str, Any], bins: int) -> gym.Env:
    env = DiscretisedActions(gym.make(env_id, **env_options), bins=bins)
    return ScaledGoals(env, env.unwrapped.task.cfg.field_half_size)


LEARN_STEPS = 1_000_000
"""``total_timesteps`` handed to SB3's ``learn``: an upper bound (training stops at the
episode budget); SB3's epsilon schedule is a fraction of it."""


class SB3HerDQN(SelfTraining):
    """A population of SB3 DQN+HER models, one per seed, acting greedily through the suite's
    contract (``act``), so the suite's evaluator scores them on its own goals."""

    Config: ClassVar[type[SB3HerDQNConfig]] = SB3HerDQNConfig

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        config: SB3HerDQNConfig,
        seeds: Sequence[int],
        device: str = "cpu",
        *,
        env_id: str,
        env_options: dict[str, Any] | None = None,
    ) -> None:
        try:
            from stable_baselines3 import DQN, HerReplayBuffer
            from stable_baselines3.common.logger import Logger
        except ImportError:
            raise RuntimeError(
                "the SB3 cross-check needs stable-baselines3: pip install -e '.[sb3]'"
            ) from None
        self.cfg, self.seeds = config, [int(s) for s in seeds]
        self.num_members = len(self.seeds)
        self.diverged = np.zeros(self.num_members, dtype=bool)
        self.spec = HybridActionSpec(action_space)
        self.env = make_sb3_env(env_id, dict(env_options or {}), config.bins)
        self.scale = self.env.scale
        wrapper = self.env.env  # the DiscretisedActions under the goal scaling
        table = np.concatenate([p.reshape(len(p), -1) for p in wrapper.action_params], axis=1)
        self._k = np.asarray(wrapper.action_k, dtype=np.int64)
        self._x = self.spec.to_agent(table)  # [N, P]: every index's parameters in [-1, 1]
        self.models = [
            DQN(
                "MultiInputPolicy",
                self.env,
                learning_rate=config.learning_rate,
                buffer_size=config.buffer_size,
                learning_starts=100,
                batch_size=config.batch_size,
                tau=config.tau,
                gamma=config.gamma,
                train_freq=(1, "episode"),
                gradient_steps=config.gradient_steps,
                replay_buffer_class=HerReplayBuffer,
                replay_buffer_kwargs={
                    "n_sampled_goal": config.n_sampled_goal,
                    "goal_selection_strategy": "future",
                },
                target_update_interval=1,
                exploration_fraction=config.epsilon_steps / LEARN_STEPS,
                exploration_initial_eps=config.epsilon_start,
                exploration_final_eps=config.epsilon_end,
                max_grad_norm=config.max_grad_norm,
                policy_kwargs={"net_arch": list(config.hidden)},
                seed=seed,
                device="cpu",
            )
            for seed in self.seeds
        ]
        for model in self.models:  # SB3's default logger makes a folder in the temp dir per
            model.set_logger(Logger(folder=None, output_formats=[]))  # learn(); log nowhere

    # ------------------------------------------------------------------ the suite's contract
    def act(self, obs: dict[str, np.ndarray], explore: bool) -> tuple[np.ndarray, np.ndarray]:
        """Greedy actions of every member: obs [S, E, ...] -> k [S, E], x [S, E, P]."""
        index = np.stack(
            [self._predict(model, obs, s) for s, model in enumerate(self.models)]
        ).astype(np.int64)
        return self._k[index], self._x[index].astype(np.float32)

    def _predict(self, model: Any, obs: dict[str, np.ndarray], s: int) -> np.ndarray:
        scaled = {
            "observation": obs["observation"][s],
            "achieved_goal": obs["achieved_goal"][s] / self.scale,
            "desired_goal": obs["desired_goal"][s] / self.scale,
        }
        return model.predict(scaled, deterministic=True)[0]

    def member(self, s: int) -> _OneMember:
        """Member ``s`` alone, as a population of one (for evaluating one seed)."""
        return _OneMember(self, s)

    def state_dict(self) -> dict[str, Any]:
        return {"seeds": list(self.seeds), "q_nets": [m.policy.state_dict() for m in self.models]}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        if list(state["seeds"]) != self.seeds:
            raise ValueError(f"state is for seeds {state['seeds']}, this one has {self.seeds}")
        for model, weights in zip(self.models, state["q_nets"], strict=True):
            model.policy.load_state_dict(weights)

    # ------------------------------------------------------------------ its own loop
    def train_population(
        self,
        schedule: TrainingSchedule,
        evaluate: EvaluateCallback,
        on_episode: Callable[[int], None] | None = None,
    ) -> SelfTrainingResult:
        """Train every seed, one after another, with SB3's ``learn`` for ``schedule.episodes``
        episodes, calling ``evaluate(one_member, episodes_done, member)`` at the suite's
        evaluation points (after that episode's updates). Returns the training metrics
        (``return``, ``success``, ``length``, each [episodes, S]) and the wall time at the
        end of each episode (max over members)."""
        from stable_baselines3.common.callbacks import BaseCallback

        s_count = self.num_members
        metrics = {
            k: np.zeros((schedule.episodes, s_count)) for k in ("return", "success", "length")
        }
        wall = np.zeros((schedule.episodes, s_count))
        start = time.perf_counter()
        agent = self

        class Schedule(BaseCallback):
            """Counts episodes, evaluates at the suite's points (when the next rollout starts,
            i.e. after the episode's updates) and stops at the budget."""

            def __init__(self, member: int) -> None:
                super().__init__()
                self.member, self.done = member, 0

            def _on_rollout_start(self) -> None:
                if self.done and schedule.evaluates_after(self.done - 1):
                    evaluate(agent.member(self.member), self.done, self.member)

            def _on_step(self) -> bool:
                if self.done >= schedule.episodes:
                    return False
                if self.locals["dones"][0]:
                    info, e = self.locals["infos"][0], self.done
                    metrics["return"][e, self.member] = float(info["episode"]["r"])
                    metrics["length"][e, self.member] = float(info["episode"]["l"])
                    metrics["success"][e, self.member] = float(info.get("is_success", False))
                    wall[e, self.member] = time.perf_counter() - start
                    self.done = e + 1
                    if on_episode is not None and self.member == s_count - 1:
                        on_episode(e)
                return True

        torch.set_num_threads(1)
        for s, (seed, model) in enumerate(zip(self.seeds, self.models, strict=True)):
            model.set_random_seed(seed)  # this seed's numbers depend on this seed alone
            evaluate(self.member(s), 0, s)
            model.learn(total_timesteps=LEARN_STEPS, callback=Schedule(s))
        return SelfTrainingResult(metrics, wall.max(axis=1))


class _OneMember:
    """One member of an :class:`SB3HerDQN` population, as a population of one."""

    num_members = 1

    def __init__(self, agent: SB3HerDQN, s: int) -> None:
        self.agent, self.s = agent, s
        self.diverged = agent.diverged[s : s + 1]

    def act(self, obs: dict[str, np.ndarray], explore: bool) -> tuple[np.ndarray, np.ndarray]:
        index = self.agent._predict(self.agent.models[self.s], obs, 0)[None].astype(np.int64)
        return self.agent._k[index], self.agent._x[index].astype(np.float32)
