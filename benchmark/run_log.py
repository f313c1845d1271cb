"""``<results>/run_log.jsonl``: one line per ``benchmark run`` or ``rollouts`` into a results
root (what ran, how long, how busy the workers were, on what machine, from which commit); the
report's Runs section and the README's timing section read it."""

from __future__ import annotations

import json
import os
import platform
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from benchmark.store import git_commit


def cpu_model() -> str:
    """The CPU's model name (Linux ``/proc/cpuinfo``), else the platform's processor string."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def append_run_log(
    root: Path, command: str, name: str, started: str, wall_s: float, report: Any = None
) -> None:
    """One JSON line per ``run`` or ``rollouts`` in ``<results>/run_log.jsonl``: what ran, how
    long, on what machine and from which commit; for ``run`` also how busy the workers were
    (the report's Runs section and the README's timing section read it)."""
    entry: dict[str, Any] = {
        "command": command,
        "experiments": name,
        "started": started,
        "ended": datetime.now(UTC).isoformat(timespec="seconds"),
        "wall_s": round(wall_s, 1),
        "cpu_count": os.cpu_count(),
        "cpu_model": cpu_model(),
        "platform": platform.platform(),
        "git": git_commit(),
    }
    if report is not None:
        entry |= {
            "workers": report.workers,
            "busy_s": round(report.busy_s, 1),
            "utilisation": round(report.utilisation, 3),
            "ran": len(report.ran),
            "copied": len(report.copied),
            "restored": len(report.restored),
            "skipped": len(report.skipped),
            "failed": len(report.failed),
            "seed_episodes_trained": sum(j.seed_episodes for j in report.ran),
        }
    root.mkdir(parents=True, exist_ok=True)
    with open(root / "run_log.jsonl", "a") as fh:
        fh.write(json.dumps(entry, sort_keys=True) + "\n")
