"""A quick text summary of a results store (``python -m benchmark report``): final
evaluation success per experiment, env and run, over the seeds of all its finished jobs.
The full tables and figures are drawn by ``paper_figures`` from the same files."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd


def finished_jobs(results: str | Path) -> list[Path]:
    """Folders of finished jobs (with DONE), sorted."""
    return sorted(p.parent for p in Path(results).glob("runs/*/*/*/*/DONE"))


def final_success_table(results: str | Path) -> pd.DataFrame:
    rows = []
    for folder in finished_jobs(results):
        config = json.loads((folder / "config.json").read_text())
        ev = pd.read_csv(folder / "eval.csv")
        last = ev[ev["episode"] == ev["episode"].max()]
        for _, row in last.iterrows():
            rows.append(
                {
                    "experiment": config["experiment"],
                    "env": config["env"],
                    "run": config["label"],
                    "episodes": int(row["episode"]),
                    "seed": int(row["seed"]),
                    "success": float(row["success_rate"]),
                    "diverged": bool(row["diverged"]),
                }
            )
    if not rows:
        return pd.DataFrame()
    df = pd.DataFrame(rows)
    keys = ["experiment", "env", "run", "episodes"]
    out = df.groupby(keys, sort=True).agg(seeds=("success", "size"), diverged=("diverged", "sum"))
    ok = df[~df["diverged"]].groupby(keys)["success"]
    out["mean"] = ok.mean().round(3)
    out["std"] = ok.agg(lambda s: s.std(ddof=0)).round(3)
    return out.reset_index()[[*keys, "seeds", "mean", "std", "diverged"]]
