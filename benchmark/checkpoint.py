"""Checkpoints inside a job: a long job resumes from its last checkpoint, not from its start
(docs/results.md, "Checkpoints").

A job is one population trained as one unit, and the runner resumes whole jobs: a job killed
half-way trains again from episode 0. For a job of many CPU-hours (the published protocols on
Platform and Goal) that may mean it never finishes. So the training loop
(:func:`benchmark.loop.train`) pickles its whole state, the :class:`~benchmark.loop.Trainer`
(agent, optimisers, replay buffers, env copies, evaluators and every random generator) with
the rows written so far, into the job's folder every ``every_s`` seconds of training, and a
new run of the job starts from that file. It is written with ``torch.save``, whose pickler
keeps tensors that share storage sharing it (a population's parameters are views of one
flat tensor its optimiser steps; plain ``pickle`` would copy each view apart and the
resumed networks would stop learning). The numbers do not depend on where a job was
stopped: a resumed job writes ``train.csv``, ``eval.csv`` and ``policy.pt`` byte for byte as
an uninterrupted one (tests/benchmark/test_checkpoint.py); only ``timing.csv``'s wall times
carry the pause.

The file is the job's own, written and read on the machine that trains it: it is a pickle,
so loading it can run code, and it is never shared or committed (``results/runs/`` is not
in git, and the store deletes it when the job is done). It names the job's hash; a file of
another job, an unreadable one or one of another format is not used (the job starts over,
with a warning). State that cannot be pickled (an outside env holding a live handle) turns
checkpoints off for that job with a warning; the job itself trains as before.
"""

from __future__ import annotations

import os
import pickle
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch

CHECKPOINT_FILE = "checkpoint.pkl"
FORMAT = 1
"""Bump when the pickled state's layout changes: older files are then not used."""
DEFAULT_EVERY_S = 600.0
"""Seconds of training between two checkpoints (``benchmark run --checkpoint-every``)."""


@dataclass
class CheckpointPlan:
    """Where a job keeps its checkpoint and how often it writes it."""

    path: Path
    job: str
    """The job's hash: a checkpoint names it, and a file of another job is not used."""
    every_s: float = DEFAULT_EVERY_S
    segment: dict[str, Any] = field(default_factory=dict)
    """What the driver knows about this run of the job (its git commit), recorded with the
    episode it starts from in the manifest's ``segments``."""
    _last: float | None = field(default=None, repr=False)
    """When the last checkpoint was written (or the first :meth:`due` was asked)."""
    _off: bool = field(default=False, repr=False)

    def __post_init__(self) -> None:
        self.path = Path(self.path)
        if not self.every_s > 0:
            raise ValueError(f"every_s must be > 0 seconds, got {self.every_s!r}")

    def due(self) -> bool:
        """Whether ``every_s`` seconds have passed since the last write (or the first ask:
        the clock starts in the process that trains)."""
        now = time.monotonic()
        if self._last is None:
            self._last = now
        return not self._off and now - self._last >= self.every_s

    def save(self, state: Any) -> None:
        """Pickle ``state`` to :attr:`path` atomically (a killed write leaves the previous
        checkpoint); on state that cannot be pickled, warn and write no more checkpoints."""
        tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")
        payload = {"format": FORMAT, "job": self.job, "state": state}
        try:
            torch.save(payload, tmp)
        except (pickle.PicklingError, TypeError, AttributeError) as exc:
            tmp.unlink(missing_ok=True)
            self._off = True
            print(
                f"warning: job {self.job}: its training state cannot be pickled "
                f"({type(exc).__name__}: {exc}); it trains on without checkpoints",
                file=sys.stderr,
            )
            return
        os.replace(tmp, self.path)
        self._last = time.monotonic()

    def load(self) -> Any | None:
        """The state of this job's checkpoint, or None (no file, or one that is not used:
        another job's, another format, unreadable; each with a warning)."""
        if not self.path.is_file():
            return None
        try:  # not weights_only: the state holds the job's own objects (see the module doc)
            payload = torch.load(self.path, map_location="cpu", weights_only=False)
        except Exception as exc:  # a damaged file: start over rather than fail the job
            reason = f"unreadable ({type(exc).__name__}: {exc})"
        else:
            if not isinstance(payload, dict) or payload.get("format") != FORMAT:
                reason = f"of another format (this code reads format {FORMAT})"
            elif payload.get("job") != self.job:
                reason = f"of job {payload.get('job')!r}"
            else:
                return payload["state"]
        print(f"warning: {self.path}: checkpoint {reason}; the job starts over", file=sys.stderr)
        return None
