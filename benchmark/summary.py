"""A quick text summary of a results store (``python -m benchmark report``): final
evaluation success per experiment, env and run, over the seeds of all its finished jobs.
The full tables and figures are drawn by ``paper_figures`` from the same files."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd


def finished_jobs(results: str | Path, experiment: str = "*") -> list[Path]:
    """Folders of finished jobs (with DONE) of ``experiment`` (default: all), sorted."""
    return sorted(p.parent for p in Path(results).glob(f"runs/{experiment}/*/*/*/DONE"))


def final_evaluations(results: str | Path, experiment: str = "*") -> pd.DataFrame:
    """One row per seed of every finished job: its last evaluation (experiment, env, run,
    job's first seed, episodes, seed, success, diverged)."""
    rows = []
    for folder in finished_jobs(results, experiment):
        config = json.loads((folder / "config.json").read_text())
        ev = pd.read_csv(folder / "eval.csv")
        last = ev[ev["episode"] == ev["episode"].max()]
        for _, row in last.iterrows():
            rows.append(
                {
                    "experiment": folder.parts[-4],  # runs/<experiment>/<env>/<run>/<hash>
                    "env": config["env"],
                    "run": config["label"],
                    "first_seed": int(last["seed"].min()),
                    "episodes": int(row["episode"]),
                    "seed": int(row["seed"]),
                    "success": float(row["success_rate"]),
                    "diverged": bool(row["diverged"]),
                }
            )
    return pd.DataFrame(rows)


def final_success_table(results: str | Path) -> pd.DataFrame:
    df = final_evaluations(results)
    if df.empty:
        return df
    keys = ["experiment", "env", "run", "episodes"]
    out = df.groupby(keys, sort=True).agg(seeds=("success", "size"), diverged=("diverged", "sum"))
    ok = df[~df["diverged"]].groupby(keys)["success"]
    out["mean"] = ok.mean().round(3)
    out["std"] = ok.agg(lambda s: s.std(ddof=0)).round(3)
    return out.reset_index()[[*keys, "seeds", "mean", "std", "diverged"]]
