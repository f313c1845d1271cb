"""Write a synthetic results store with known values (for the tests of figures and tables).

The layout is the one ``benchmark`` writes (docs/results.md): ``runs/<experiment>/<env>/
<label>/<hash>/{config.json, manifest.json, train.csv, eval.csv, timing.csv, DONE}``,
``reference/references.csv`` and ``trajectories/<name>.json``. Nothing here is used by the
figure or table commands: they only ever read what a results root holds.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

Curve = Callable[[int, int], float]
"""``f(seed, episode) -> value``."""


def slug(text: str) -> str:
    """A label as a folder name: letters, digits and ``_.=+-`` kept, the rest ``_``."""
    return re.sub(r"[^A-Za-z0-9_.=+\-]", "_", text)


def env_slug(env: str) -> str:
    return env.split("/", 1)[1] if env.startswith("PAMDP/") else env


def eval_episodes(episodes: int, eval_every: int) -> list[int]:
    """0, eval_every, 2 eval_every, ... and the last episode."""
    points = list(range(0, episodes + 1, eval_every))
    if points[-1] != episodes:
        points.append(episodes)
    return points


def _num(x: float) -> str:
    return "nan" if isinstance(x, float) and math.isnan(x) else repr(float(x))


def write_job(
    root: Path,
    experiment: str,
    env: str,
    label: str,
    seeds: Sequence[int],
    *,
    success: Curve,
    returns: Curve | None = None,
    steps: Curve | None = None,
    episodes: int = 20,
    eval_every: int = 10,
    algo: str = "pdqn",
    her: tuple[str, int] | None = ("future", 4),
    diverged: Iterable[int] = (),
    wall_s: float = 10.0,
    started: str = "2026-01-01T00:00:00+00:00",
    ended: str = "2026-01-01T00:10:00+00:00",
    done: bool = True,
    extra_manifest: dict[str, Any] | None = None,
) -> Path:
    """Write one finished job; returns its folder. ``success(seed, episode)`` is the eval
    success rate after ``episode`` training episodes, ``returns(seed, episode)`` the training
    return of episode ``episode`` (default -100), ``steps(seed, episode)`` the eval mean steps
    (default nan). Seeds in ``diverged`` are flagged from their last evaluation on."""
    returns = returns or (lambda s, e: -100.0)
    steps = steps or (lambda s, e: float("nan"))
    diverged = set(diverged)
    seeds = [int(s) for s in seeds]
    config = {
        "format": 1,
        "experiment": experiment,
        "label": label,
        "env": env,
        "env_options": {},
        "algo": algo,
        "algo_config": {"her": {"strategy": her[0], "m": her[1]}} if her else {},
        "loop": {"episodes": episodes, "eval_every": eval_every},
        "seeds": seeds,
    }
    job = hashlib.sha256(json.dumps(config, sort_keys=True).encode()).hexdigest()[:16]
    folder = root / "runs" / experiment / env_slug(env) / slug(label) / job
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "config.json").write_text(json.dumps(config, indent=2) + "\n")
    train = ["member,seed,episode,return,success,length"]
    for member, seed in enumerate(seeds):
        for ep in range(episodes):
            r = float(returns(seed, ep))
            train.append(f"{member},{seed},{ep},{_num(r)},{float(r > -100.0)},{_num(-r)}")
    (folder / "train.csv").write_text("\n".join(train) + "\n")
    points = eval_episodes(episodes, eval_every)
    rows = ["member,seed,episode,success_rate,mean_return,mean_steps,diverged"]
    for member, seed in enumerate(seeds):
        for ep in points:
            flag = int(seed in diverged and ep == points[-1])
            sr = float(success(seed, ep))
            rows.append(
                f"{member},{seed},{ep},{_num(sr)},{_num(-100.0 * (1 - sr))},"
                f"{_num(float(steps(seed, ep)))},{flag}"
            )
    (folder / "eval.csv").write_text("\n".join(rows) + "\n")
    timing = ["episode,wall_s"] + [f"{ep},{wall_s * (ep + 1) / episodes}" for ep in range(episodes)]
    (folder / "timing.csv").write_text("\n".join(timing) + "\n")
    manifest = {
        "job": job,
        "experiment": experiment,
        "label": label,
        "env": env,
        "seeds": seeds,
        "diverged": [s in diverged for s in seeds],
        "started": started,
        "ended": ended,
        "wall_s": wall_s,
        "host": "testhost",
        "torch_threads": 1,
        "cpu_count": 2,
        "packages": {"python": "3.11.7", "numpy": "2.4.6", "torch": "2.13.0+cpu"},
        "git": {"commit": "0123456789abcdef0123456789abcdef01234567", "dirty": False},
        **(extra_manifest or {}),
    }
    (folder / "manifest.json").write_text(json.dumps(manifest, indent=2) + "\n")
    if done:
        (folder / "DONE").write_text("")
    return folder


def write_references(root: Path, rows: Iterable[tuple[str, str, float, float]]) -> Path:
    """``reference/references.csv`` from ``(env, policy, success_rate, mean_steps)`` rows."""
    path = root / "reference" / "references.csv"
    path.parent.mkdir(parents=True, exist_ok=True)
    lines = ["env,policy,success_rate,mean_steps,mean_return,episodes"]
    for env, policy, sr, ms in rows:
        lines.append(f"{env},{policy},{sr!r},{ms!r},{-ms!r},100")
    path.write_text("\n".join(lines) + "\n")
    return path


def make_trajectory(
    actions: Sequence[tuple[str, float]],
    *,
    name: str = "fig5",
    env: str = "PAMDP/UAVNav-v0",
    success: bool = True,
    goal: tuple[float, float] = (80.0, 80.0),
    heading: float = math.pi / 2,
    obstacles: dict[str, list[list[float]]] | None = None,
    experiment: str = "fig3",
    label: str = "HER-PDQN",
) -> dict[str, Any]:
    """A trajectory document for ``actions`` (``("turn", rad/s^2)`` / ``("forward", m/s^2)``)
    with the v0 kinematics: a turn adds its parameter to the turn rate (bounded by pi/2) and
    the heading integrates it; forward changes the speed (bounded by [0, 3]) and resets the
    turn rate; both then move by ``speed`` along the heading (dt = 1 s)."""
    x, y, speed, rate = 0.0, 0.0, 0.0, 0.0
    steps: list[dict[str, Any]] = []
    for t, (action, param) in enumerate(actions):
        turn = action == "turn"
        steps.append(
            {
                "t": t,
                "x": x,
                "y": y,
                "heading": heading,
                "speed": speed,
                "k": 0 if turn else 1,
                "action": action,
                "param": float(param),
                "param_unit": "rad/s^2" if turn else "m/s^2",
            }
        )
        if turn:
            rate = max(-math.pi / 2, min(math.pi / 2, rate + param))
            heading = math.remainder(heading + rate, 2 * math.pi)
        else:
            rate = 0.0
            speed = max(0.0, min(3.0, speed + param))
        x, y = x + speed * math.cos(heading), y + speed * math.sin(heading)
    steps.append(
        {
            "t": len(actions),
            "x": x,
            "y": y,
            "heading": heading,
            "speed": speed,
            "k": None,
            "action": None,
            "param": None,
            "param_unit": None,
        }
    )
    return {
        "name": name,
        "env": env,
        "experiment": experiment,
        "label": label,
        "seed": 0,
        "field_half_size": 100.0,
        "goal_radius": 10.0,
        "start": [0.0, 0.0],
        "goal": list(goal),
        "obstacles": obstacles or {"circles": [], "rects": []},
        "success": success,
        "length": len(actions),
        "steps": steps,
    }


def write_trajectory(root: Path, doc: dict[str, Any]) -> Path:
    path = root / "trajectories" / f"{doc['name']}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(doc, indent=1) + "\n")
    return path


def paper_like_store(root: Path, seeds: Sequence[int] = (0, 1, 2)) -> Path:
    """A small store with fig3 (HER-PDQN, P-DQN, P-DQN 1000), fig4 (m = 2, 4, 8, 32), an
    obstacles experiment on two envs, references and trajectories; values are simple
    closed forms of seed and episode so tests can compute the expected numbers by hand.

    - fig3 HER-PDQN: success min(1, episode / 20) - 0.05 * seed, floored at 0 (final at 20
      episodes: 1.0, 0.95, 0.90); return -100 + 4 * episode (capped at -10);
      mean steps 30 + seed.
    - fig3 P-DQN: success 0.01 * seed; return -100. P-DQN 1000: 100 episodes, success 0.02.
    - fig4 m=M: final success 0.5 for m=2, 0.9 + 0.01 * log2(M) otherwise (constant in the
      episode after episode 0, which is 0).
    - obstacles: HER-PDQN 0.8, P-DQN 0.1, Random 0.0 on two obstacle envs.
    """
    env = "PAMDP/UAVNav-v0"
    her_success = lambda s, e: max(0.0, min(1.0, e / 20) - 0.05 * s)  # noqa: E731
    write_job(
        root,
        "fig3",
        env,
        "HER-PDQN",
        seeds,
        success=her_success,
        returns=lambda s, e: min(-10.0, -100.0 + 4.0 * e),
        steps=lambda s, e: 30.0 + s,
        wall_s=30.0,
    )
    write_job(root, "fig3", env, "P-DQN", seeds, success=lambda s, e: 0.01 * s, her=None)
    write_job(
        root,
        "fig3",
        env,
        "P-DQN 1000",
        seeds,
        success=lambda s, e: 0.02,
        her=None,
        episodes=100,
        eval_every=20,
    )
    for m in (2, 4, 8, 32):
        final = 0.5 if m == 2 else 0.9 + 0.01 * math.log2(m)
        write_job(
            root,
            "fig4",
            env,
            f"HER-PDQN m={m}",
            seeds,
            her=("future", m),
            success=lambda s, e, f=final: 0.0 if e == 0 else f,
        )
    for obs_env in ("PAMDP/UAVNavObstacles-v0", "PAMDP/UAVNavWall-v0"):
        for label, value, her in (
            ("HER-PDQN", 0.8, ("future", 4)),
            ("P-DQN", 0.1, None),
            ("Random", 0.0, None),
        ):
            write_job(
                root,
                "obstacles",
                obs_env,
                label,
                seeds,
                her=her,
                success=lambda s, e, v=value: v if e else 0.0,
                algo="random" if label == "Random" else "pdqn",
            )
    write_references(
        root,
        [
            (env, "scripted", 1.0, 25.0),
            (env, "random", 0.0, 50.0),
            ("PAMDP/UAVNavObstacles-v0", "scripted", 1.0, 28.0),
            ("PAMDP/UAVNavObstacles-v0", "random", 0.0, 40.0),
            ("PAMDP/UAVNavWall-v0", "scripted", 1.0, 46.0),
            ("PAMDP/UAVNavWall-v0", "random", 0.0, 59.0),
        ],
    )
    write_trajectory(root, make_trajectory([("turn", -0.785)] + [("forward", 1.0)] * 40))
    write_trajectory(
        root,
        make_trajectory(
            [("forward", 1.0)] * 5 + [("turn", 0.5)] + [("forward", 1.0)] * 20,
            name="UAVNavObstacles-v0_HER-PDQN",
            env="PAMDP/UAVNavObstacles-v0",
            experiment="obstacles",
            obstacles={"circles": [[30.0, 40.0, 8.0]], "rects": [[-50.0, 20.0, -30.0, 60.0]]},
            success=False,
        ),
    )
    return root
