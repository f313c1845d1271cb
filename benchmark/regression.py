"""Success-rate regression check (``make regression``): train the ``ci`` experiment into a
fresh results folder and compare each run's final evaluation success (mean over its seeds)
with ``benchmark/thresholds.toml``. A diverged seed counts as success 0 here: a learner that
blows up must not pass by being left out.

Thresholds file::

    [[threshold]]
    env = "PAMDP/UAVNav-v0"
    label = "HER-PDQN"          # the run label in the experiment
    min_success = 0.5           # and/or max_success (a method that should fail)
    derivation = "how the number was derived from measured runs"
"""

from __future__ import annotations

import json
import math
import shutil
import tomllib
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from benchmark.summary import final_evaluations

THRESHOLDS = Path(__file__).parent / "thresholds.toml"
MARKER = ".regression-folder"
"""Written into the folder ``make regression`` owns; only such a folder is ever emptied."""


@dataclass(frozen=True)
class Threshold:
    env: str
    label: str
    min_success: float | None
    max_success: float | None
    derivation: str


@dataclass(frozen=True)
class Row:
    env: str
    label: str
    measured: float | None
    seeds: int
    diverged: int
    min_success: float | None
    max_success: float | None
    status: str
    """"PASS", or "FAIL" with the reason after a colon."""


def load_thresholds(path: str | Path = THRESHOLDS) -> list[Threshold]:
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ValueError(f"{path}: cannot read thresholds: {exc}") from None
    unknown = sorted(set(data) - {"threshold"})
    if unknown:
        raise ValueError(f"{path}: unknown top-level key(s) {unknown}; allowed: ['threshold']")
    out = []
    allowed = {"env", "label", "min_success", "max_success", "derivation"}
    for i, entry in enumerate(data.get("threshold", [])):
        where = f"{path}: threshold[{i}]"
        bad = sorted(set(entry) - allowed)
        if bad:
            raise ValueError(f"{where}: unknown key(s) {bad}; allowed: {sorted(allowed)}")
        for key in ("env", "label", "derivation"):
            if not isinstance(entry.get(key), str) or not entry[key]:
                raise ValueError(f"{where}: {key} must be a non-empty string")
        bounds = {}
        for key in ("min_success", "max_success"):
            value = entry.get(key)
            if value is not None and (
                isinstance(value, bool) or not isinstance(value, int | float) or not 0 <= value <= 1
            ):
                raise ValueError(f"{where}: {key} must be a number in [0, 1], got {value!r}")
            bounds[key] = None if value is None else float(value)
        if bounds["min_success"] is None and bounds["max_success"] is None:
            raise ValueError(f"{where}: give min_success, max_success or both")
        out.append(
            Threshold(entry["env"], entry["label"], derivation=entry["derivation"], **bounds)
        )
    if not out:
        raise ValueError(f"{path}: no [[threshold]] entries")
    return out


def measured_success(results: str | Path, experiment: str) -> dict[tuple[str, str], dict]:
    """(env, label) -> final evaluation success mean over seeds (diverged seeds count 0),
    number of seeds and of diverged seeds, from the finished jobs of ``experiment``."""
    df = final_evaluations(results, experiment)
    if df.empty:
        return {}
    df["score"] = df["success"].where(~df["diverged"], 0.0)
    out = {}
    for (env, label), group in df.groupby(["env", "run"], sort=True):
        out[(env, label)] = {
            "mean": float(group["score"].mean()),
            "seeds": len(group),
            "diverged": int(group["diverged"].sum()),
        }
    return out


def check(thresholds: list[Threshold], measured: dict[tuple[str, str], dict]) -> list[Row]:
    rows = []
    for t in thresholds:
        m = measured.get((t.env, t.label))
        if m is None:
            status = "FAIL: no finished run with this env and label"
            rows.append(Row(t.env, t.label, None, 0, 0, t.min_success, t.max_success, status))
            continue
        value = m["mean"]
        status = "PASS"
        if not math.isfinite(value):
            status = "FAIL: not a number"
        elif t.min_success is not None and value < t.min_success:
            status = f"FAIL: below the minimum {t.min_success:.3f}"
        elif t.max_success is not None and value > t.max_success:
            status = f"FAIL: above the maximum {t.max_success:.3f}"
        rows.append(
            Row(
                t.env,
                t.label,
                value,
                m["seeds"],
                m["diverged"],
                t.min_success,
                t.max_success,
                status,
            )
        )
    return rows


def format_table(rows: list[Row]) -> str:
    def fmt(v: float | None) -> str:
        return "-" if v is None else f"{v:.3f}"

    lines = [
        f"{'env':<26} {'run':<14} {'seeds':>5} {'div':>3} {'measured':>8} {'min':>6} "
        f"{'max':>6}  result"
    ]
    for r in rows:
        lines.append(
            f"{r.env:<26} {r.label:<14} {r.seeds:>5} {r.diverged:>3} {fmt(r.measured):>8} "
            f"{fmt(r.min_success):>6} {fmt(r.max_success):>6}  {r.status}"
        )
    failed = sum(not r.status.startswith("PASS") for r in rows)
    lines.append(f"{len(rows) - failed} passed, {failed} failed")
    return "\n".join(lines)


def fresh_folder(path: Path) -> None:
    """Empty ``path`` for a new regression run; refuse a non-empty folder that ``make
    regression`` did not create (so a mistyped --results never deletes real results)."""
    if path.exists() and any(path.iterdir()):
        if not (path / MARKER).exists():
            raise ValueError(
                f"{path} is not empty and is not a regression folder (no {MARKER}); "
                "choose another --results"
            )
        shutil.rmtree(path)
    path.mkdir(parents=True, exist_ok=True)
    (path / MARKER).write_text("emptied and refilled by python -m benchmark regression\n")


def rows_json(rows: list[Row], thresholds: list[Threshold]) -> str:
    derivations = {(t.env, t.label): t.derivation for t in thresholds}
    payload = [asdict(r) | {"derivation": derivations[(r.env, r.label)]} for r in rows]
    return json.dumps({"passed": all(r.status == "PASS" for r in rows), "rows": payload}, indent=2)


Z_FALSE_ALARM = 2.3263
"""Standard-normal quantile of 0.99: a limit this many group sds from the groups' mean is
crossed by 1 in 100 draws of luck alone (one-sided, normal approximation)."""
Z_90 = 1.2816
"""Standard-normal quantile of 0.9: a drop of drop_50 + Z_90 group sds fails 90% of draws."""


def calibrate(results: str | Path, experiment: str = "ci_calibration") -> pd.DataFrame:
    """Threshold suggestions from the calibration experiment: the ``ci`` runs on many
    disjoint seed groups of the ``ci`` size. Per run: every group's mean final success, and
    ``min_success`` = mean - Z_FALSE_ALARM group sds, never above the lowest group (rounded
    down to 0.01); ``max_success`` = mean + Z_FALSE_ALARM sds, never below the highest group
    (rounded up). A correct change that only reshuffles luck crosses a limit about once in
    100 draws (and no calibration group does); a broken learner falls far below it.

    How fine the guard is (docs/ci.md): ``drop_50`` = mean of the group means - min_success,
    the drop in expected success that fails ``make regression`` for half of the seed draws
    (the groups' spread is what one CI measurement scatters by); ``drop_90`` adds 1.28 group
    standard deviations, the drop that fails it for 9 in 10 draws (normal approximation)."""
    finals = final_evaluations(results, experiment)
    if finals.empty:
        raise ValueError(f"no finished {experiment} jobs under {results}/runs")
    finals["score"] = finals["success"].where(~finals["diverged"], 0.0)
    finals["label"] = finals["run"].str.split("/").str[-1]
    df = (
        finals.groupby(["env", "label", "first_seed"])["score"]
        .agg(lambda scores: scores.mean())  # Series.mean, as the thresholds were derived
        .rename("group_mean")
        .reset_index()
    )
    out = df.groupby(["env", "label"]).agg(
        groups=("group_mean", "size"),
        lowest=("group_mean", "min"),
        mean=("group_mean", "mean"),
        highest=("group_mean", "max"),
        group_sd=("group_mean", "std"),
    )
    sizes = finals.groupby(["env", "label", "first_seed"]).size().groupby(["env", "label"])
    out.insert(1, "seeds_per_group", sizes.min())
    spread = Z_FALSE_ALARM * out["group_sd"]
    low = np.minimum(out["mean"] - spread, out["lowest"])
    high = np.maximum(out["mean"] + spread, out["highest"])
    out["min_success"] = (np.floor(low * 100 + 1e-9) / 100).clip(lower=0.0)
    out["max_success"] = (np.ceil(high * 100 - 1e-9) / 100).clip(upper=1.0)
    has_min = out["min_success"] > 0.0
    out["drop_50"] = (out["mean"] - out["min_success"]).where(has_min)
    out["drop_90"] = (out["drop_50"] + Z_90 * out["group_sd"]).where(has_min)
    return out.reset_index().round(3)
