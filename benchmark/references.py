"""The reference policies every learned score is read against: the scripted controller
(:class:`envs.scripted.ScriptedController`, privileged, the ceiling) and the uniform random
policy (the floor), played through the one stepping loop (:func:`benchmark.episodes.play`).

- :func:`first_episodes`: one episode on each of ``episodes`` goals (env seeds ``seed ..
  seed + episodes - 1``) with the scripted controller or random actions; the table of
  docs/envs.md (``python -m benchmark references``).
- :func:`write_references`: ``<results>/reference/references.csv``, the scripted controller
  and the random algorithm (10 seeds) on the evaluation goals every algorithm is evaluated
  on, the 0 and 1 of normalised scores (read by ``paper_figures``).
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import envs
from algorithms import seeding
from algorithms.random_agent import RandomAgent, RandomConfig
from benchmark.batched import Obs, SingleAgentEnvs
from benchmark.episodes import Action, Episodes, play
from benchmark.evaluate import Evaluator
from benchmark.store import atomic_write
from envs.scripted import ScriptedController, random_actions

REFERENCE_SEEDS = tuple(range(10))
"""Seeds of the random algorithm whose mean is the random reference of references.csv."""
POLICIES = ("scripted", "random")


class ScriptedPolicy:
    """The scripted controller of a single-agent batched env, as a loop policy."""

    def __init__(self, env: SingleAgentEnvs) -> None:
        self.controller = ScriptedController(env.task)

    def __call__(self, obs: Obs, live: np.ndarray) -> Action:
        return Action(self.controller.act(live))


class RandomActions:
    """Uniform random hybrid actions in the env's units, from one generator."""

    def __init__(self, env: SingleAgentEnvs, rng: np.random.Generator) -> None:
        self.rng, self.num, self.bounds = rng, env.copies, env.task.dyn.parameter_bounds

    def __call__(self, obs: Obs, live: np.ndarray) -> Action:
        return Action(random_actions(self.rng, self.num, self.bounds))


@dataclass(frozen=True)
class RolloutResult:
    """Outcome of the first episode of every copy."""

    env_id: str
    policy: str
    episodes: int
    success_rate: float
    crash_rate: float
    mean_steps_to_goal: float
    """Mean episode length over the successful episodes (NaN if none)."""


def _mean_steps(ep: Episodes) -> float:
    return float(ep.length[ep.success].mean()) if ep.success.any() else float("nan")


def first_episodes(env_id: str, policy: str, episodes: int, seed: int = 0) -> RolloutResult:
    """One episode per copy of ``env_id`` (goals of env seeds ``seed .. seed + episodes -
    1``) with ``policy`` ``"scripted"`` or ``"random"`` (uniform random actions from
    ``default_rng(seed)``): success, crash and steps to goal."""
    if policy not in POLICIES:
        raise ValueError(f"policy={policy!r} is not allowed; choose one of {POLICIES}")
    env = SingleAgentEnvs(env_id, episodes, {})
    if policy == "scripted":
        chosen = ScriptedPolicy(env)
    else:
        chosen = RandomActions(env, np.random.default_rng(seed))
    ep = play(env, chosen, range(seed, seed + episodes))
    env.close()
    return RolloutResult(
        env_id,
        policy,
        episodes,
        float(ep.success.mean()),
        float(ep.flags["crashed"].mean()),
        _mean_steps(ep),
    )


def scripted_on_eval_goals(env_id: str, goals: int, seed: int = seeding.EVAL_SEED) -> dict:
    """The scripted controller on the evaluation goals ``seed + j`` (as the Evaluator)."""
    env = SingleAgentEnvs(env_id, goals, {})
    ep = play(env, ScriptedPolicy(env), seeding.eval_seeds(1, goals, seed))
    env.close()
    return {
        "success_rate": float(ep.success.mean()),
        "mean_steps": _mean_steps(ep),
        "mean_return": float(ep.returns.mean()),
    }


def random_on_eval_goals(env_id: str, goals: int, seed: int = seeding.EVAL_SEED) -> dict:
    """The random algorithm on the same goals, averaged over ``REFERENCE_SEEDS``."""
    env = SingleAgentEnvs(env_id, 1, {})
    obs_space, act_space = env.spaces()
    env.close()
    agent = RandomAgent(obs_space, act_space, RandomConfig(), REFERENCE_SEEDS)
    evaluator = Evaluator(env_id, len(REFERENCE_SEEDS), goals, seed)
    m = evaluator(agent)
    evaluator.close()
    steps = m["mean_steps"]
    return {
        "success_rate": float(m["success"].mean()),
        "mean_steps": float(np.nanmean(steps)) if np.isfinite(steps).any() else float("nan"),
        "mean_return": float(m["return"].mean()),
    }


def write_references(root: Path, goals: int = 100) -> Path:
    """``<root>/reference/references.csv``: both references on every env's evaluation goals."""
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


def reference_table(episodes: int, seed: int) -> str:
    """The Markdown table of docs/envs.md: both policies' first episodes on every env."""
    lines = [
        "| env | policy | episodes | success | crash | mean steps to goal |",
        "| --- | --- | ---: | ---: | ---: | ---: |",
    ]
    for env_id in envs.ENV_IDS:
        for policy in POLICIES:
            r = first_episodes(env_id, policy, episodes, seed)
            lines.append(
                f"| `{env_id}` | {policy} | {r.episodes} | {r.success_rate:.3f} | "
                f"{r.crash_rate:.3f} | {r.mean_steps_to_goal:.1f} |"
            )
    return "\n".join(lines)
