"""Load a results root (``results/`` by default) into tidy pandas frames.

Only files are read (data flow: docs/architecture.md section 1):
``runs/<experiment>/<env>/<label>/<hash>/`` folders with ``DONE`` (config.json,
manifest.json, train.csv, eval.csv), ``reference/references.csv`` and
``trajectories/*.json``. No env, algorithm or benchmark code is imported. Settings (HER's m,
the number of UAVs, ...) come from config.json, never from run labels. The runs of one
experiment are selected from the loaded :class:`Results` by :mod:`paper_figures.views`.

A run is ``(experiment, env, label)``; its seeds may be spread over several job folders
(seed groups), whose rows are concatenated. If two finished jobs of one run hold the same
seed (e.g. a rerun after a config change, which gets a new job hash), the job that ended
last is kept for that seed and a warning names the other.

Every frame carries ``experiment, env, label, name, display, seed``: ``label`` is the run
label of config.json (it may contain ``/``, e.g. ``"fig3/HER-PDQN"`` in ``quick``),
``name`` its last path component (the algorithm's name in the paper, which fixes its
colour), and ``display`` the legend name: ``name``, or the full label where two labels of
one experiment share a name.

Multi-UAV jobs (env ``multi_uav_nav_v0``, experiment ``multi_agent``) have the same layout
with extra columns: eval ``team_success_rate`` and ``collision_rate``, train ``team_success``
and ``collision_rate`` (NaN in the frames of single-UAV jobs), ``success_rate`` being the
individual success (fraction of UAVs that reached their own goal); ``n_agents`` comes from
config.json ``env_options``. Their trajectories (``trajectories/multi_<label>.json``, with a
``uavs`` list) are in :attr:`Results.multi_trajectories`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from paper_figures.style import algo_name

KEYS = ["experiment", "env", "label"]
"""Columns identifying a run."""

TRAIN_COLUMNS = ["member", "seed", "episode", "return", "success", "length"]
TRAIN_MULTI_COLUMNS = ["team_success", "collision_rate"]
"""Extra train.csv columns of multi-UAV jobs (NaN for the others)."""
EVAL_COLUMNS = [
    "member",
    "seed",
    "episode",
    "success_rate",
    "mean_return",
    "mean_steps",
    "diverged",
]
EVAL_MULTI_COLUMNS = ["team_success_rate", "collision_rate"]
"""Extra eval.csv columns of multi-UAV jobs (NaN for the others)."""
MULTI_AGENT = "multi_agent"
"""The multi-UAV experiment."""
MULTI_AGENT_ENVS = ("multi_uav_nav_v0",)
"""PettingZoo multi-UAV envs: no scripted controller, hence no row in references.csv."""
REFERENCE_COLUMNS = ["env", "policy", "success_rate", "mean_steps", "mean_return", "episodes"]


class ResultsError(Exception):
    """The results root is missing, holds no finished job, or a file in it is malformed."""


@dataclass(frozen=True)
class Results:
    """Everything read from one results root. All frames are sorted deterministically."""

    root: Path
    runs: pd.DataFrame
    """One row per job folder: the run keys, name/display, algo, her_strategy, her_m,
    n_agents (config env_options, NaN if absent), episodes, n_seeds, seeds, job, path, wall_s,
    started, ended, host, cpu_count, torch_threads, commit, dirty, packages (JSON text),
    copied_from, n_diverged."""
    train: pd.DataFrame
    """train.csv rows: run keys, name, display, job, seed, episode, return, success, length,
    team_success, collision_rate (the last two NaN for single-UAV jobs)."""
    eval: pd.DataFrame
    """eval.csv rows: run keys, name, display, job, seed, episode, success_rate, mean_return,
    mean_steps, diverged, team_success_rate, collision_rate (the last two NaN for single-UAV
    jobs)."""
    seeds: pd.DataFrame
    """One row per run and seed: run keys, name, display, job, seed, diverged (bool: any eval
    row flagged or the manifest lists it), final_episode, final_success, final_mean_steps,
    final_team_success, final_collision_rate (NaN for single-UAV jobs), final_train_return
    (mean of the seed's last 10 training episodes)."""
    references: pd.DataFrame | None
    """reference/references.csv (env, policy, success_rate, mean_steps, ...), or None."""
    trajectories: dict[str, dict[str, Any]] = field(default_factory=dict)
    """trajectories/<name>.json by name (single-UAV episodes)."""
    warnings: tuple[str, ...] = ()
    multi_trajectories: dict[str, dict[str, Any]] = field(default_factory=dict)
    """trajectories/<name>.json holding a ``uavs`` list (multi-UAV joint episodes), by name."""


FINAL_RETURN_WINDOW = 10
"""Training episodes averaged for a seed's final training return."""


def finished_jobs(root: Path) -> list[Path]:
    """Job folders with a DONE file, sorted."""
    return sorted(p.parent for p in root.glob("runs/*/*/*/*/DONE"))


def _read_json(path: Path) -> dict[str, Any]:
    try:
        return json.loads(path.read_text())
    except FileNotFoundError as err:
        raise ResultsError(f"{path} is missing (the job folder has DONE)") from err
    except json.JSONDecodeError as err:
        raise ResultsError(f"{path} is not valid JSON: {err}") from err


def _read_csv(path: Path, columns: list[str], optional: list[str] | None = None) -> pd.DataFrame:
    """``columns`` (required) then ``optional`` (NaN where the file lacks them) of a CSV."""
    if not path.is_file():
        raise ResultsError(f"{path} is missing (the job folder has DONE)")
    df = pd.read_csv(path)
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise ResultsError(f"{path} lacks columns {missing} (has {list(df.columns)})")
    df = df[columns + [c for c in optional or [] if c in df.columns]].copy()
    for column in optional or []:
        if column not in df.columns:
            df[column] = np.nan
        df[column] = df[column].astype(np.float64)
    return df


def _her(config: dict[str, Any]) -> tuple[str, float]:
    her = (config.get("algo_config") or {}).get("her")
    if not isinstance(her, dict):
        return "none", float("nan")
    strategy = str(her.get("strategy", "none"))
    m = her.get("m")
    return strategy, float(m) if isinstance(m, int | float) else float("nan")


def _n_agents(config: dict[str, Any]) -> float:
    n = (config.get("env_options") or {}).get("n_agents")
    return float(n) if isinstance(n, int | float) and not isinstance(n, bool) else float("nan")


def assign_display(df: pd.DataFrame) -> pd.DataFrame:
    """Set ``name`` (last label component) and ``display`` (``name`` unless another label of
    the same experiment shares it, then the full label) on a frame with experiment, label."""
    out = df.copy()
    out["name"] = out["label"].map(algo_name)
    pairs = out[["experiment", "label", "name"]].drop_duplicates()
    clash = pairs.groupby(["experiment", "name"])["label"].transform("nunique") > 1
    full = set(zip(pairs.loc[clash, "experiment"], pairs.loc[clash, "label"], strict=True))
    keep_full = [(e, lab) in full for e, lab in zip(out["experiment"], out["label"], strict=True)]
    out["display"] = np.where(keep_full, out["label"], out["name"])
    return out


def _job_frames(folder: Path, root: Path) -> tuple[dict[str, Any], pd.DataFrame, pd.DataFrame]:
    config = _read_json(folder / "config.json")
    manifest = _read_json(folder / "manifest.json")
    for key in ("experiment", "label", "env"):
        if key not in config:
            raise ResultsError(f"{folder / 'config.json'} has no {key!r}")
    train = _read_csv(folder / "train.csv", TRAIN_COLUMNS, TRAIN_MULTI_COLUMNS)
    ev = _read_csv(folder / "eval.csv", EVAL_COLUMNS, EVAL_MULTI_COLUMNS)
    seeds = [int(s) for s in manifest.get("seeds", config.get("seeds", []))]
    flags = [bool(d) for d in manifest.get("diverged", [False] * len(seeds))]
    strategy, m = _her(config)
    git = manifest.get("git") or {}
    run = {
        "experiment": str(config["experiment"]),
        "env": str(config["env"]),
        "label": str(config["label"]),
        "algo": str(config.get("algo", "")),
        "her_strategy": strategy,
        "her_m": m,
        "n_agents": _n_agents(config),
        "episodes": int((config.get("loop") or {}).get("episodes", -1)),
        "n_seeds": len(seeds),
        "seeds": " ".join(str(s) for s in seeds),
        "job": folder.name,
        "path": folder.relative_to(root).as_posix(),
        "wall_s": float(manifest.get("wall_s", float("nan"))),
        "started": str(manifest.get("started", "")),
        "ended": str(manifest.get("ended", "")),
        "host": str(manifest.get("host", "")),
        "cpu_count": manifest.get("cpu_count"),
        "torch_threads": manifest.get("torch_threads"),
        "commit": str(git.get("commit", "")),
        "dirty": bool(git.get("dirty", False)),
        "packages": json.dumps(manifest.get("packages") or {}, sort_keys=True),
        "copied_from": str(manifest.get("copied_from", "")),
        "manifest_diverged": " ".join(str(s) for s, d in zip(seeds, flags, strict=False) if d),
    }
    run["n_diverged"] = len(run["manifest_diverged"].split())
    for frame in (train, ev):
        for key in KEYS:
            frame.insert(0, key, run[key])
        frame.insert(3, "job", folder.name)
    return run, train, ev


def _keep(frame: pd.DataFrame, chosen: pd.DataFrame) -> pd.DataFrame:
    """The rows of ``frame`` whose (run, seed, job) is in ``chosen``."""
    return frame.merge(chosen, on=[*KEYS, "seed", "job"], how="inner")


def _seed_table(train: pd.DataFrame, ev: pd.DataFrame, runs: pd.DataFrame) -> pd.DataFrame:
    keys = [*KEYS, "job", "seed"]
    last_ep = ev.groupby(keys)["episode"].transform("max")
    final = ev[ev["episode"] == last_ep].set_index(keys)
    seeds = pd.DataFrame(index=final.index)
    seeds["final_episode"] = final["episode"].astype(int)
    seeds["final_success"] = final["success_rate"].astype(float)
    seeds["final_mean_steps"] = final["mean_steps"].astype(float)
    seeds["final_team_success"] = final["team_success_rate"].astype(float)
    seeds["final_collision_rate"] = final["collision_rate"].astype(float)
    flagged = ev.groupby(keys)["diverged"].max().astype(bool)
    manifest = set()
    for _, r in runs.iterrows():
        for s in r["manifest_diverged"].split():
            manifest.add((r["experiment"], r["env"], r["label"], r["job"], int(s)))
    seeds["diverged"] = [
        bool(flagged.get(k, False)) or (k in manifest) for k in seeds.index.to_list()
    ]
    ordered = train.sort_values([*keys, "episode"])
    tail = ordered.groupby(keys).tail(FINAL_RETURN_WINDOW)
    seeds["final_train_return"] = tail.groupby(keys)["return"].mean()
    return seeds.reset_index()


def load_results(root: str | Path) -> Results:
    """Read every finished job, the references and the trajectories under ``root``.

    Raises :class:`ResultsError` if ``root`` does not exist or holds no finished job.
    """
    root = Path(root)
    if not root.exists():
        raise ResultsError(f"results root {root} does not exist")
    if not root.is_dir():
        raise ResultsError(f"results root {root} is a file, not a folder")
    folders = finished_jobs(root)
    if not folders:
        raise ResultsError(
            f"results root {root} holds no finished job (no runs/<experiment>/<env>/<label>/"
            "<hash>/DONE): run `python -m benchmark run ...` first"
        )
    run_rows, trains, evals = [], [], []
    for folder in folders:
        run, train, ev = _job_frames(folder, root)
        run_rows.append(run)
        trains.append(train)
        evals.append(ev)
    runs = pd.DataFrame(run_rows)
    train = pd.concat(trains, ignore_index=True)
    ev = pd.concat(evals, ignore_index=True)

    # One job per (run, seed): the one that ended last (ties: larger job hash).
    warnings: list[str] = []
    owners = ev[[*KEYS, "seed", "job"]].drop_duplicates()
    owners = owners.merge(runs[[*KEYS, "job", "ended", "path"]], on=[*KEYS, "job"])
    owners = owners.sort_values([*KEYS, "seed", "ended", "job"])
    chosen = owners.groupby([*KEYS, "seed"]).tail(1)
    dropped = owners.drop(chosen.index)
    for _, r in dropped.iterrows():
        warnings.append(
            f"seed {r['seed']} of {r['experiment']} / {r['env']} / {r['label']} is in several "
            f"finished jobs; ignoring {r['path']} (another job ended later)"
        )
    chosen = chosen[[*KEYS, "seed", "job"]]
    train = _keep(train, chosen)
    ev = _keep(ev, chosen)

    seeds = _seed_table(train, ev, runs)
    runs = assign_display(runs)
    names = runs[[*KEYS, "name", "display"]].drop_duplicates()

    def finish(df: pd.DataFrame, order: list[str]) -> pd.DataFrame:
        if "display" not in df.columns:
            df = df.merge(names, on=KEYS, how="left")
        lead = [*KEYS, "name", "display"]
        df = df[lead + [c for c in df.columns if c not in lead]]
        return df.sort_values(order, kind="mergesort").reset_index(drop=True)

    runs = finish(runs, [*KEYS, "job"])
    train = finish(train.drop(columns=["member"]), [*KEYS, "seed", "episode"])
    ev = finish(ev.drop(columns=["member"]), [*KEYS, "seed", "episode"])
    seeds = finish(seeds, [*KEYS, "seed"])
    single, multi = all_trajectories(root, warnings)
    return Results(
        root=root,
        runs=runs,
        train=train,
        eval=ev,
        seeds=seeds,
        references=load_references(root),
        trajectories=single,
        warnings=tuple(warnings),
        multi_trajectories=multi,
    )


def load_references(root: Path) -> pd.DataFrame | None:
    """``reference/references.csv`` sorted by env and policy, or None if it is absent."""
    path = Path(root) / "reference" / "references.csv"
    if not path.is_file():
        return None
    df = _read_csv(path, REFERENCE_COLUMNS)
    return df.sort_values(["env", "policy"], kind="mergesort").reset_index(drop=True)


def reference(refs: pd.DataFrame | None, env: str, policy: str, column: str) -> float:
    """``column`` of the ``policy`` ("scripted" / "random") row for ``env``; NaN if absent."""
    if refs is None:
        return float("nan")
    row = refs[(refs["env"] == env) & (refs["policy"] == policy)]
    return float(row[column].iloc[0]) if len(row) else float("nan")


TRAJECTORY_KEYS = ("env", "goal", "steps", "success")
MULTI_TRAJECTORY_KEYS = ("env", "n_agents", "team_success", "uavs")
UAV_KEYS = ("agent", "goal", "success", "collided", "steps")
STEP_KEYS = ("x", "y", "heading", "k", "action")


def _check_steps(path: Path, steps: Any, where: str = "") -> None:
    if not isinstance(steps, list) or len(steps) < 1:
        raise ResultsError(f"{path}{where} lacks a non-empty steps list")
    for step in steps:
        if not isinstance(step, dict) or not all(k in step for k in STEP_KEYS):
            raise ResultsError(f"{path}{where}: a step lacks x, y, heading, k or action")


def _is_multi(data: dict[str, Any]) -> bool:
    return "uavs" in data


Docs = dict[str, dict[str, Any]]


def all_trajectories(root: Path, warnings: list[str] | None = None) -> tuple[Docs, Docs]:
    """``(single-UAV, multi-UAV)`` trajectory documents of ``trajectories/*.json`` by file
    stem, in sorted order. A file that is not valid JSON, lacks one of :data:`TRAJECTORY_KEYS`
    (multi-UAV: :data:`MULTI_TRAJECTORY_KEYS`, a UAV :data:`UAV_KEYS`) or has a step lacking x,
    y, heading, k or action is left out with a warning appended to ``warnings``."""
    single: Docs = {}
    multi: Docs = {}
    for path in sorted((Path(root) / "trajectories").glob("*.json")):
        try:
            data = _read_json(path)
            if not isinstance(data, dict):
                raise ResultsError(f"{path} is not a JSON object")
            if not _is_multi(data):
                missing = [k for k in TRAJECTORY_KEYS if k not in data]
                if missing:
                    raise ResultsError(f"{path} lacks {missing}")
                _check_steps(path, data["steps"])
            else:
                missing = [k for k in MULTI_TRAJECTORY_KEYS if k not in data]
                uavs = data.get("uavs")
                if missing or not isinstance(uavs, list) or len(uavs) < 1:
                    raise ResultsError(f"{path} lacks {missing or ['a non-empty uavs list']}")
                for j, uav in enumerate(uavs):
                    lacks = [k for k in UAV_KEYS if k not in uav] if isinstance(uav, dict) else []
                    if not isinstance(uav, dict):
                        raise ResultsError(f"{path}: uavs[{j}] is not an object")
                    if lacks:
                        raise ResultsError(f"{path}: uavs[{j}] lacks {lacks}")
                    _check_steps(path, uav["steps"], f" uavs[{j}]")
        except ResultsError as err:
            if warnings is not None:
                warnings.append(f"trajectory ignored: {err}")
            continue
        (multi if _is_multi(data) else single)[path.stem] = data
    return single, multi
