"""Keep the README's result sections true: replace the text between
``<!-- NAME:start -->`` and ``<!-- NAME:end -->`` with tables generated from a results root
(``python -m paper_figures readme``, run by ``make reproduce``). Sections:

- ``claims``: ``tables/claims.csv`` as a table of claim, reading, measure, measured, verdict
  (claims without data are not in it); if it has no row, the one line of ``tables/claims.md``
  saying which experiments would provide them;
- ``why``: ``tables/why.md`` without its title (why each claim does or does not reproduce,
  generated from the computed claims and ablations, :mod:`paper_figures.verdicts.why`);
- ``summary``: ``tables/comparison.md`` without its title (every algorithm x every current env,
  with the published values), then final success mean ± std per run of the summary
  experiments, one column per env (never multi_agent);
- ``multi_agent``: ``tables/multi_agent.md`` without its title (team / individual success,
  collision rate per run), or a note that there are no multi-UAV results yet;
- ``reproduce``: seed-episodes and summed job wall time per experiment, from the manifests;
- ``timing``: the machine and the wall time of every ``benchmark run`` and ``rollouts`` that
  made the results root's jobs, from its ``run_log.jsonl``
  (:func:`paper_figures.report.report.run_log`, :func:`~paper_figures.report.report.runs_table`).
"""

from __future__ import annotations

import json
import posixpath
import re
from pathlib import Path

import pandas as pd

from paper_figures.data.load import finished_jobs
from paper_figures.report.report import machine, run_log, runs_table

SECTIONS = ("claims", "why", "summary", "multi_agent", "peer", "reproduce", "timing")
SUMMARY_EXPERIMENTS = (
    "fig3",
    "fig4",
    "baselines",
    "obstacles_long",
    "obstacles_v1",
    "baselines_v1",
)
"""Experiments shown in the README summary below the comparison table (``obstacles`` is a
subset of ``baselines``; ``obstacles_long`` and ``obstacles_v1`` are the obstacle envs v0 and v1
at 1,000 episodes, ``baselines_v1`` every algorithm on v1); if none of them has results, every
experiment but ``multi_agent`` is shown."""
REPRODUCE_EXPERIMENTS = ("fig3", "fig4", "obstacles", "baselines", "multi_agent")
"""What ``make reproduce`` trains (the Makefile's EXPERIMENTS); other experiments in the
results root (e.g. a sweep) are left out of the README's cost table."""
TABLES_FROM_README = "results/tables"
"""Where the tables lie, seen from the README (the repository root)."""
MULTI_AGENT = "multi_agent"
"""Its own section (team and individual success); never in the summary."""


def claims_section(root: Path) -> str:
    df = pd.read_csv(root / "tables" / "claims.csv", dtype=str, keep_default_na=False)
    if df.empty:
        return (root / "tables" / "claims.md").read_text().strip()
    lines = [
        "| # | claim | where | reading | measure | measured | verdict |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for _, r in df.iterrows():
        cells = [r["id"], r["claim"], r["where"], r["reading"], r["measure"], r["measured"]]
        cells.append(f"**{r['verdict']}**")
        lines.append("| " + " | ".join(str(c).replace("|", "\\|") for c in cells) + " |")
    lines.append("")
    lines.append(
        "Rules that decide each verdict: [results/tables/claims.md](results/tables/claims.md)."
    )
    return "\n".join(lines)


def _without_title(path: Path) -> str:
    lines = path.read_text().splitlines()
    if lines and lines[0].startswith("# "):
        lines = lines[1:]
    return "\n".join(lines).strip("\n")


def _linked_table(root: Path, name: str) -> str | None:
    """``tables/<name>.md`` without its title, its relative links made relative to the README
    (:func:`_from_readme`), then a link to it; None if it is not there."""
    path = root / "tables" / f"{name}.md"
    if not path.is_file():
        return None
    return (
        _from_readme(_without_title(path))
        + f"\n\nAs a file: [results/tables/{name}.md](results/tables/{name}.md)."
    )


def _from_readme(text: str) -> str:
    """``text`` of a file in ``results/tables/`` with each relative link target rewritten to
    hold from the repository root, where the README is (``published.md`` becomes
    ``results/tables/published.md``, ``../../docs/x.md`` becomes ``docs/x.md``); absolute
    addresses and anchors are left alone."""

    def rewrite(match: re.Match[str]) -> str:
        target = match.group(1)
        if re.match(r"[a-z][a-z0-9+.-]*:|/|#", target):
            return match.group(0)
        return f"]({posixpath.normpath(posixpath.join(TABLES_FROM_README, target))})"

    return re.sub(r"\]\(([^)\s]+)\)", rewrite, text)


def why_section(root: Path) -> str:
    path = root / "tables" / "why.md"
    if not path.is_file():
        return "No `tables/why.md` yet (run `python -m paper_figures tables`)."
    return _from_readme(_without_title(path))


def summary_section(root: Path) -> str:
    df = pd.read_csv(root / "tables" / "summary.csv")
    shown = df[df["experiment"].isin(SUMMARY_EXPERIMENTS)]
    df = (shown if not shown.empty else df[df["experiment"] != MULTI_AGENT]).copy()
    means, stds = df["final_success_mean"], df["final_success_std"]
    df["cell"] = [f"{m:.2f} ± {s:.2f}" for m, s in zip(means, stds, strict=True)]
    blocks = []
    for experiment, group in df.groupby("experiment", sort=False):
        envs = list(dict.fromkeys(group["env"]))
        runs = list(dict.fromkeys(group["run"]))
        table = group.pivot(index="run", columns="env", values="cell").reindex(runs)[envs]
        lines = [f"`{experiment}` ({int(group['episodes'].max())} episodes max):", ""]
        lines.append("| run | " + " | ".join(envs) + " |")
        lines.append("| --- |" + " --- |" * len(envs))
        for run, row in table.iterrows():
            cells = ["-" if pd.isna(v) else v for v in row]
            lines.append(f"| {run} | " + " | ".join(cells) + " |")
        blocks.append("\n".join(lines))
    comparison = _linked_table(root, "comparison")
    if comparison is not None:
        blocks.insert(0, comparison + " Every run, experiment by experiment:")
    return "\n\n".join(blocks)


def multi_agent_section(root: Path) -> str:
    text = _linked_table(root, "multi_agent")
    return text or "No `multi_agent` results yet (no finished multi-UAV jobs)."


def peer_section(root: Path) -> str:
    text = _linked_table(root, "peer")
    return text or "No runs on the public HER-MPDQN tasks yet (`make reproduce-peer`)."


def reproduce_section(root: Path) -> str:
    rows = {}
    for folder in finished_jobs(root):
        m = json.loads((folder / "manifest.json").read_text())
        if m["experiment"] not in REPRODUCE_EXPERIMENTS:
            continue
        config = json.loads((folder / "config.json").read_text())
        r = rows.setdefault(m["experiment"], {"jobs": 0, "copied": 0, "seed_eps": 0, "wall": 0.0})
        r["jobs"] += 1
        if m.get("copied_from"):
            r["copied"] += 1
            continue
        r["seed_eps"] += len(config["seeds"]) * int(config["loop"]["episodes"])
        r["wall"] += float(m["wall_s"])
    lines = [
        "| experiment | jobs (copied) | seed-episodes trained | summed job wall time |",
        "| --- | ---: | ---: | ---: |",
    ]
    total_eps, total_wall = 0, 0.0
    for name, r in rows.items():
        lines.append(
            f"| `{name}` | {r['jobs']} ({r['copied']}) | {r['seed_eps']:,} | "
            f"{r['wall'] / 60:.1f} min |"
        )
        total_eps += r["seed_eps"]
        total_wall += r["wall"]
    lines.append(f"| all | | {total_eps:,} | {total_wall / 60:.1f} min |")
    return "\n".join(lines)


def timing_section(root: Path) -> str:
    entries = run_log(root)
    if not entries:
        return "No `run_log.jsonl` in the results root yet (no `benchmark run` into it)."
    return (
        f"Measured on {machine(entries)}, from `results/run_log.jsonl` (one row per "
        "`python -m benchmark run` or `rollouts` of the committed run):\n\n" + runs_table(entries)
    )


def update_readme(root: str | Path, readme: str | Path = "README.md") -> list[str]:
    """Rewrite the marked sections of ``readme``; returns the names of those replaced."""
    root, readme = Path(root), Path(readme)
    text = readme.read_text()
    makers = {
        "claims": claims_section,
        "why": why_section,
        "summary": summary_section,
        "multi_agent": multi_agent_section,
        "peer": peer_section,
        "reproduce": reproduce_section,
        "timing": timing_section,
    }
    done = []
    for name in SECTIONS:
        pattern = re.compile(rf"(<!-- {name}:start -->).*?(<!-- {name}:end -->)", re.S)
        if not pattern.search(text):
            continue
        body = makers[name](root)
        text = pattern.sub(lambda m, b=body: f"{m.group(1)}\n{b}\n{m.group(2)}", text)
        done.append(name)
    readme.write_text(text)
    return done
