"""``<results>/report.md``: provenance (manifest summary), the figures of the output folder
(with their captions from ``figures.json``), a Multi-UAV section (the ``multi_agent_*``
figures and the multi_agent table), the summary and claims tables, why each claim does or
does not reproduce, and the ablations table.

The figures are linked by paths relative to the report, so the report renders wherever the
results root and the figure folder sit relative to each other. The tables are (re)written
into ``<results>/tables`` first, so the report always shows the tables of the same data.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pandas as pd

from paper_figures.data.formatting import env_name, fmt, markdown_table
from paper_figures.data.load import Results, finished_jobs
from paper_figures.data.views import experiments, multi_agent_missing
from paper_figures.tables.ablations_table import ablations_markdown
from paper_figures.tables.all_tables import write_tables
from paper_figures.tables.claims_table import claims_markdown
from paper_figures.tables.multi_uav_table import multi_markdown
from paper_figures.tables.summary_table import (
    SUMMARY_HEADER,
    SUMMARY_NOTES,
    summary_display_rows,
    summary_stats,
)
from paper_figures.tables.why_table import TITLE, why_markdown
from paper_figures.verdicts.ablation_runs import ablation_rows, holds_under
from paper_figures.verdicts.claims import claims

FIGURE_ORDER = (
    "fig3",
    "fig4",
    "fig5",
    "her_readings",
    "ablations",
    "curves_",
    "aggregate_",
    "trajectories_",
    "multi_agent_curves",
    "multi_agent_episode_",
)
MULTI_FIGURE_PREFIX = "multi_agent_"
"""Figures shown in the Multi-UAV section instead of the Figures section (with
``curves_multi_agent`` / ``aggregate_multi_agent``, e.g. their skip reasons)."""


def _distinct(values: pd.Series) -> str:
    items = sorted({str(v) for v in values if str(v) not in ("", "None", "nan")})
    return ", ".join(items) if items else "n/a"


def _packages(runs: pd.DataFrame) -> list[str]:
    versions: dict[str, set[str]] = {}
    for text in runs["packages"]:
        for name, version in json.loads(text).items():
            versions.setdefault(name, set()).add(str(version))
    return [f"{name} {' / '.join(sorted(v))}" for name, v in sorted(versions.items())]


def code_state(runs: pd.DataFrame) -> list[str]:
    """The headline of the provenance. Jobs that record the digest of the code that trained
    them (config.json ``code.training``) are grouped by it: jobs trained at different commits
    whose training code is the same are one provenance, and jobs of any other digest than the
    newest job's are stale (their code has changed since). Every job trained from a dirty work
    tree is named. A store without digests is grouped by commit. Outside code (an env or
    algorithm from outside the suite) is listed with the jobs that ran it."""
    if (runs["training_code"] != "").any():
        return _digest_state(runs) + _outside_code(runs)
    return _commit_state(runs)


def _dirty_jobs(runs: pd.DataFrame) -> list[str]:
    dirty = runs[runs["dirty"].astype(bool)]
    if not len(dirty):
        return []
    lines = ["> Jobs from a dirty work tree:"]
    for _, r in dirty.sort_values(["experiment", "env", "label"]).iterrows():
        lines.append(f"> - {r['experiment']} / {env_name(r['env'])} / {r['label']}")
    return lines


def _digest_state(runs: pd.DataFrame) -> list[str]:
    newest = str(runs.sort_values(["ended", "job"])["training_code"].iloc[-1])
    groups = runs.groupby("training_code", sort=True)
    commits = {str(d): sorted(set(g["commit"])) for d, g in groups}
    clean = not runs["dirty"].astype(bool).any()
    if len(commits) == 1 and clean:
        listed = ", ".join(f"`{c}`" for c in commits[newest] if c) or "unknown"
        return [
            f"**Every one of the {len(runs)} jobs was trained by the same training code "
            f"(digest `{newest}`), from clean commits: {listed}.**"
        ]
    lines = [
        f"> **WARNING: these {len(runs)} jobs do not come from one training code trained at "
        "clean commits.** Training-code digests (jobs, commits):"
    ]
    for digest, group in groups:
        state = "the newest" if digest == newest else "stale: the code has changed since"
        listed = ", ".join(f"`{c}`" for c in commits[str(digest)] if c) or "unknown"
        lines.append(f"> - `{digest or 'unknown'}` ({state}): {len(group)} job(s), {listed}")
    stale = runs[runs["training_code"] != newest]
    if len(stale):
        lines.append("> Stale jobs (retrain them with `python -m benchmark run`):")
        for _, r in stale.sort_values(["experiment", "env", "label"]).iterrows():
            lines.append(f"> - {r['experiment']} / {env_name(r['env'])} / {r['label']}")
    return lines + _dirty_jobs(runs)


def _outside_code(runs: pd.DataFrame) -> list[str]:
    found: dict[tuple[str, str, str], int] = {}
    for text in runs["outside_code"]:
        for module, code in json.loads(text).items():
            key = (module, str(code.get("sha256", "")), str(code.get("distribution") or ""))
            found[key] = found.get(key, 0) + 1
    if not found:
        return []
    lines = ["", "Outside code behind the runs (module, digest of its package's source):"]
    for (module, digest, dist), count in sorted(found.items()):
        extra = f", {dist}" if dist else ""
        lines.append(f"- `{module}` (`{digest}`{extra}): {count} job(s)")
    return lines


def _commit_state(runs: pd.DataFrame) -> list[str]:
    by_commit = runs.groupby(["commit", "dirty"], sort=True).size()
    if len(by_commit) == 1 and by_commit.index[0][0] and not by_commit.index[0][1]:
        commit = by_commit.index[0][0]
        return [
            f"**Every one of the {len(runs)} jobs was trained at one clean commit, `{commit}`.**"
        ]
    lines = [
        f"> **WARNING: these {len(runs)} jobs do not come from one clean commit.** Commits "
        "(jobs trained at each):",
    ]
    for (commit, dirty), count in by_commit.items():
        state = " with uncommitted changes (dirty)" if dirty else ""
        lines.append(f"> - `{commit or 'unknown'}`{state}: {count} job(s)")
    return lines + _dirty_jobs(runs)


def run_log(root: Path) -> list[dict]:
    """The entries of ``<results>/run_log.jsonl`` (one per ``benchmark run`` or ``rollouts``)
    that made the store's jobs, oldest first: an entry stays if its commit is one at which a
    finished job trained (its manifest's commit or a segment's, :func:`job_commits`) and, for
    a run, if it trained or copied a job. So a log carried over from an earlier run of the
    store (other commits, other jobs) and runs that found every job done are left out. A store
    without job manifests keeps every entry: there is nothing to match them against."""
    path = root / "run_log.jsonl"
    if not path.is_file():
        return []
    entries = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    commits = job_commits(root)
    if not commits:
        return entries
    return [e for e in entries if _commit(e) in commits and _did_something(e)]


def job_commits(root: Path) -> set[str]:
    """Every commit at which a finished job of the store trained: each manifest's commit and
    the commit of each of its segments (a resumed job trained at several)."""
    commits = set()
    for folder in finished_jobs(root):
        manifest = json.loads((folder / "manifest.json").read_text())
        for part in [manifest, *manifest.get("segments", [])]:
            commits.add(_commit(part))
    return commits - {""}


def _commit(record: dict) -> str:
    return str((record.get("git") or {}).get("commit") or "")


def _did_something(entry: dict) -> bool:
    if entry.get("command", "run") != "run" or "ran" not in entry:
        return True  # rollouts, and older logs that did not count jobs
    return entry["ran"] + entry.get("copied", 0) > 0


def runs_table(entries: list[dict]) -> str:
    """One row per logged ``benchmark run`` / ``rollouts``: command, experiments, the date it
    started (the log has the time; the report gives the day), wall time, workers, share of
    the workers' time spent training (busy), seed-episodes trained (copied jobs not counted)
    and commit; a last row sums the wall times. A busy share over 100% cannot be a share of
    the run's own time (logs written before a resumed job's busy time counted only what the
    run itself trained also counted its earlier runs), so it is shown as "-" with a note."""
    header = ["command", "experiments", "date", "wall time", "workers", "busy"]
    header += ["seed-episodes", "commit"]
    rows = []
    for e in entries:
        git = e.get("git") or {}
        commit = f"{str(git.get('commit') or '')[:12]}{' (dirty)' if git.get('dirty') else ''}"
        is_run = e.get("command", "run") == "run"
        rows.append(
            [
                e.get("command", "run"),
                str(e["experiments"]) if is_run else "",
                str(e["started"])[:10],
                f"{e['wall_s'] / 60:.1f} min",
                str(e.get("workers", 1)),
                _busy(e) if is_run else "-",
                f"{e['seed_episodes_trained']:,}" if is_run else "-",
                commit,
            ]
        )
    total = sum(e["wall_s"] for e in entries) / 60
    rows.append(["all", "", "", f"{total:.1f} min", "", "", "", ""])
    table = markdown_table(header, rows)
    if any(e.get("utilisation", 0.0) > 1.0 for e in entries):
        table += (
            '\nBusy "-": the logged share was over 100%, counting the earlier runs of jobs'
            " this run resumed (a log written before only a run's own share was counted).\n"
        )
    return table


def _busy(entry: dict) -> str:
    share = entry["utilisation"]
    return "-" if share > 1.0 else f"{100 * share:.0f}%"


def machine(entries: list[dict]) -> str:
    """The machine of the last logged entry: CPU model, CPU count, platform."""
    last = entries[-1]
    return (
        f"{last.get('cpu_model', 'unknown CPU')}, {last['cpu_count']} CPUs, "
        f"{last.get('platform', 'unknown platform')}"
    )


def runs_section(root: Path) -> str:
    """The wall time, worker count and core utilisation of every ``benchmark run`` and
    ``benchmark rollouts`` that made the store's jobs (:func:`run_log`)."""
    entries = run_log(root)
    if not entries:
        return ""
    return (
        "## Runs\n\nEvery `python -m benchmark run` and `rollouts` that made this store's "
        f"jobs (`run_log.jsonl`), on {machine(entries)}.\n\n" + runs_table(entries)
    )


def provenance(results: Results) -> str:
    runs = results.runs
    commits = sorted(
        {
            f"{c[:12]}{' (dirty)' if d else ''}"
            for c, d in zip(runs["commit"], runs["dirty"], strict=True)
            if c
        }
    )
    refs = "reference/references.csv"
    if results.references is None:
        refs = "absent (raw success rates, no steps ratio)"
    lines = [
        "## Provenance",
        "",
        *code_state(runs),
        "",
        f"- finished jobs: {len(runs)} in {len(experiments(results))} experiment(s)",
        f"- git commit: {', '.join(commits) if commits else 'n/a'}",
        f"- host: {_distinct(runs['host'])}; CPU count: {_distinct(runs['cpu_count'])}; "
        f"torch threads: {_distinct(runs['torch_threads'])}",
        f"- packages: {'; '.join(_packages(runs)) or 'n/a'}",
        f"- references: {refs}",
        "",
    ]
    header = [
        "experiment",
        "envs",
        "runs",
        "jobs",
        "seeds",
        "copied jobs",
        "wall time (s)",
        "first started",
        "last ended",
    ]
    rows = []
    for experiment in experiments(results):
        r = runs[runs["experiment"] == experiment]
        trained = r[r["copied_from"] == ""]
        rows.append(
            [
                experiment,
                ", ".join(env_name(e) for e in sorted(r["env"].unique())),
                str(r[["env", "label"]].drop_duplicates().shape[0]),
                str(len(r)),
                str(int(r["n_seeds"].sum())),
                str(len(r) - len(trained)),
                fmt(float(trained["wall_s"].sum()), 1),
                min(r["started"])[:10] if len(r) else "",
                max(r["ended"])[:10] if len(r) else "",
            ]
        )
    lines.append(markdown_table(header, rows))
    lines.append(
        "Wall time: sum of the manifests' wall_s (population wall time) of the jobs trained for "
        "the experiment; jobs copied from an identical finished job are not counted again."
    )
    if results.warnings:
        lines += ["", "Warnings:", *(f"- {w}" for w in results.warnings)]
    return "\n".join(lines) + "\n"


def _figure_rank(name: str) -> tuple[int, str]:
    for i, prefix in enumerate(FIGURE_ORDER):
        if name == prefix or (prefix.endswith("_") and name.startswith(prefix)):
            return i, name
    return len(FIGURE_ORDER), name


def _is_multi(name: str) -> bool:
    return name.startswith(MULTI_FIGURE_PREFIX) or name.endswith("_multi_agent")


def _figure_lines(figures_dir: Path, report_path: Path, multi: bool) -> list[str] | None:
    """Markdown of the figures (and skipped ones) of ``figures.json`` that are (``multi``) or
    are not multi-UAV figures; None if there is no ``figures.json``."""
    index = figures_dir / "figures.json"
    if not index.is_file():
        return None
    log = json.loads(index.read_text())
    rel = Path(os.path.relpath(figures_dir.resolve(), report_path.parent.resolve()))
    lines: list[str] = []
    made = [f for f in log.get("figures", []) if _is_multi(f["name"]) == multi]
    for item in sorted(made, key=lambda f: _figure_rank(f["name"])):
        png = next((f for f in item["files"] if f.endswith(".png")), None)
        pdf = next((f for f in item["files"] if f.endswith(".pdf")), None)
        if png is None or not (figures_dir / png).is_file():
            continue
        lines.append(f"### {item['name']}")
        lines.append("")
        lines.append(f"![{item['name']}]({(rel / png).as_posix()})")
        lines.append("")
        caption = item.get("caption", "")
        if pdf:
            caption += f" ([PDF]({(rel / pdf).as_posix()}))"
        lines += [caption, ""]
    skipped = [f for f in log.get("skipped", []) if _is_multi(f["name"]) == multi]
    skipped = sorted(skipped, key=lambda f: _figure_rank(f["name"]))
    if skipped:
        lines.append("Skipped figures:")
        lines += [f"- {s['name']}: {s['reason']}" for s in skipped]
        lines.append("")
    return lines


def figures_section(figures_dir: Path, report_path: Path) -> str:
    lines = ["## Figures", ""]
    figures = _figure_lines(figures_dir, report_path, multi=False)
    if figures is None:
        lines.append(f"No figures in {figures_dir} (run `python -m paper_figures figures` first).")
        return "\n".join(lines) + "\n"
    return "\n".join(lines + figures)


def multi_agent_section(results: Results, figures_dir: Path, report_path: Path) -> str:
    """The Multi-UAV section: the multi_agent figures and table, or why there are none."""
    lines = ["## Multi-UAV", ""]
    why = multi_agent_missing(results)
    figures = _figure_lines(figures_dir, report_path, multi=True) or []
    if why and not figures:
        lines.append(f"No multi-UAV results: {why}.")
        return "\n".join(lines) + "\n"
    lines += figures
    table = multi_markdown(results)
    lines += ["### multi_agent table", ""]
    lines.append(table if table is not None else f"No multi-UAV table: {why}.\n")
    return "\n".join(lines)


def build_report(results: Results, figures_dir: Path, path: Path | None = None) -> Path:
    """Write the tables and ``report.md`` (default ``<results>/report.md``)."""
    path = Path(path) if path is not None else results.root / "report.md"
    write_tables(results)
    ablations = ablation_rows(results)
    claim_rows = claims(results, holds_under(ablations))
    ablation_text = ablations_markdown(ablations) if ablations else "No ablations runs.\n"
    parts = [
        "# PAMDP-Bench: reproduction report",
        "",
        "HER-PDQN vs P-DQN on the sparse-reward hybrid-action UAV navigation task (paper "
        "Figs. 3-5) and the benchmark's extra experiments, generated by "
        "`python -m paper_figures report` from the results store alone.",
        "",
        provenance(results),
        *[section for section in (runs_section(results.root),) if section],
        figures_section(Path(figures_dir), path),
        multi_agent_section(results, Path(figures_dir), path),
        "## Summary",
        "",
        markdown_table(SUMMARY_HEADER, summary_display_rows(summary_stats(results))),
        SUMMARY_NOTES,
        "",
        "## Claims",
        "",
        claims_markdown(claim_rows),
        f"## {TITLE}",
        "",
        why_markdown(results, claim_rows, ablations),
        "## Ablations",
        "",
        ablation_text,
    ]
    text = "\n".join(parts).rstrip("\n") + "\n"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(text.encode("utf-8"))
    return path
