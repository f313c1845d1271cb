"""The report's provenance headline: one clean commit for every job, or a loud warning
naming every commit and the jobs trained from a dirty work tree; the runs section reads
run_log.jsonl."""

from __future__ import annotations

import json
from pathlib import Path

from paper_figures.data.load import load_results
from paper_figures.report.readme import update_readme
from paper_figures.report.report import code_state, provenance, run_log, runs_section
from tests.helpers.synthetic_store import paper_like_store, write_job

CLEAN = "0123456789abcdef0123456789abcdef01234567"


def test_one_clean_commit_is_stated(tmp_path: Path) -> None:
    results = load_results(paper_like_store(tmp_path))
    (line,) = code_state(results.runs)
    n = len(results.runs)
    assert line == f"**Every one of the {n} jobs was trained at one clean commit, `{CLEAN}`.**"
    assert line in provenance(results)


def test_mixed_commits_and_dirty_jobs_are_named(tmp_path: Path) -> None:
    root = paper_like_store(tmp_path)
    other = {"git": {"commit": "f" * 40, "dirty": True}}
    write_job(
        root,
        "fig4",
        "PAMDP/UAVNav-v0",
        "HER-PDQN m=64",
        [0, 1],
        her=("future", 64),
        success=lambda s, e: 0.5,
        extra_manifest=other,
    )
    text = "\n".join(code_state(load_results(root).runs))
    assert text.startswith("> **WARNING")
    assert (
        f"`{CLEAN}`: " in text
        and f"`{'f' * 40}` with uncommitted changes (dirty): 1 job(s)" in text
    )
    assert "> - fig4 / UAVNav-v0 / HER-PDQN m=64" in text


def test_runs_section_from_the_run_log(tmp_path: Path) -> None:
    assert runs_section(tmp_path) == ""
    entry = {
        "experiments": "fig3+fig4",
        "started": "2026-12-15T10:00:00+00:00",
        "wall_s": 300.0,
        "workers": 2,
        "utilisation": 0.95,
        "seed_episodes_trained": 20000,
        "cpu_count": 2,
        "git": {"commit": CLEAN, "dirty": False},
    }
    rollouts = {
        "command": "rollouts",
        "experiments": "rollouts",
        "started": "2026-12-15T10:06:00+00:00",
        "wall_s": 90.0,
        "cpu_count": 2,
        "cpu_model": "Test CPU",
        "platform": "Linux-test",
        "git": {"commit": CLEAN, "dirty": False},
    }
    lines = [json.dumps(entry), json.dumps({"command": "run", **entry}), json.dumps(rollouts)]
    (tmp_path / "run_log.jsonl").write_text("\n".join(lines) + "\n")
    text = runs_section(tmp_path)
    row = "| fig3+fig4 | 2026-12-15 | 5.0 min | 2 | 95% | 20,000 | 0123456789ab |"
    assert text.count(f"| run {row}") == 2  # an entry without "command" is a run (older logs)
    assert "| rollouts |  | 2026-12-15 | 1.5 min | 1 | - | - | 0123456789ab |" in text
    assert "| all |  |  | 11.5 min |" in text
    assert "on Test CPU, 2 CPUs, Linux-test" in text
    assert "over 100%" not in text
    # a share over 100% (an old log's count of a resumed job) is no share: "-" and a note
    over = [{**entry, "utilisation": 1.0 + 1e-9}, {**entry, "utilisation": 1.0}]
    (tmp_path / "run_log.jsonl").write_text("\n".join(json.dumps(e) for e in over) + "\n")
    text = runs_section(tmp_path)
    assert "| 5.0 min | 2 | - | 20,000 |" in text and "| 5.0 min | 2 | 100% | 20,000 |" in text
    assert 'Busy "-": the logged share was over 100%' in text
    (tmp_path / "run_log.jsonl").write_text("\n".join(lines) + "\n")
    readme = tmp_path / "README.md"
    readme.write_text("intro\n<!-- timing:start -->\nold\n<!-- timing:end -->\nend\n")
    assert update_readme(tmp_path, readme) == ["timing"]
    body = readme.read_text()
    assert "old" not in body and f"| run {row}" in body and "Test CPU, 2 CPUs" in body


def test_the_run_log_keeps_the_runs_that_made_the_jobs(tmp_path: Path) -> None:
    """Entries at a commit no finished job trained at (a log carried over from an earlier
    run of the store) and runs that trained and copied nothing are left out; a commit seen
    only in a resumed job's earlier segment counts."""
    resumed = "e" * 40
    write_job(
        tmp_path,
        "fig3",
        "PAMDP/UAVNav-v0",
        "HER-PDQN",
        [0, 1],
        success=lambda s, e: 0.5,
        extra_manifest={
            "git": {"commit": CLEAN, "dirty": False},
            "segments": [{"git": {"commit": resumed}}, {"git": {"commit": CLEAN}}],
        },
    )

    def entry(commit: str, ran: int, copied: int = 0, **extra: object) -> dict:
        git = {"commit": commit, "dirty": False}
        return {"command": "run", "git": git, "ran": ran, "copied": copied, **extra}

    log = [
        entry("a" * 40, ran=5, experiments="old"),  # another store's commit
        entry(resumed, ran=1, experiments="first"),  # the resumed job's first segment
        entry(CLEAN, ran=0, experiments="nothing"),  # every job already done
        entry(CLEAN, ran=0, copied=1, experiments="copied"),  # copied one: kept
        entry(CLEAN, ran=1, experiments="last"),
        {"command": "rollouts", "git": {"commit": CLEAN}, "experiments": "rollouts"},
        {"command": "rollouts", "git": {"commit": "a" * 40}, "experiments": "old rollouts"},
    ]
    (tmp_path / "run_log.jsonl").write_text("\n".join(json.dumps(e) for e in log) + "\n")
    kept = [e["experiments"] for e in run_log(tmp_path)]
    assert kept == ["first", "copied", "last", "rollouts"]


def test_generated_outputs_do_not_make_the_code_dirty(tmp_path: Path) -> None:
    """In a throwaway repository: rewriting results/, paper_figures/output/ or README.md (what
    make reproduce writes) keeps the tree clean; any other tracked change makes it dirty, in
    whatever folder the check runs."""
    import subprocess

    from benchmark.store import GENERATED_PATHS, git_commit

    def git(*args: str) -> None:
        subprocess.run(["git", *args], cwd=tmp_path, check=True, capture_output=True)

    files = [*(f"{p}/x.md" if "." not in p else p for p in GENERATED_PATHS), "code/a.py"]
    for name in files:
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text("v1\n")
    git("init", "-q")
    git("add", ".")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "-m", "init")
    assert git_commit(tmp_path)["dirty"] is False
    for name in files[:-1]:
        (tmp_path / name).write_text("v2\n")
    (tmp_path / "results" / "new.csv").write_text("untracked\n")
    assert git_commit(tmp_path)["dirty"] is False
    assert git_commit(tmp_path / "results")["dirty"] is False
    (tmp_path / "code" / "a.py").write_text("v2\n")
    assert git_commit(tmp_path)["dirty"] is True
    assert git_commit(tmp_path / "results")["dirty"] is True
