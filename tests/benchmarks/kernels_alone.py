"""The measurements behind docs/ci.md's "Denormals" and "Where the rest goes": how many of
Adam's moments are denormal after a number of episodes without the flush, what the
elementwise kernels of a gradient step cost alone on the step's shapes (to set beside their
cost inside the step, ``profile_episode.py --operators``), and how steady the machine is.

    .venv/bin/python tests/benchmarks/kernels_alone.py
"""

from __future__ import annotations

import argparse
import contextlib
import statistics
import time
from collections.abc import Callable

import torch

import algorithms
import algorithms.off_policy
from algorithms.base import OffPolicyConfig
from algorithms.her import HERConfig
from benchmark.loop import LoopConfig, Trainer


def _median_us(fn: Callable[[], object], calls: int = 200) -> float:
    for _ in range(10):
        fn()
    times = []
    for _ in range(calls):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e6 * statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=25, help="HER-PDQN episodes, S = 10")
    args = parser.parse_args()
    if args.episodes < 1:
        parser.error("--episodes must be >= 1")
    torch.set_num_threads(1)

    loop = LoopConfig(episodes=1, updates_per_episode=40, eval_goals=1)
    trainer = Trainer(
        "PAMDP/UAVNav-v0",
        algorithms.REGISTRY["pdqn"],
        OffPolicyConfig(her=HERConfig("future", 4)),
        list(range(10)),
        loop,
    )
    flush = algorithms.off_policy.denormals_flushed
    algorithms.off_policy.denormals_flushed = contextlib.nullcontext  # what they become unflushed
    for episode in range(args.episodes):
        trainer.train_episode(episode)
    algorithms.off_policy.denormals_flushed = flush
    tiny = torch.finfo(torch.float32).tiny
    print(f"Adam first moments below {tiny:.3g} (denormal) after {args.episodes} episodes:")
    for name, opt in trainer.agent.optimisers().items():
        m = opt.exp_avg
        share = float(((m != 0) & (m.abs() < tiny)).float().mean())
        print(f"  {name}: {share:.3f} of {m.numel()} entries")
    trainer.close()

    n = 100_000
    param, num, den = torch.randn(n), torch.randn(n) * 1e-3, torch.rand(n) + 1e-3
    num_denormal = torch.full((n,), 1e-40)
    print("Kernels alone, in cache (median of 200 calls):")
    print(
        f"  addcdiv_ on {n} floats: {_median_us(lambda: param.addcdiv_(num, den, value=-1e-4)):.0f}"
        f" µs; with a denormal operand: "
        f"{_median_us(lambda: param.addcdiv_(num_denormal, den, value=-1e-4)):.0f} µs"
    )
    grad, out = torch.randn(10, 128, 128), torch.randn(10, 128, 128).relu_()
    backward = torch.ops.aten.threshold_backward
    cost = _median_us(lambda: backward(grad, out, 0.0))
    print(f"  threshold_backward [10, 128, 128]: {cost:.0f} µs")
    bias = torch.randn(10, 1, 128)
    target = torch.empty(10, 128, 128)
    print(
        f"  bias broadcast into [10, 128, 128]: "
        f"{_median_us(lambda: target.copy_(bias.expand(10, 128, 128))):.0f} µs"
    )
    a, b = torch.randn(10, 128, 128), torch.randn(10, 128, 64)
    samples = []
    for _ in range(12):
        t0 = time.perf_counter()
        for _ in range(400):
            torch.bmm(a, b)
        samples.append(1e6 * (time.perf_counter() - t0) / 400)
        time.sleep(0.5)
    print(
        f"Steadiness: bmm [10,128,128] x [10,128,64], 400 calls every 0.5 s, 12 times: "
        f"{min(samples):.0f}-{max(samples):.0f} µs per call"
    )


if __name__ == "__main__":
    main()
