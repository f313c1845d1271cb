"""A job: one (experiment, env, algorithm config, seed group), trained as one population.

A job is identified by the hash of its resolved config (``config.json``: everything needed to
rerun it). :func:`run_job` trains it from that config alone and returns every output file as
bytes, so any executor (a local process, a Ray task on another machine) can run it and the
driver writes the results.
"""

from __future__ import annotations

import collections
import csv
import dataclasses
import hashlib
import io
import json
import os
import pickle
import platform
import re
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from benchmark.checkpoint import CheckpointPlan
from benchmark.config import job_parts
from benchmark.env_source import import_modules
from benchmark.loop import make_agent, train
from benchmark.provenance import code_identity

CONFIG_FORMAT = 1
"""Bump when the meaning of a config field changes: old results then get new hashes."""

TIMING_CSV = ("episode", "wall_s")
NAMING_KEYS = ("experiment", "label")
"""What names a job but does not decide its numbers: left out of its hash."""


def import_env_modules(config: dict[str, Any]) -> None:
    """Import the modules a job's env needs (``env_imports``: they register its id), in a
    worker as in the driver."""
    import_modules(config.get("env_imports") or [])


def _jsonable(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _jsonable(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def canonical_json(value: Any) -> str:
    return json.dumps(_jsonable(value), sort_keys=True, separators=(",", ":"))


def slug(text: str) -> str:
    """A path component for an env id or a run label ("PAMDP/UAVNav-v0" -> "UAVNav-v0")."""
    text = text.split("/", 1)[1] if text.startswith("PAMDP/") else text
    return re.sub(r"[^A-Za-z0-9_.=+-]+", "_", text).strip("_") or "_"


@dataclass(frozen=True)
class Job:
    """One unit of work; ``config`` is the resolved config written to ``config.json``."""

    experiment: str
    env: str
    label: str
    config: dict[str, Any]

    @classmethod
    def create(
        cls,
        experiment: str,
        env: str,
        label: str,
        algo: str,
        algo_config: Any,
        loop: Any,
        seeds: tuple[int, ...] | list[int],
        env_imports: tuple[str, ...] | list[str] = (),
    ) -> Job:
        """A job; its config records the code it runs (:mod:`benchmark.provenance`) and, when
        the env needs them, the modules to import first (``env_imports``)."""
        loop_dict = _jsonable(loop)
        config = {
            "format": CONFIG_FORMAT,
            "experiment": experiment,
            "label": label,
            "env": env,
            "env_options": loop_dict.pop("env_options"),
            "algo": algo,
            "algo_config": _jsonable(algo_config),
            "loop": loop_dict,
            "seeds": [int(s) for s in seeds],
            "code": code_identity(algo, env, env_imports),
        }
        if env_imports:
            config["env_imports"] = list(env_imports)
        return cls(experiment, env, label, config)

    @property
    def hash(self) -> str:
        """Hash of what determines the numbers (not the experiment name or label, so an
        identical job in two experiments has one hash)."""
        payload = {k: v for k, v in self.config.items() if k not in NAMING_KEYS}
        return hashlib.sha256(canonical_json(payload).encode()).hexdigest()[:16]

    @property
    def seeds(self) -> list[int]:
        return list(self.config["seeds"])

    @property
    def seed_episodes(self) -> int:
        return len(self.config["seeds"]) * int(self.config["loop"]["episodes"])

    def relpath(self) -> Path:
        return Path("runs", self.experiment, slug(self.env), slug(self.label), self.hash)

    def describe(self) -> str:
        seeds = self.config["seeds"]
        span = f"{seeds[0]}-{seeds[-1]}" if len(seeds) > 1 else f"{seeds[0]}"
        return f"{self.label} on {self.env} seeds {span}"


@dataclass
class JobOutput:
    """Everything a finished job writes, as bytes, plus its run facts for the manifest."""

    files: dict[str, bytes]
    started: str
    ended: str
    wall_s: float
    host: str
    pid: int
    torch_threads: int
    diverged: list[bool]
    segments: list[dict[str, Any]] = dataclasses.field(default_factory=list)
    """The runs the job took (``benchmark.loop.TrainResult.segments``): one, unless it
    resumed from a checkpoint; ``wall_s`` sums them."""


def _csv_bytes(columns: tuple[str, ...], data: dict[str, np.ndarray]) -> bytes:
    """Deterministic CSV: integers as integers, floats in shortest round-trip form."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(columns)
    n = len(data[columns[0]])
    cols = [np.asarray(data[c]) for c in columns]
    for i in range(n):
        writer.writerow(
            [str(int(c[i])) if c.dtype.kind in "iub" else repr(float(c[i])) for c in cols]
        )
    return out.getvalue().encode()


def _interned(value: Any) -> Any:
    """``value`` with every string interned, dicts and sequences rebuilt around them: pickle
    writes a string (or container) once and then refers back to it when it meets the same
    object again, so without this ``policy.pt``'s bytes would depend on which equal values
    happen to be one object (a job resumed from a checkpoint holds unpickled copies) and not
    on the values alone. Every container is rebuilt, so only strings and tensors repeat."""
    if type(value) is str:
        return sys.intern(value)
    if type(value) in (dict, collections.OrderedDict):
        return type(value)((_interned(k), _interned(v)) for k, v in value.items())
    if type(value) in (list, tuple):
        return type(value)(_interned(v) for v in value)
    return value


def run_job(
    config: dict[str, Any],
    progress: Callable[[int], None] | None = None,
    threads: int = 1,
    checkpoint: CheckpointPlan | None = None,
) -> JobOutput:
    """Train the job described by ``config`` (a ``config.json``) and return its files.
    ``progress(n)`` is called after every episode with the number of seeds trained. With
    ``checkpoint`` the job resumes from its checkpoint, if it has one, and writes one as it
    trains (:mod:`benchmark.checkpoint`); its files are the same either way."""
    import torch

    torch.set_num_threads(threads)
    import_env_modules(config)
    algo_cls, algo_config, loop = job_parts(config)
    seeds = list(config["seeds"])
    started = datetime.now(UTC).isoformat(timespec="seconds")
    t0 = time.perf_counter()

    def on_episode(episode: int) -> None:
        if progress is not None:
            progress(len(seeds))

    result = train(config["env"], algo_cls, algo_config, seeds, loop, on_episode, checkpoint)
    policy = io.BytesIO()
    blob = {
        "config": config,
        "algo_class": f"{algo_cls.__module__}:{algo_cls.__qualname__}",
        "state": result.agent.state_dict(),
    }
    torch.save(_interned(blob), policy)
    wall = result.episode_wall_s
    timing = {"episode": np.arange(len(wall)), "wall_s": np.round(wall, 3)}
    files = {
        "train.csv": _csv_bytes(tuple(result.train), result.train),
        "eval.csv": _csv_bytes(tuple(result.evaluation), result.evaluation),
        "timing.csv": _csv_bytes(TIMING_CSV, timing),
        "policy.pt": policy.getvalue(),
    }
    return JobOutput(
        files=files,
        started=started,
        ended=datetime.now(UTC).isoformat(timespec="seconds"),
        wall_s=round(result.segments[-1]["before_s"] + time.perf_counter() - t0, 3),
        host=platform.node(),
        pid=os.getpid(),
        torch_threads=torch.get_num_threads(),
        diverged=[bool(d) for d in result.diverged],
        segments=result.segments,
    )


def load_policy(path: str | Path) -> tuple[Any, dict[str, Any]]:
    """Rebuild a trained population from ``policy.pt`` for evaluation alone: returns the
    algorithm object (weights loaded) and the job's config."""
    import torch

    try:  # weights_only: tensors and plain types only, so loading runs no code
        blob = torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as exc:
        raise ValueError(
            f"{path}: refused to load: it holds more than tensors and plain values, and "
            f"unpickling it could run code ({str(exc).splitlines()[0]})"
        ) from None
    config = blob["config"]
    import_env_modules(config)
    algo_cls, algo_config, loop = job_parts(config)
    agent = make_agent(algo_cls, algo_config, config["env"], config["seeds"], loop.env_options)
    agent.load_state_dict(blob["state"])
    return agent, config
