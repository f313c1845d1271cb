"""The job archive: finished jobs kept as plain files that can be committed, so a results
store lost with its machine, or a fresh clone, restores them instead of training them again.

::

    <archive>/<job-hash>/
        config.json  manifest.json  train.csv  eval.csv  timing.csv  policy.pt

``python -m benchmark archive [EXPERIMENT ...] --results R --to DIR`` copies every finished job
of the store (of the named experiments, or all) into ``DIR``; ``python -m benchmark run
--restore DIR ...`` then finishes each job that ``DIR`` holds with its files
(:meth:`benchmark.store.ResultsStore.find_identical`), the manifest naming it
``restored_from``; with ``--archive DIR`` it copies each job it trains into ``DIR`` as soon as
the job is done. A job is the hash of its whole config, training-code digest included
(:mod:`benchmark.provenance`), so an archived job is restored only into the code that would
train it; a change of that code makes new jobs, which train.

Only what can stand as a committed result is archived: a job whose files match its manifest's
SHA-256 and that trained at clean commits only (every segment of a resumed job). Everything is
checked before anything is written, and each job's folder appears whole or not at all.
"""

from __future__ import annotations

import json
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from benchmark.store import CHECKED_FILES, sha256, verify_folder

ARCHIVE_FILES = ("manifest.json", *CHECKED_FILES)
"""What an archived job keeps: the manifest and every file whose SHA-256 it records."""


class ArchiveError(ValueError):
    """A job that cannot be archived, or an archive that already holds another result."""


@dataclass
class ArchiveReport:
    written: list[str] = field(default_factory=list)
    """The job hashes copied into the archive."""
    kept: list[str] = field(default_factory=list)
    """The job hashes the archive already held, byte for byte."""


def dirty_segments(manifest: dict[str, Any]) -> list[str]:
    """Where a finished job's manifest does not show a clean commit: the final write, or a
    segment of a resumed job trained from a dirty (or unknown) work tree."""
    found = []
    if (manifest.get("git") or {}).get("dirty") is not False:
        found.append(f"finished at {manifest.get('git')}")
    for i, segment in enumerate(manifest.get("segments") or []):
        if (segment.get("git") or {}).get("dirty") is not False:
            found.append(f"segment {i} at {segment.get('git')}")
    return found


def finished_jobs(root: Path, experiments: list[str] | None = None) -> dict[str, Path]:
    """Job hash -> the first finished folder of that job under ``root/runs`` (of the named
    experiments, or all); identical jobs of two experiments are one job."""
    found: dict[str, Path] = {}
    for done in sorted(root.glob("runs/*/*/*/*/DONE")):
        folder = done.parent
        if experiments is None or folder.parents[2].name in experiments:
            found.setdefault(folder.name, folder)
    return found


def archive_jobs(root: Path, to: Path, experiments: list[str] | None = None) -> ArchiveReport:
    """Copy the finished jobs of the store at ``root`` (of the named experiments, or all) into
    the archive ``to`` (:func:`archive_folders`)."""
    jobs = finished_jobs(root, experiments)
    if not jobs:
        which = f" of {', '.join(experiments)}" if experiments else ""
        raise ArchiveError(f"no finished jobs{which} under {root}/runs; nothing to archive")
    return archive_folders(jobs, to)


def archive_folders(jobs: dict[str, Path], to: Path) -> ArchiveReport:
    """Copy finished job folders (job hash -> folder) into the archive ``to``; ArchiveError,
    with nothing written, if any of them fails its checksums, did not train at clean commits,
    or differs from what the archive holds for its hash."""
    problems, todo, report = [], [], ArchiveReport()
    for job_hash, folder in sorted(jobs.items()):
        manifest = json.loads((folder / "manifest.json").read_text())
        trouble = verify_folder(folder) + dirty_segments(manifest)
        target = to / job_hash
        if not trouble and target.exists():
            same = all(
                (target / name).is_file()
                and sha256((target / name).read_bytes()) == sha256((folder / name).read_bytes())
                for name in CHECKED_FILES
            )
            if same:
                report.kept.append(job_hash)
                continue
            trouble = [f"the archive's {target} holds other files for this job"]
        if trouble:
            problems.append(f"{folder}: {'; '.join(trouble)}")
        else:
            todo.append((job_hash, folder))
    if problems:
        raise ArchiveError(
            "not archived (a committed result must verify and come from clean commits):\n  "
            + "\n  ".join(problems)
        )
    to.mkdir(parents=True, exist_ok=True)
    for job_hash, folder in todo:
        partial = to / f".{job_hash}.partial"
        shutil.rmtree(partial, ignore_errors=True)
        partial.mkdir()
        for name in ARCHIVE_FILES:
            shutil.copyfile(folder / name, partial / name)
        partial.rename(to / job_hash)
        report.written.append(job_hash)
    return report
