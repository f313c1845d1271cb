"""How far an unfinished job has trained, read from its checkpoint (``benchmark status
--progress``): the episode it resumes from, the env steps of its least-advanced member when
the budget is in env steps, the training time so far, its last evaluation, and the time left
at the mean rate so far (an extrapolation: episodes grow as agents learn).

Loading a checkpoint unpickles the whole training state (replays included, hundreds of MB
for a large one), so this is asked for, never done by plain ``status``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from benchmark.checkpoint import CHECKPOINT_FILE, CheckpointPlan
from benchmark.jobs import Job
from benchmark.store import ResultsStore


def _hours(seconds: float) -> str:
    return f"{seconds / 3600:.2f} h"


def progress_text(state: Any, loop: dict[str, Any]) -> str:
    """One line for a checkpoint's training state (``benchmark.loop``'s progress record) under
    the job's ``loop`` config."""
    episodes, max_steps = int(loop["episodes"]), loop.get("max_env_steps")
    done = int(state.next_episode)
    trained = float(state.wall[-1]) if state.wall else 0.0
    parts = [f"episode {done:,} of {episodes:,}"]
    if max_steps is not None:
        steps = int(np.min(state.trainer.collected))
        parts.append(f"env steps {steps:,} of {int(max_steps):,} (its least member)")
        share = steps / int(max_steps)
    else:
        share = done / episodes
    parts.append(f"{_hours(trained)} trained")
    if state.eval_rows:
        last = state.eval_rows[-1]
        parts.append(
            f"last evaluation after episode {int(np.max(last['episode'])):,}: mean success "
            f"{float(np.mean(last['success_rate'])):.3f}"
        )
    if 0.0 < share < 1.0:
        parts.append(f"about {_hours(trained * (1.0 - share) / share)} more at its rate so far")
    return ", ".join(parts)


def job_progress(store: ResultsStore, job: Job) -> str | None:
    """The progress line of ``job``'s checkpoint; None without one (a checkpoint that cannot
    be used is said so, as the run would say it)."""
    path = store.job_dir(job) / CHECKPOINT_FILE
    if not path.is_file():
        return None
    state = CheckpointPlan(path, job.hash).load()
    if state is None:
        return "its checkpoint cannot be used: the job starts over"
    return progress_text(state, job.config["loop"])
