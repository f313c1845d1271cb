"""Training and evaluation on the multi-UAV PettingZoo env (``multi_uav_nav_v0``).

Independent learners with parameter sharing: member ``s`` of a population is one agent whose
single network flies every UAV of its env copy. Each UAV is one slot of the member's batch
(the ``E`` axis of DESIGN section 3: ``obs`` [S, N, ...] for N UAVs), its observation holds
its own state and the others' relative states (the env's ``observation``), so the shared
network tells the UAVs apart by what they see. Each UAV's trajectory is stored as its own
episode: HER relabels a UAV's goal with positions that UAV reached later, and a collision,
being a goal-independent crash, keeps its termination under relabelling (the env's
``compute_terminated`` with the stored ``crashed`` flag). UAVs that finish early (goal or
crash) are masked: they act no more and their slots wait until every UAV is done.

Per member and episode: individual success (fraction of UAVs that reached their goal), team
success (all of them did), collision rate (fraction of UAVs that hit another UAV), mean
return per UAV.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from algorithms.base import GoalFunctions, HybridActionSpec
from algorithms.replay import EpisodeBatch
from benchmark.evaluate import EVAL_SEED
from benchmark.loop import LoopConfig, empty_batch, episode_seed
from envs.multi_uav_nav_v0 import MultiUAVNavEnv, parallel_env

ENV_ID = "multi_uav_nav_v0"
TRAIN_COLUMNS = (
    "member",
    "seed",
    "episode",
    "return",
    "success",
    "team_success",
    "collision_rate",
    "length",
)
EVAL_COLUMNS = (
    "member",
    "seed",
    "episode",
    "success_rate",
    "team_success_rate",
    "collision_rate",
    "mean_return",
    "mean_steps",
    "diverged",
)


@dataclass
class JointEpisodes:
    """One joint episode per (member, copy): per-UAV outcomes, each [S, C, N]."""

    batch: EpisodeBatch
    """Per UAV as its own episode, [S, C * N, ...] (copy-major)."""
    success: np.ndarray
    collided: np.ndarray
    returns: np.ndarray
    length: np.ndarray


class JointRunner:
    """``S * C`` copies of the env; plays one joint episode in each with a population."""

    def __init__(self, num_members: int, copies: int, env_options: dict[str, Any]) -> None:
        self.s, self.c = num_members, copies
        self.envs: list[MultiUAVNavEnv] = [
            parallel_env(**env_options) for _ in range(num_members * copies)
        ]
        env = self.envs[0]
        self.names = list(env.possible_agents)
        self.slot = {name: j for j, name in enumerate(self.names)}
        self.n = len(self.names)
        self.horizon = int(env.max_cycles)
        space = env.observation_space(self.names[0])
        self.d = space["observation"].shape[0]
        self.g = space["desired_goal"].shape[0]
        self.actions = HybridActionSpec(env.action_space(self.names[0]))

    def play(self, agent: Any, seeds: list[int], explore: bool) -> JointEpisodes:
        """One episode in every copy (copy ``i`` reset with ``seeds[i]``)."""
        s, c, n, d, g, p = self.s, self.c, self.n, self.d, self.g, self.actions.num_params
        e = c * n
        obs = np.zeros((s * c, n, d), dtype=np.float32)
        achieved = np.zeros((s * c, n, g), dtype=np.float32)
        desired = np.zeros((s * c, n, g), dtype=np.float32)
        for i, (env, seed) in enumerate(zip(self.envs, seeds, strict=True)):
            o, _ = env.reset(seed=int(seed))
            for j, name in enumerate(self.names):
                obs[i, j] = o[name]["observation"]
                achieved[i, j] = o[name]["achieved_goal"]
                desired[i, j] = o[name]["desired_goal"]
        batch = empty_batch(s, e, self.horizon, d, g, p)
        batch.observation[:, :, 0] = obs.reshape(s, e, d)
        batch.achieved_goal[:, :, 0] = achieved.reshape(s, e, g)
        batch.desired_goal[:] = desired.reshape(s, e, g)
        live = np.ones((s * c, n), dtype=bool)
        success = np.zeros((s * c, n), dtype=bool)
        collided = np.zeros((s * c, n), dtype=bool)
        returns = np.zeros((s * c, n))
        length = np.full((s * c, n), self.horizon, dtype=np.int64)
        for t in range(self.horizon):
            k, x = agent.act(
                {
                    "observation": obs.reshape(s, e, d),
                    "achieved_goal": achieved.reshape(s, e, g),
                    "desired_goal": desired.reshape(s, e, g),
                },
                explore,
            )
            k_env, params = self.actions.to_env(k.reshape(-1), x.reshape(-1, p))
            reward = np.zeros((s * c, n), dtype=np.float32)
            terminated = np.zeros((s * c, n), dtype=bool)
            crashed = np.zeros((s * c, n), dtype=bool)
            ended = np.zeros((s * c, n), dtype=bool)
            for i, env in enumerate(self.envs):
                if not env.agents:
                    continue
                acts = {}
                for name in env.agents:
                    flat = i * n + self.slot[name]
                    acts[name] = (int(k_env[flat]), tuple(q[flat] for q in params))
                o, r, term, trunc, info = env.step(acts)
                for name, value in o.items():
                    j = self.slot[name]
                    obs[i, j] = value["observation"]
                    achieved[i, j] = value["achieved_goal"]
                    reward[i, j] = r[name]
                    terminated[i, j] = term[name]
                    crashed[i, j] = info[name]["crashed"]
                    collided[i, j] |= info[name]["collided"]
                    success[i, j] |= info[name]["is_success"]
                    ended[i, j] = term[name] or trunc[name]
            sel = np.nonzero(live.reshape(s, e))
            batch.k[:, :, t][sel] = k[sel]
            batch.x[:, :, t][sel] = x[sel]
            batch.reward[:, :, t][sel] = reward.reshape(s, e)[sel]
            batch.terminated[:, :, t][sel] = terminated.reshape(s, e)[sel]
            batch.crashed[:, :, t][sel] = crashed.reshape(s, e)[sel]
            batch.observation[:, :, t + 1][sel] = obs.reshape(s, e, d)[sel]
            batch.achieved_goal[:, :, t + 1][sel] = achieved.reshape(s, e, g)[sel]
            returns[live] += reward[live]
            length[ended & live] = t + 1
            live &= ~ended
            if not live.any():
                break
        batch.length[:] = length.reshape(s, e)
        shape = (s, c, n)
        return JointEpisodes(
            batch,
            success.reshape(shape),
            collided.reshape(shape),
            returns.reshape(shape),
            length.reshape(shape),
        )

    def goal_functions(self) -> GoalFunctions:
        env = self.envs[0]
        return GoalFunctions(env.compute_reward, env.compute_terminated)

    def spaces(self) -> tuple[Any, Any]:
        env = self.envs[0]
        return env.observation_space(self.names[0]), env.action_space(self.names[0])


def episode_metrics(ep: JointEpisodes) -> dict[str, np.ndarray]:
    """Per member (means over its copies): individual and team success, collision rate,
    mean return per UAV, mean episode length per UAV."""
    return {
        "return": ep.returns.mean(axis=(1, 2)),
        "success": ep.success.mean(axis=(1, 2)),
        "team_success": ep.success.all(axis=2).mean(axis=1),
        "collision_rate": ep.collided.mean(axis=(1, 2)),
        "length": ep.length.mean(axis=(1, 2)),
    }


@dataclass
class MultiAgentResult:
    train: dict[str, np.ndarray]
    evaluation: dict[str, np.ndarray]
    agent: Any
    diverged: np.ndarray
    wall_s: float


def train_multi_agent(
    algo_cls: type,
    algo_config: Any,
    seeds: list[int],
    loop: LoopConfig,
    on_episode: Callable[[int], None] | None = None,
) -> MultiAgentResult:
    """Train a population on ``multi_uav_nav_v0`` (options in ``loop.env_options``);
    ``loop.eval_goals`` is the number of fixed joint evaluation episodes."""
    start = time.perf_counter()
    s = len(seeds)
    runner = JointRunner(s, loop.envs_per_member, loop.env_options)
    evaluator = JointRunner(s, loop.eval_goals, loop.env_options)
    obs_space, act_space = runner.spaces()
    agent = algo_cls(obs_space, act_space, algo_config, seeds, goal_fns=runner.goal_functions())
    members = np.arange(s)
    seed_arr = np.asarray(seeds, dtype=np.int64)
    eval_seeds = [EVAL_SEED + j for _ in range(s) for j in range(loop.eval_goals)]
    train_rows: dict[str, list[np.ndarray]] = {c: [] for c in TRAIN_COLUMNS}
    eval_rows: dict[str, list[np.ndarray]] = {c: [] for c in EVAL_COLUMNS}

    def evaluate(trained: int) -> None:
        ep = evaluator.play(agent, eval_seeds, explore=False)
        m = episode_metrics(ep)
        steps = np.where(ep.success, ep.length, 0).sum(axis=(1, 2))
        count = ep.success.sum(axis=(1, 2))
        with np.errstate(invalid="ignore", divide="ignore"):
            mean_steps = np.where(count > 0, steps / count, np.nan)
        row = {
            "member": members,
            "seed": seed_arr,
            "episode": np.full(s, trained),
            "success_rate": m["success"],
            "team_success_rate": m["team_success"],
            "collision_rate": m["collision_rate"],
            "mean_return": m["return"],
            "mean_steps": mean_steps,
            "diverged": np.asarray(getattr(agent, "diverged", np.zeros(s, dtype=bool))),
        }
        for key, value in row.items():
            eval_rows[key].append(np.asarray(value))

    evaluate(0)
    for episode in range(loop.episodes):
        ep_seeds = [episode_seed(seed, episode, c) for seed in seeds for c in range(runner.c)]
        ep = runner.play(agent, ep_seeds, explore=True)
        agent.store_episode(ep.batch)
        agent.update(loop.updates_per_episode)
        m = episode_metrics(ep)
        row = {"member": members, "seed": seed_arr, "episode": np.full(s, episode), **m}
        for key in TRAIN_COLUMNS:
            train_rows[key].append(np.asarray(row[key]))
        if (episode + 1) % loop.eval_every == 0 or episode + 1 == loop.episodes:
            evaluate(episode + 1)
        if on_episode is not None:
            on_episode(episode)
    return MultiAgentResult(
        train={c: np.concatenate(v) for c, v in train_rows.items()},
        evaluation={c: np.concatenate(v) for c, v in eval_rows.items()},
        agent=agent,
        diverged=np.asarray(getattr(agent, "diverged", np.zeros(s, dtype=bool))).copy(),
        wall_s=time.perf_counter() - start,
    )
