"""``benchmark status --progress`` (benchmark/job_progress.py): an unfinished job's line read
from its checkpoint, against the state the checkpoint holds; a budget in env steps counts
the least-advanced member; no line without a checkpoint, a plain warning for one that is
another job's."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import torch

from benchmark import experiments
from benchmark.checkpoint import CHECKPOINT_FILE, CheckpointPlan
from benchmark.job_progress import job_progress, progress_text
from benchmark.jobs import Job
from benchmark.store import ResultsStore
from tests.benchmark.test_checkpoint import _cli, _config, _stopped_at


def _job(tmp_path: Path, *args: str) -> Job:
    _config(tmp_path, *args)  # writes exp_<algo>.toml
    (job,) = experiments.load(str(tmp_path / f"exp_{args[1] if args else 'pdqn'}.toml")).jobs()
    return job


def _interrupt(store: ResultsStore, job: Job, after: int) -> object:
    folder = store.job_dir(job)
    folder.mkdir(parents=True)
    plan = CheckpointPlan(folder / CHECKPOINT_FILE, job.hash, every_s=1e-9)
    _stopped_at(job.config, plan, after=after)
    return torch.load(plan.path, weights_only=False)["state"]


def test_the_line_is_the_checkpoints_state(tmp_path: Path) -> None:
    store = ResultsStore(tmp_path / "results")
    job = _job(tmp_path)  # 10 episodes, an evaluation every 4
    assert job_progress(store, job) is None  # no checkpoint, no line
    state = _interrupt(store, job, after=6)  # saved after episode 5
    line = job_progress(store, job)
    assert line is not None and line.startswith("episode 5 of 10, ")
    success = float(np.mean(state.eval_rows[-1]["success_rate"]))
    assert f"last evaluation after episode 4: mean success {success:.3f}" in line
    assert "env steps" not in line  # its budget is in episodes
    # The hours come from the state's wall times: set them to 90 minutes for episode 5.
    path = store.job_dir(job) / CHECKPOINT_FILE
    payload = torch.load(path, weights_only=False)
    payload["state"].wall[-1] = 5400.0
    torch.save(payload, path)
    line = job_progress(store, job)
    assert "1.50 h trained" in line and line.endswith("about 1.50 h more at its rate so far")


def _state(episode: int, wall_s: float, collected=(0,), success=(0.25, 0.75)):
    row = {"episode": np.array([episode - 1] * 2), "success_rate": np.array(success)}
    trainer = SimpleNamespace(collected=np.array(collected))
    rows = [row] if episode else []  # the first evaluation comes after episode 0's
    return SimpleNamespace(next_episode=episode, wall=[wall_s], eval_rows=rows, trainer=trainer)


def test_the_time_left_at_the_rate_so_far() -> None:
    line = progress_text(_state(500, 1800.0), {"episodes": 2000})
    assert line == (
        "episode 500 of 2,000, 0.50 h trained, last evaluation after episode 499: mean success "
        "0.500, about 1.50 h more at its rate so far"
    )
    steps = progress_text(
        _state(40, 3600.0, collected=(5000, 3000)), {"episodes": 10**6, "max_env_steps": 10_000}
    )  # 30% of the steps of its least member: 0.7 / 0.3 of an hour more
    assert "env steps 3,000 of 10,000 (its least member), 1.00 h trained" in steps
    assert steps.endswith("about 2.33 h more at its rate so far")
    start = progress_text(_state(0, 0.0), {"episodes": 10})  # nothing to go on yet
    assert start == "episode 0 of 10, 0.00 h trained"
    last = progress_text(_state(10, 3600.0), {"episodes": 10})  # all done: no time left
    assert last.endswith("mean success 0.500") and "more" not in last


def test_a_budget_in_env_steps_counts_the_least_member(tmp_path: Path) -> None:
    store = ResultsStore(tmp_path / "results")
    job = _job(tmp_path, "PAMDP/Platform-v0", "mpdqn", "none")
    loop = {**job.config["loop"], "max_env_steps": 10_000, "updates_per_step": 1.0}
    job = dataclasses.replace(job, config={**job.config, "loop": loop})
    state = _interrupt(store, job, after=6)
    least = int(np.min(state.trainer.collected))
    assert least < int(np.max(state.trainer.collected))  # its two members differ
    assert f"env steps {least:,} of 10,000 (its least member)" in job_progress(store, job)


def test_another_jobs_checkpoint_is_named_and_the_cli_prints_the_line(tmp_path: Path) -> None:
    store = ResultsStore(tmp_path / "results")
    job = _job(tmp_path)
    _interrupt(store, job, after=6)
    out = _cli("status", str(tmp_path / "exp_pdqn.toml"), "--results", str(store.root),
               "--progress")  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert f"    interrupted {job.describe()}: episode 5 of 10, " in out.stdout, out.stdout
    other = dataclasses.replace(job, config={**job.config, "seeds": [5, 6]})
    store.job_dir(other).mkdir(parents=True)
    (store.job_dir(job) / CHECKPOINT_FILE).rename(store.job_dir(other) / CHECKPOINT_FILE)
    assert job_progress(store, other) == "its checkpoint cannot be used: the job starts over"
