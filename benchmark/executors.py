"""Where jobs run (docs/architecture.md section 5). Every executor runs
:func:`benchmark.jobs.run_job` on a job's config and hands the
:class:`~benchmark.jobs.JobOutput` back to the driver, which
writes it; so Ray needs no shared filesystem.

- ``serial``: in the driver's process (``--workers 1``); simplest to debug.
- ``local``: a process pool (spawned, not forked: no inherited torch thread pools), one job
  per process, each process a population of seeds with one torch thread, so ``workers``
  processes use ``workers`` cores without fighting over them.
- ``ray``: each job a Ray task (``num_cpus=1``) on an existing cluster
  (``ray.init(address=...)``) or on a local Ray instance started for the run.

Each executor reports progress as (handle, seed-episodes done) events.
"""

from __future__ import annotations

import multiprocessing
import os
import queue as queue_mod
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any

from benchmark.checkpoint import CheckpointPlan
from benchmark.jobs import JobOutput, run_job

EXECUTORS = ("local", "ray")


def default_workers() -> int:
    """One worker per core this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


class Executor:
    name = "base"
    workers = 1
    on_progress: Callable[[int, int], None] | None = None
    """Called with (job key, seed-episodes) by executors that run in the driver's process."""

    def submit(
        self, key: int, config: dict[str, Any], checkpoint: CheckpointPlan | None = None
    ) -> Any:
        """Start the job; with ``checkpoint`` it resumes from and writes that checkpoint
        (executors whose workers share the driver's filesystem; Ray's do not use it)."""
        raise NotImplementedError

    def wait(self, handles: Iterable[Any], timeout: float) -> list[Any]:
        """The handles that finished (at most ``timeout`` seconds of waiting)."""
        raise NotImplementedError

    def result(self, handle: Any) -> JobOutput:
        """The job's output; raises the job's exception if it failed."""
        raise NotImplementedError

    def progress(self) -> list[tuple[int, int]]:
        """(job key, seed-episodes) events since the last call."""
        return []

    def close(self) -> None:
        return None


class _Done:
    """A finished in-process job, shaped like a future."""

    def __init__(self, output: JobOutput | None, error: BaseException | None) -> None:
        self.output, self.error = output, error


class SerialExecutor(Executor):
    """Runs each job in the driver's process when submitted."""

    name = "serial"

    def __init__(self) -> None:
        self._events: list[tuple[int, int]] = []

    def submit(
        self, key: int, config: dict[str, Any], checkpoint: CheckpointPlan | None = None
    ) -> _Done:
        def report(n: int) -> None:
            if self.on_progress is not None:
                self.on_progress(key, n)
            else:
                self._events.append((key, n))

        try:
            return _Done(run_job(config, report, checkpoint=checkpoint), None)
        except Exception as exc:  # reported by the runner like a worker's failure
            return _Done(None, exc)

    def wait(self, handles: Iterable[Any], timeout: float) -> list[Any]:
        return list(handles)

    def result(self, handle: _Done) -> JobOutput:
        if handle.error is not None:
            raise handle.error
        assert handle.output is not None
        return handle.output

    def progress(self) -> list[tuple[int, int]]:
        events, self._events = self._events, []
        return events


def _pool_worker(
    key: int, config: dict[str, Any], events: Any, checkpoint: CheckpointPlan | None
) -> JobOutput:
    return run_job(config, lambda n: events.put((key, n)), threads=1, checkpoint=checkpoint)


class LocalExecutor(Executor):
    """A pool of ``workers`` spawned processes."""

    name = "local"

    def __init__(self, workers: int) -> None:
        self.workers = workers
        ctx = multiprocessing.get_context("spawn")
        self._manager = ctx.Manager()
        self._events = self._manager.Queue()
        self._pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx)

    def submit(
        self, key: int, config: dict[str, Any], checkpoint: CheckpointPlan | None = None
    ) -> Future:
        return self._pool.submit(_pool_worker, key, config, self._events, checkpoint)

    def wait(self, handles: Iterable[Any], timeout: float) -> list[Any]:
        done, _ = wait(list(handles), timeout=timeout, return_when=FIRST_COMPLETED)
        return list(done)

    def result(self, handle: Future) -> JobOutput:
        return handle.result()

    def progress(self) -> list[tuple[int, int]]:
        events = []
        while True:
            try:
                events.append(self._events.get_nowait())
            except (queue_mod.Empty, EOFError, OSError):
                return events

    def close(self) -> None:
        self._pool.shutdown(wait=False, cancel_futures=True)
        self._manager.shutdown()


def _ray_worker(key: int, config: dict[str, Any], events: Any) -> JobOutput:
    return run_job(config, lambda n: events.put_nowait((key, n)), threads=1)


class RayExecutor(Executor):
    """Jobs as Ray tasks; outputs come back to the driver through the object store."""

    name = "ray"

    def __init__(self, address: str | None, workers: int | None = None) -> None:
        try:
            import ray
            from ray.util.queue import Queue
        except ImportError:
            raise RuntimeError(
                "--executor ray needs Ray: pip install -e '.[ray]' (or pip install ray)"
            ) from None
        self._ray = ray
        self._started = not ray.is_initialized()
        if self._started:
            kwargs: dict[str, Any] = {"address": address, "include_dashboard": False}
            if address is None:
                kwargs["num_cpus"] = workers or default_workers()
            ray.init(**kwargs, log_to_driver=False)
        self.workers = workers or max(1, int(ray.cluster_resources().get("CPU", 1)))
        self._events = Queue()
        self._task = ray.remote(num_cpus=1)(_ray_worker)

    def submit(
        self, key: int, config: dict[str, Any], checkpoint: CheckpointPlan | None = None
    ) -> Any:
        # A Ray worker may be another machine: no shared folder for a checkpoint.
        return self._task.remote(key, config, self._events)

    def wait(self, handles: Iterable[Any], timeout: float) -> list[Any]:
        refs = list(handles)
        done, _ = self._ray.wait(refs, num_returns=1, timeout=timeout)
        return done

    def result(self, handle: Any) -> JobOutput:
        return self._ray.get(handle)

    def progress(self) -> list[tuple[int, int]]:
        events = []
        while not self._events.empty():
            try:
                events.append(self._events.get_nowait())
            except Exception:  # ray.util.queue.Empty
                break
        return events

    def close(self) -> None:
        if self._started:
            self._ray.shutdown()


def make_executor(name: str, workers: int | None, address: str | None = None) -> Executor:
    if name == "local":
        n = workers or default_workers()
        return SerialExecutor() if n == 1 else LocalExecutor(n)
    if name == "ray":
        return RayExecutor(address, workers)
    raise ValueError(f"unknown executor {name!r}; allowed: {list(EXECUTORS)}")
