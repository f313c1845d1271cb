"""Files the figures need that training does not write: greedy trajectories of trained
policies and the reference policies' scores. ``paper_figures`` reads results only, so these
are produced here (``python -m benchmark rollouts``) into the results root:

- ``reference/references.csv``: per env, the scripted controller's and the random policy's
  success rate, mean steps to goal and mean return on the evaluation goals that every
  algorithm is evaluated on (``benchmark.evaluate``); the 0 and 1 of normalised scores.
- ``trajectories/fig5.json``: one greedy episode of fig3's HER-PDQN (seed 0 of its first
  job), started at the centre facing up (the env's start) with the goal in the top-right
  corner, as the paper's Fig. 5.
- ``trajectories/<env>_<label>.json``: one greedy episode of each run of the ``obstacles``
  experiment that has a policy, on the env's first evaluation goal.

The env has no "goal" reset option (the goal is part of its seeded draw), so for Fig. 5 the
goal is written into the task state after ``reset`` and the observation recomputed.
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import envs
from algorithms.base import HybridActionSpec
from algorithms.random_agent import RandomAgent, RandomConfig
from benchmark.evaluate import EVAL_SEED, Evaluator
from benchmark.jobs import load_policy, slug
from benchmark.store import atomic_write
from envs.dynamics import TURN
from envs.scripted import ScriptedController

FIG5_GOAL = (80.0, 80.0)
"""Fig. 5's goal: the top-right corner of the 200 m field (target area still inside)."""
REFERENCE_SEEDS = tuple(range(10))
PARAM_UNITS = ("rad/s^2", "m/s^2")


def scripted_on_eval_goals(env_id: str, goals: int, seed: int = EVAL_SEED) -> dict[str, float]:
    """The scripted controller on the evaluation goals ``seed + j`` (as the Evaluator)."""
    vec = gym.make_vec(env_id, num_envs=goals, vectorization_mode="vector_entry_point")
    vec.reset(seed=[seed + j for j in range(goals)])
    controller = ScriptedController(vec.unwrapped.task)
    done = np.zeros(goals, dtype=bool)
    success = np.zeros(goals, dtype=bool)
    ret = np.zeros(goals)
    length = np.zeros(goals, dtype=np.int64)
    step = 0
    while not done.all():
        _, reward, terminated, truncated, info = vec.step(controller.act(~done))
        step += 1
        ret[~done] += reward[~done]
        ended = (terminated | truncated) & ~done
        success |= ended & info["is_success"]
        length[ended] = step
        done |= ended
    vec.close()
    return {
        "success_rate": float(success.mean()),
        "mean_steps": float(length[success].mean()) if success.any() else float("nan"),
        "mean_return": float(ret.mean()),
    }


def random_on_eval_goals(env_id: str, goals: int, seed: int = EVAL_SEED) -> dict[str, float]:
    """The random policy on the same goals, averaged over ``REFERENCE_SEEDS``."""
    env = gym.make(env_id)
    agent = RandomAgent(env.observation_space, env.action_space, RandomConfig(), REFERENCE_SEEDS)
    env.close()
    evaluator = Evaluator(env_id, len(REFERENCE_SEEDS), goals, seed)
    result = evaluator(agent)
    evaluator.close()
    return {
        "success_rate": float(result.success_rate.mean()),
        "mean_steps": float(np.nanmean(result.mean_steps))
        if np.isfinite(result.mean_steps).any()
        else float("nan"),
        "mean_return": float(result.mean_return.mean()),
    }


def write_references(root: Path, goals: int = 100) -> Path:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(["env", "policy", "success_rate", "mean_steps", "mean_return", "episodes"])
    for env_id in envs.ENV_IDS:
        for policy, fn in (("scripted", scripted_on_eval_goals), ("random", random_on_eval_goals)):
            r = fn(env_id, goals)
            writer.writerow(
                [env_id, policy]
                + [repr(round(r[k], 6)) for k in ("success_rate", "mean_steps", "mean_return")]
                + [goals]
            )
    path = root / "reference" / "references.csv"
    atomic_write(path, out.getvalue().encode())
    return path


def greedy_trajectory(
    policy_path: Path, member: int = 0, goal: tuple[float, float] | None = None
) -> dict[str, Any]:
    """One greedy episode of member ``member`` of a saved population, on the first
    evaluation goal of its env (or on ``goal``), as the JSON the figures read."""
    agent, config = load_policy(policy_path)
    env = gym.make(config["env"], **config["env_options"])
    actions = HybridActionSpec(env.action_space)
    obs, _ = env.reset(seed=EVAL_SEED)
    task = env.unwrapped.task
    if goal is not None:
        task.goal[0] = np.asarray(goal, dtype=np.float64)
        obs = {key: value[0] for key, value in task.observe().items()}
    circles, rects = task.layout(0)
    steps: list[dict[str, Any]] = []
    s = agent.num_members
    success = False
    for t in range(int(env.spec.max_episode_steps)):
        batch = {k: np.broadcast_to(v, (s, 1, *v.shape)).copy() for k, v in obs.items()}
        k_all, x_all = agent.act(batch, False)
        k, params = actions.to_env(k_all[member], x_all[member])
        kk = int(k[0])
        steps.append(_state(task, t) | _action(kk, float(params[kk][0].ravel()[0])))
        obs, _, terminated, truncated, info = env.step((kk, tuple(p[0] for p in params)))
        if terminated or truncated:
            success = bool(info["is_success"])
            break
    steps.append(_state(task, len(steps)) | {"k": None, "action": None, "param": None})
    env.close()
    return {
        "name": "",
        "env": config["env"],
        "experiment": config["experiment"],
        "label": config["label"],
        "seed": int(config["seeds"][member]),
        "field_half_size": float(task.cfg.field_half_size),
        "goal_radius": float(task.cfg.goal_radius),
        "start": [float(v) for v in steps[0]["xy"]],
        "goal": [float(v) for v in task.goal[0]],
        "obstacles": {
            "circles": np.asarray(circles, dtype=float).reshape(-1, 3).tolist(),
            "rects": np.asarray(rects, dtype=float).reshape(-1, 4).tolist(),
        },
        "success": success,
        "length": len(steps) - 1,
        "steps": [{k: v for k, v in st.items() if k != "xy"} for st in steps],
    }


def _state(task: Any, t: int, j: int = 0) -> dict[str, Any]:
    """UAV ``j``'s state at step ``t`` (``xy`` is dropped before writing)."""
    x, y = (float(v) for v in task.pos[j])
    return {
        "t": t,
        "x": x,
        "y": y,
        "xy": (x, y),
        "heading": float(task.heading[j]),
        "speed": float(task.speed[j]),
    }


def _action(k: int, param: float) -> dict[str, Any]:
    return {
        "k": k,
        "action": "turn" if k == TURN else "forward",
        "param": param,
        "param_unit": PARAM_UNITS[k],
    }


def _first_policy(root: Path, experiment: str, env_id: str, label: str) -> Path | None:
    folder = root / "runs" / experiment / slug(env_id) / slug(label)
    for done in sorted(folder.glob("*/DONE")):
        config = json.loads((done.parent / "config.json").read_text())
        if config["seeds"][0] == min(config["seeds"]) and (done.parent / "policy.pt").exists():
            return done.parent / "policy.pt"
    return None


def write_trajectories(root: Path) -> list[Path]:
    written = []
    fig5 = _first_policy(root, "fig3", "PAMDP/UAVNav-v0", "HER-PDQN") or _first_policy(
        root, "quick", "PAMDP/UAVNav-v0", "fig3/HER-PDQN"
    )
    if fig5 is not None:
        traj = greedy_trajectory(fig5, 0, FIG5_GOAL)
        written.append(_write_json(root, "fig5", traj))
    obstacles = root / "runs" / "obstacles"
    if not obstacles.exists():  # the quick experiment's obstacle runs
        obstacles = root / "runs" / "quick"
    for folder in sorted(obstacles.glob("*/*")):
        config_files = sorted(folder.glob("*/config.json"))
        if not config_files:
            continue
        config = json.loads(config_files[0].read_text())
        if config["algo"] == "random" or config["env"] == "PAMDP/UAVNav-v0":
            continue
        if obstacles.name == "quick" and not config["label"].startswith("obstacles/"):
            continue
        policy = _first_policy(root, obstacles.name, config["env"], config["label"])
        if policy is None:
            continue
        traj = greedy_trajectory(policy, 0)
        written.append(_write_json(root, f"{slug(config['env'])}_{slug(config['label'])}", traj))
    return written


def joint_trajectory(policy_path: Path, member: int = 0) -> dict[str, Any]:
    """One greedy joint episode of a multi-UAV population's member on the first evaluation
    episode: per UAV its goal, outcome and states (``steps`` as in ``greedy_trajectory``)."""
    from envs.multi_uav_nav_v0 import parallel_env

    agent, config = load_policy(policy_path)
    env = parallel_env(**config["env_options"])
    names = list(env.possible_agents)
    actions = HybridActionSpec(env.action_space(names[0]))
    obs, _ = env.reset(seed=EVAL_SEED)
    task = env.unwrapped._task
    uavs = [
        {"agent": a, "goal": [float(v) for v in task.goal[j]], "success": False, "collided": False}
        for j, a in enumerate(names)
    ]
    steps: list[list[dict[str, Any]]] = [[] for _ in names]
    last = {a: obs[a] for a in names}
    s = agent.num_members
    for t in range(int(env.max_cycles)):
        batch = {
            key: np.broadcast_to(
                np.stack([last[a][key] for a in names]), (s, len(names), *last[names[0]][key].shape)
            ).copy()
            for key in ("observation", "achieved_goal", "desired_goal")
        }
        k_all, x_all = agent.act(batch, False)
        k, params = actions.to_env(k_all[member], x_all[member])
        acts = {}
        for j, a in enumerate(names):
            if a not in env.agents:
                continue
            kk = int(k[j])
            steps[j].append(_state(task, t, j) | _action(kk, float(params[kk][j].ravel()[0])))
            acts[a] = (kk, tuple(p[j] for p in params))
        flying = list(acts)
        obs, _, term, trunc, info = env.step(acts)
        for a in flying:
            j = names.index(a)
            last[a] = obs[a]
            uavs[j]["success"] |= bool(info[a]["is_success"])
            uavs[j]["collided"] |= bool(info[a]["collided"])
            if term[a] or trunc[a]:
                steps[j].append(_state(task, t + 1, j) | {"k": None, "action": None, "param": None})
        if not env.agents:
            break
    for j, uav in enumerate(uavs):
        uav["steps"] = [{k: v for k, v in st.items() if k != "xy"} for st in steps[j]]
        uav["length"] = len(steps[j]) - 1
    return {
        "name": "",
        "env": config["env"],
        "experiment": config["experiment"],
        "label": config["label"],
        "seed": int(config["seeds"][member]),
        "n_agents": len(names),
        "field_half_size": float(env.config.field_half_size),
        "goal_radius": float(env.config.goal_radius),
        "collision_distance": float(env.config.collision_distance),
        "team_success": all(u["success"] for u in uavs),
        "uavs": uavs,
    }


def write_joint_trajectories(root: Path) -> list[Path]:
    """``trajectories/multi_<label>.json`` for every learning run of ``multi_agent``."""
    written = []
    source = root / "runs" / "multi_agent"
    if not source.exists():  # the quick experiment's multi-UAV runs
        source = root / "runs" / "quick"
    for folder in sorted(source.glob("multi_uav_nav_v0/*")):
        configs = sorted(folder.glob("*/config.json"))
        if not configs:
            continue
        config = json.loads(configs[0].read_text())
        if config["algo"] == "random":
            continue
        policy = _first_policy(root, source.name, config["env"], config["label"])
        if policy is not None:
            traj = joint_trajectory(policy, 0)
            written.append(_write_json(root, f"multi_{slug(config['label'])}", traj))
    return written


def _write_json(root: Path, name: str, traj: dict[str, Any]) -> Path:
    traj["name"] = name
    path = root / "trajectories" / f"{name}.json"
    atomic_write(path, (json.dumps(traj, indent=1) + "\n").encode())
    return path
