"""Checkpoints inside a job (benchmark/checkpoint.py): a job stopped part-way resumes from its
checkpoint and writes the same files as an uninterrupted one, through the loop, through the
command line after SIGKILL, and for every kind of algorithm; files that are not this job's are
not used; state that cannot be pickled turns checkpoints off without failing the job."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch

from benchmark import experiments
from benchmark.checkpoint import CHECKPOINT_FILE, FORMAT, CheckpointPlan
from benchmark.jobs import run_job
from benchmark.runner import trained_here

EXPERIMENT = """
description = "checkpoint test"
envs = ["{env}"]
seeds = 2
episodes = {episodes}
[loop]
updates_per_episode = 3
eval_every = 4
eval_goals = 3
[[runs]]
label = "run"
algo = "{algo}"
{her}
[runs.params]
hidden = [16, 16]
{params}
"""

DETERMINISTIC = ("train.csv", "eval.csv", "policy.pt")
"""What a resumed job must write byte for byte (timing.csv carries the pause)."""


class Stop(Exception):
    """Raised from the progress callback: the job is killed there."""


def _config(
    tmp_path: Path,
    env: str = "PAMDP/UAVNav-v0",
    algo: str = "pdqn",
    her: str = "future:4",
    episodes: int = 10,
) -> dict:
    """One job of ``EXPERIMENT``: 2 seeds, small networks, an evaluation every 4 episodes."""
    params = "batch_size = 16" if algo in ("pdqn", "mpdqn", "paddpg") else ""
    text = EXPERIMENT.format(
        env=env, algo=algo, her=f'her = "{her}"' if her else "", params=params, episodes=episodes
    )
    if algo == "random":
        text = text.replace("[runs.params]\nhidden = [16, 16]\n", "")
    path = tmp_path / f"exp_{algo}.toml"
    path.write_text(text)
    (job,) = experiments.load(str(path)).jobs()
    return job.config


def _stopped_at(config: dict, plan: CheckpointPlan, after: int) -> None:
    """Train until ``after`` episodes are done, then stop as a kill would."""
    done = []

    def progress(n: int) -> None:
        done.append(n)
        if len(done) == after:
            raise Stop

    with pytest.raises(Stop):
        run_job(config, progress, checkpoint=plan)


@pytest.mark.parametrize(
    ("env", "algo", "her"),
    [
        ("PAMDP/UAVNav-v0", "pdqn", "future:4"),  # HER-PDQN: HER episodes and the replay
        ("PAMDP/Platform-v0", "mpdqn", "none"),  # a plain env, with per-step updates below
        ("PAMDP/Goal-v0", "paddpg", "none"),
        ("PAMDP/UAVNav-v0", "hppo", ""),  # on-policy: its rollout storage
        ("multi_uav_nav_v0", "pdqn", "none"),  # the multi-UAV env's columns
        ("PAMDP/UAVNav-v0", "random", ""),
    ],
)
def test_a_resumed_job_writes_the_files_of_an_uninterrupted_one(
    tmp_path: Path, env: str, algo: str, her: str
) -> None:
    config = _config(tmp_path, env, algo, her)
    if env == "PAMDP/Platform-v0":  # the update counters carry over too
        config["loop"].update(updates_per_step=1.0, learning_starts=8)
    reference = run_job(config)
    plan = CheckpointPlan(tmp_path / CHECKPOINT_FILE, "job", every_s=1e-9)
    _stopped_at(config, plan, after=6)
    assert plan.path.is_file()
    saved = torch.load(plan.path, weights_only=False)["state"]
    assert saved.next_episode == 5  # saved after episode 5 of 10
    resumed = run_job(config, checkpoint=CheckpointPlan(plan.path, "job", every_s=1e9))
    for name in DETERMINISTIC:
        assert resumed.files[name] == reference.files[name], name
    assert [s["from_episode"] for s in resumed.segments] == [0, 5]
    assert len(reference.segments) == 1 and reference.segments[0]["from_episode"] == 0
    # wall times keep rising across the pause: the second run adds to the first
    walls = [float(r.split(",")[1]) for r in resumed.files["timing.csv"].decode().split()[1:]]
    assert walls == sorted(walls) and len(walls) == 10


def test_resuming_reports_the_episodes_already_trained(tmp_path: Path) -> None:
    config = _config(tmp_path)
    plan = CheckpointPlan(tmp_path / CHECKPOINT_FILE, "job", every_s=1e-9)
    _stopped_at(config, plan, after=4)
    seen: list[int] = []
    out = run_job(config, seen.append, checkpoint=CheckpointPlan(plan.path, "job", every_s=1e9))
    assert seen == [2] * 10  # one call per episode of 2 seeds: the 3 restored, then 7
    # a runner's busy time counts this run only: wall_s less the first run's training
    before = out.segments[1]["before_s"]
    assert before > 0 and trained_here(out) == out.wall_s - before
    single = run_job(config)  # one run: all of its time
    assert trained_here(single) == single.wall_s


def test_no_checkpoint_written_before_its_interval(tmp_path: Path) -> None:
    config = _config(tmp_path)
    plan = CheckpointPlan(tmp_path / CHECKPOINT_FILE, "job", every_s=1e9)
    _stopped_at(config, plan, after=8)
    assert not plan.path.exists()


@pytest.mark.parametrize(
    ("payload", "why"),
    [
        ({"format": FORMAT, "job": "another", "state": None}, "of job 'another'"),
        ({"format": FORMAT + 1, "job": "job", "state": None}, "of another format"),
        (b"not a pickle", "unreadable"),
    ],
)
def test_a_checkpoint_that_is_not_this_jobs_is_not_used(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], payload: object, why: str
) -> None:
    config = _config(tmp_path, episodes=4)
    path = tmp_path / CHECKPOINT_FILE
    if isinstance(payload, bytes):
        path.write_bytes(payload)
    else:
        torch.save(payload, path)
    out = run_job(config, checkpoint=CheckpointPlan(path, "job", every_s=1e9))
    assert out.files["train.csv"] == run_job(config).files["train.csv"]
    assert [s["from_episode"] for s in out.segments] == [0]
    err = capsys.readouterr().err
    assert why in err and "the job starts over" in err and str(path) in err


def test_state_that_cannot_be_pickled_turns_checkpoints_off(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    plan = CheckpointPlan(tmp_path / CHECKPOINT_FILE, "job", every_s=1e-9)
    plan.save({"handle": lambda: None})  # a lambda cannot be pickled
    assert not plan.path.exists() and not list(tmp_path.glob(".*.tmp"))
    err = capsys.readouterr().err
    assert "job job: its training state cannot be pickled" in err and "without checkpoints" in err
    assert not plan.due()  # off for the rest of the job
    plan.save({"fine": 1})  # a later save still writes when asked directly
    assert plan.load() == {"fine": 1}


def test_every_s_must_be_positive() -> None:
    with pytest.raises(ValueError, match="every_s must be > 0"):
        CheckpointPlan(Path("x"), "job", every_s=0)


# ---------------------------------------------------------------------------- the command line
def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "benchmark", *args], capture_output=True, text=True, timeout=600
    )


def test_sigkill_then_resume_continues_from_the_checkpoint(tmp_path: Path) -> None:
    exp = tmp_path / "long.toml"
    exp.write_text(
        EXPERIMENT.format(
            env="PAMDP/UAVNav-v0", algo="pdqn", her='her = "future:4"', params="", episodes=60
        )
    )
    reference = tmp_path / "reference"
    assert _cli("run", str(exp), "--results", str(reference), "--workers", "1").returncode == 0
    killed = tmp_path / "killed"
    runner = subprocess.Popen(
        [
            *(sys.executable, "-m", "benchmark", "run", str(exp), "--results", str(killed)),
            *("--workers", "1", "--checkpoint-every", "0.05", "--no-progress"),
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 300
        while not list(killed.glob(f"runs/**/{CHECKPOINT_FILE}")):
            assert time.monotonic() < deadline and runner.poll() is None, "no checkpoint came"
            time.sleep(0.05)
        time.sleep(0.5)
        os.killpg(runner.pid, signal.SIGKILL)
    finally:
        runner.wait(timeout=30)
    assert not list(killed.glob("runs/**/DONE")), "the job finished before the kill"
    status = _cli("status", str(exp), "--results", str(killed), "-v")
    assert "(checkpointed 1: they resume from it)" in status.stdout, status.stdout
    assert "interrupted" in status.stdout and "(checkpoint: resumes from it)" in status.stdout
    resumed = _cli("run", str(exp), "--results", str(killed), "--no-progress")
    assert resumed.returncode == 0, resumed.stderr
    (folder,) = [p.parent for p in killed.glob("runs/**/DONE")]
    (ref,) = [p.parent for p in reference.glob("runs/**/DONE")]
    for name in DETERMINISTIC:
        assert (folder / name).read_bytes() == (ref / name).read_bytes(), name
    manifest = json.loads((folder / "manifest.json").read_text())
    starts = [s["from_episode"] for s in manifest["segments"]]
    assert len(starts) == 2 and starts[0] == 0 and 0 < starts[1] < 60
    assert all("git" in s and "host" in s for s in manifest["segments"])
    assert not (folder / CHECKPOINT_FILE).exists()  # removed once the job is done
    assert not list(killed.glob("runs/**/*.tmp"))


def test_checkpoint_every_refuses_a_bad_interval(tmp_path: Path) -> None:
    for bad in ("-1", "soon", "inf"):
        proc = _cli("run", "fig3", "--results", str(tmp_path / "r"), "--checkpoint-every", bad)
        assert proc.returncode != 0
        assert "expected a number of seconds >= 0" in proc.stderr and bad in proc.stderr
    assert not (tmp_path / "r").exists()
