"""Gradient steps run with denormal floats flushed to zero (docs/architecture.md section 9).

Some 20 episodes into a run of the paper's schedule, Adam's first moment of every weight whose
gradient has stopped (the weights into and out of a dead ReLU unit: 43% of the critic's entries
after 25 episodes on UAVNav-v0, ``tests/benchmarks/kernels_alone.py``) decays into the denormal
range, below 1.2e-38, where ``lerp_``, ``sqrt`` and ``addcdiv_`` run some 50x slower than on
normal floats; at 0.9 per step a moment of a few units in the last place rounds back to itself,
so it never reaches zero and the slowdown lasts the whole run. :meth:`OffPolicyAgent.update
<algorithms.off_policy.OffPolicyAgent.update>` therefore runs inside :func:`denormals_flushed`.

A denormal moment moves its weight by less than 1e-30 times the learning rate, far below the
last place of any weight, so the flush changes no recorded number: ``tests/test_denormals.py``
trains past the point where moments go denormal with and without it and compares every
metric and weight bit for bit. The flush is the CPU's per-thread mode (FTZ and DAZ); the
context manager restores the caller's mode on exit, so nothing outside a gradient step (and no
other library in the process) runs under it.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import torch


def flushes_denormals() -> bool:
    """Whether this thread treats denormal floats as zero (DAZ): a denormal times one is 0."""
    return bool((torch.tensor([1e-40], dtype=torch.float32) * 1.0).item() == 0.0)


@contextlib.contextmanager
def denormals_flushed() -> Iterator[None]:
    """Run the block with denormals flushed to zero in this thread, then restore the mode the
    thread had (where the CPU has no such mode, the block runs unchanged)."""
    before = flushes_denormals()
    torch.set_flush_denormal(True)
    try:
        yield
    finally:
        torch.set_flush_denormal(before)
