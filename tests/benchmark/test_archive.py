"""The job archive (benchmark/archive.py): finished jobs copied out of a store, restored into an
empty one with the same bytes and no training, and refused when they did not train at clean
commits, fail their checksums, or would overwrite another result."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.benchmark.test_runner import TWO_JOBS, _cli, _write


def _trained(tmp_path: Path, name: str = "r1", episodes: int = 3) -> tuple[Path, Path]:
    """The two-job experiment trained into a store; its manifests marked as trained at a clean
    commit, as `make reproduce --require-clean` leaves them (the test's own tree may be dirty;
    manifest.json is not among the checksummed files)."""
    exp = _write(tmp_path / "two.toml", TWO_JOBS.format(episodes=episodes, updates=1))
    store = tmp_path / name
    proc = _cli("run", str(exp), "--results", str(store), "--workers", "1", "--no-progress")
    assert proc.returncode == 0, proc.stderr
    for path in store.glob("runs/two/*/*/*/manifest.json"):
        _set_git(path, dirty=False)
    return exp, store


def _set_git(manifest_path: Path, dirty: bool | None, segment: int | None = None) -> None:
    manifest = json.loads(manifest_path.read_text())
    state = {"commit": "0" * 40, "dirty": dirty}
    manifest["git"] = {"commit": "0" * 40, "dirty": False}
    for i, seg in enumerate(manifest.get("segments") or []):
        seg["git"] = state if i == segment else {"commit": "0" * 40, "dirty": False}
    if segment is None:
        manifest["git"] = state
    manifest_path.write_text(json.dumps(manifest))


def _job_files(store: Path) -> dict[str, bytes]:
    return {
        p.parent.name + "/" + p.name: p.read_bytes()
        for p in sorted(store.glob("runs/*/*/*/*/*"))
        if p.name in ("train.csv", "eval.csv", "policy.pt", "config.json")
    }


def test_archived_jobs_restore_into_an_empty_store_without_training(tmp_path: Path) -> None:
    exp, store = _trained(tmp_path)
    archive = tmp_path / "archive"
    proc = _cli("archive", "--results", str(store), "--to", str(archive))
    assert proc.returncode == 0, proc.stderr
    assert "archived 2 jobs" in proc.stdout
    hashes = sorted(p.name for p in archive.iterdir())
    assert hashes == sorted(p.parent.name for p in store.glob("runs/two/*/*/*/DONE"))
    assert sorted(p.name for p in (archive / hashes[0]).iterdir()) == sorted(
        ["config.json", "manifest.json", "train.csv", "eval.csv", "timing.csv", "policy.pt"]
    )

    fresh = tmp_path / "r2"
    run = ("run", str(exp), "--results", str(fresh), "--workers", "1", "--no-progress")
    proc = _cli(*run, "--restore", str(archive))
    assert proc.returncode == 0, proc.stderr
    assert "ran 0" in proc.stdout and "restored 2" in proc.stdout
    assert _job_files(fresh) == _job_files(store)
    for done in fresh.glob("runs/two/*/*/*/DONE"):
        manifest = json.loads((done.parent / "manifest.json").read_text())
        assert manifest["restored_from"] == str(archive / done.parent.name)
        assert manifest["git"] == {"commit": "0" * 40, "dirty": False}  # where it trained
    verify = _cli("status", str(exp), "--results", str(fresh), "--verify")
    assert verify.returncode == 0 and "done   2" in verify.stdout, verify.stdout

    again = _cli("archive", "--results", str(store), "--to", str(archive))
    assert again.returncode == 0 and "archived 0 jobs" in again.stdout
    assert "2 already there" in again.stdout


def test_a_changed_config_is_a_new_job_and_trains(tmp_path: Path) -> None:
    _, store = _trained(tmp_path)
    archive = tmp_path / "archive"
    assert _cli("archive", "--results", str(store), "--to", str(archive)).returncode == 0
    other = _write(tmp_path / "four.toml", TWO_JOBS.format(episodes=4, updates=1))
    proc = _cli(
        "run", str(other), "--results", str(tmp_path / "r2"), "--workers", "1", "--no-progress",
        "--restore", str(archive),
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "ran 2" in proc.stdout and "restored 0" in proc.stdout


@pytest.mark.parametrize("segment", [None, 0])
@pytest.mark.parametrize("dirty", [True, None])
def test_a_job_not_trained_at_a_clean_commit_is_not_archived(
    tmp_path: Path, segment: int | None, dirty: bool | None
) -> None:
    _, store = _trained(tmp_path)
    manifest = sorted(store.glob("runs/two/*/*/*/manifest.json"))[0]
    _set_git(manifest, dirty=dirty, segment=segment)
    archive = tmp_path / "archive"
    proc = _cli("archive", "--results", str(store), "--to", str(archive))
    assert proc.returncode == 2
    where = "finished at" if segment is None else "segment 0 at"
    assert str(manifest.parent) in proc.stderr and where in proc.stderr
    assert "clean commits" in proc.stderr
    assert not archive.exists()  # nothing half-written: the clean job is not archived either


def test_a_job_failing_its_checksums_is_not_archived(tmp_path: Path) -> None:
    _, store = _trained(tmp_path)
    train = sorted(store.glob("runs/two/*/*/*/train.csv"))[0]
    train.write_bytes(train.read_bytes()[:-5])
    proc = _cli("archive", "--results", str(store), "--to", str(tmp_path / "archive"))
    assert proc.returncode == 2 and "train.csv changed since it was written" in proc.stderr
    assert not (tmp_path / "archive").exists()


def test_a_tampered_archive_is_refused_before_anything_runs(tmp_path: Path) -> None:
    exp, store = _trained(tmp_path)
    archive = tmp_path / "archive"
    assert _cli("archive", "--results", str(store), "--to", str(archive)).returncode == 0
    eval_csv = sorted(archive.glob("*/eval.csv"))[0]
    eval_csv.write_text(eval_csv.read_text().replace("0.", "1.", 1))
    fresh = tmp_path / "r2"
    proc = _cli(
        "run", str(exp), "--results", str(fresh), "--workers", "1", "--restore", str(archive)
    )
    assert proc.returncode == 2
    assert f"{eval_csv.parent}: archived job not restored: eval.csv changed" in proc.stderr
    assert not list(fresh.glob("runs/**/DONE"))


def test_an_archive_holding_another_result_for_a_job_is_not_overwritten(tmp_path: Path) -> None:
    _, store = _trained(tmp_path)
    archive = tmp_path / "archive"
    assert _cli("archive", "--results", str(store), "--to", str(archive)).returncode == 0
    policy = sorted(archive.glob("*/policy.pt"))[0]
    policy.write_bytes(b"another result")
    proc = _cli("archive", "--results", str(store), "--to", str(archive))
    assert proc.returncode == 2 and "holds other files for this job" in proc.stderr
    assert policy.read_bytes() == b"another result"


def test_archive_of_nothing_or_of_an_unknown_experiment_is_an_error(tmp_path: Path) -> None:
    empty = _cli("archive", "--results", str(tmp_path / "none"), "--to", str(tmp_path / "a"))
    assert empty.returncode == 2 and "no finished jobs" in empty.stderr
    unknown = _cli("archive", "nosuch", "--results", str(tmp_path), "--to", str(tmp_path / "a"))
    assert unknown.returncode == 2 and "unknown experiment 'nosuch'" in unknown.stderr
    assert not (tmp_path / "a").exists()


@pytest.mark.parametrize("dirty", [False, True])
def test_run_archive_keeps_each_job_it_trains_at_a_clean_commit(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    dirty: bool,
) -> None:
    """``run --archive`` copies each job it trained into the archive once it is done; from a
    dirty tree it warns, leaves the job out and still finishes the run."""
    import benchmark.store
    from benchmark.__main__ import main

    state = {"commit": "0" * 40, "dirty": dirty}
    monkeypatch.setattr(benchmark.store, "git_commit", lambda cwd=None: state)
    exp = _write(tmp_path / "two.toml", TWO_JOBS.format(episodes=3, updates=1))
    archive, store = tmp_path / "archive", tmp_path / "r"
    code = main(
        ["run", str(exp), "--results", str(store), "--workers", "1", "--no-progress",
         "--archive", str(archive)]
    )  # fmt: skip
    assert code == 0
    trained = sorted(p.parent.name for p in store.glob("runs/two/*/*/*/DONE"))
    assert len(trained) == 2
    err = capsys.readouterr().err
    if dirty:
        assert not list(archive.glob("*/manifest.json"))
        assert err.count("not archived") == 2 and "clean commits" in err
    else:
        assert sorted(p.name for p in archive.iterdir()) == trained
        for job in trained:
            (folder,) = store.glob(f"runs/two/*/*/{job}")
            assert (archive / job / "train.csv").read_bytes() == (folder / "train.csv").read_bytes()
        assert "not archived" not in err
