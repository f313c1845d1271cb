"""What flushing denormals in gradient steps (algorithms.denormals) buys: the same training
episodes with and without it, interleaved in one process so both see the same machine
(docs/ci.md, "Profiling").

    .venv/bin/python tests/benchmarks/denormal_flush.py               # HER-PDQN, S = 10
    .venv/bin/python tests/benchmarks/denormal_flush.py --episodes 60 --population 1

Two identical trainers (same seeds) train episode by episode, A with the flush of
``OffPolicyAgent.update`` replaced by a no-op and B as shipped; the script prints
the median cost per seed of each over windows of episodes, the median of the per-episode
ratios B / A, and whether the two trainers' weights are still bitwise equal at the end.
"""

from __future__ import annotations

import argparse
import contextlib
import statistics
import time

import torch

import algorithms
import algorithms.off_policy
from algorithms.base import OffPolicyConfig
from algorithms.denormals import denormals_flushed
from algorithms.her import HERConfig
from benchmark.loop import LoopConfig, Trainer

WINDOW = 10


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--algo", default="pdqn", choices=sorted(algorithms.REGISTRY))
    parser.add_argument("--population", type=int, default=10)
    parser.add_argument("--episodes", type=int, default=50)
    args = parser.parse_args()
    if args.population < 1 or args.episodes < WINDOW:
        parser.error(f"--population must be >= 1 and --episodes >= {WINDOW}")

    torch.set_num_threads(1)
    loop = LoopConfig(episodes=1, updates_per_episode=40, eval_goals=1)
    seeds = list(range(args.population))
    config = OffPolicyConfig(her=HERConfig("future", 4))
    kept, flushed = (
        Trainer("PAMDP/UAVNav-v0", algorithms.REGISTRY[args.algo], config, seeds, loop)
        for _ in range(2)
    )
    times: list[tuple[float, float]] = []
    for episode in range(args.episodes):
        pair = []
        for trainer, flush in ((kept, False), (flushed, True)):
            algorithms.off_policy.denormals_flushed = (
                denormals_flushed if flush else contextlib.nullcontext
            )
            t0 = time.perf_counter()
            trainer.train_episode(episode)
            pair.append(time.perf_counter() - t0)
        times.append((pair[0], pair[1]))
    algorithms.off_policy.denormals_flushed = denormals_flushed

    s = args.population
    print(f"{args.algo}, population {s}, 1 torch thread; ms per seed per training episode")
    print("| episodes | denormals kept | flushed | flushed / kept (median of pairs) |")
    print("| --- | ---: | ---: | ---: |")
    for lo in range(0, args.episodes - WINDOW + 1, WINDOW):
        window = times[lo : lo + WINDOW]
        a = statistics.median(t[0] for t in window) * 1e3 / s
        b = statistics.median(t[1] for t in window) * 1e3 / s
        ratio = statistics.median(t[1] / t[0] for t in window)
        print(f"| {lo}-{lo + WINDOW - 1} | {a:.1f} | {b:.1f} | {ratio:.3f} |")
    same = all(
        torch.equal(p, q)
        for name in kept.agent.networks()
        for p, q in zip(
            kept.agent.networks()[name].parameters(),
            flushed.agent.networks()[name].parameters(),
            strict=True,
        )
    )
    print(f"weights bitwise equal after {args.episodes} episodes: {same}")
    kept.close()
    flushed.close()


if __name__ == "__main__":
    main()
