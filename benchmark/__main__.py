"""Command line: ``python -m benchmark train ...`` trains one configuration and prints its result.

Example (the paper's HER-PDQN schedule, 10 seeds in one population)::

    python -m benchmark train --env PAMDP/UAVNav-v0 --algo pdqn --her future:4 \\
        --seeds 0-9 --episodes 200
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import typing
from typing import Any

import torch

import envs
from algorithms import REGISTRY, resolve
from algorithms.replay import HERConfig
from benchmark.loop import LoopConfig, train


def parse_seeds(text: str) -> list[int]:
    """``"0-9"``, ``"3"`` or ``"0,2,5-7"`` -> a list of distinct non-negative ints."""
    seeds: list[int] = []
    try:
        for part in text.split(","):
            lo, sep, hi = part.strip().partition("-")
            seeds.extend(range(int(lo), int(hi) + 1) if sep else [int(lo)])
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--seeds {text!r}: expected e.g. '0-9', '3' or '0,2,5-7'"
        ) from None
    if not seeds or min(seeds) < 0 or len(set(seeds)) != len(seeds):
        raise argparse.ArgumentTypeError(f"--seeds {text!r}: need distinct seeds >= 0")
    return seeds


def _convert(text: str, kind: Any, name: str) -> Any:
    origin = typing.get_origin(kind)
    if kind is bool:
        if text.lower() in ("true", "1", "yes"):
            return True
        if text.lower() in ("false", "0", "no"):
            return False
        raise ValueError(f"--set {name}={text!r}: expected true or false")
    if kind in (int, float, str):
        return kind(text)
    if origin is tuple:
        (item, *_) = typing.get_args(kind)
        return tuple(int(v) if item is int else float(v) for v in text.split(",") if v)
    if kind is HERConfig:
        return HERConfig.parse(text)
    raise ValueError(f"--set {name}: cannot set a field of type {kind} from the command line")


def build_config(config_cls: type, her: str | None, overrides: list[str]) -> Any:
    """The algorithm's config with ``--her`` and ``--set key=value`` applied; unknown keys
    raise ValueError naming the allowed ones."""
    fields = {f.name: f for f in dataclasses.fields(config_cls)}
    hints = typing.get_type_hints(config_cls)
    values: dict[str, Any] = {}
    if her is not None:
        if "her" not in fields:
            raise ValueError(f"--her: {config_cls.__name__} has no HER (allowed: {sorted(fields)})")
        values["her"] = HERConfig.parse(her)
    for item in overrides:
        name, sep, text = item.partition("=")
        if not sep:
            raise ValueError(f"--set {item!r}: expected key=value")
        if name not in fields:
            raise ValueError(
                f"--set {name}: unknown field of {config_cls.__name__}; allowed: {sorted(fields)}"
            )
        try:
            values[name] = _convert(text, hints[name], name)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"--set {name}={text!r}: {exc}") from exc
    return config_cls(**values)


def cmd_train(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    if args.env not in envs.ENV_IDS:
        raise ValueError(f"unknown env {args.env!r}; registered: {sorted(envs.ENV_IDS)}")
    torch.set_num_threads(args.threads)
    algo_cls = resolve(args.algo)
    config = build_config(algo_cls.Config, args.her, args.set)
    loop = LoopConfig(
        episodes=args.episodes,
        updates_per_episode=args.updates,
        eval_every=args.eval_every,
        eval_goals=args.eval_goals,
    )
    label = f"{args.algo}" + (f" her={config.her.to_spec()}" if hasattr(config, "her") else "")
    with tqdm(total=args.episodes, desc=f"{label} on {args.env}", unit="episode") as bar:
        result = train(args.env, algo_cls, config, args.seeds, loop, lambda _: bar.update(1))
    ev = result.evaluation
    last = ev["episode"] == ev["episode"].max()
    wall = result.wall_s / len(args.seeds)
    print(f"\n{label} on {args.env}: {args.episodes} episodes, seeds {args.seeds}")
    # Members train in one process, so each seed's share of the wall time is the same.
    print(f"{'seed':>6} {'success':>8} {'steps':>7} {'wall_s':>7} {'diverged':>9}")
    for seed, rate, steps, div in zip(
        ev["seed"][last],
        ev["success_rate"][last],
        ev["mean_steps"][last],
        result.diverged,
        strict=True,
    ):
        steps_text = "-" if math.isnan(steps) else f"{steps:.1f}"
        print(f"{seed:>6} {rate:>8.3f} {steps_text:>7} {wall:>7.1f} {bool(div)!s:>9}")
    ok = ~result.diverged
    rates = ev["success_rate"][last][ok]
    print(
        f"mean over {ok.sum()} non-diverged seeds: success {rates.mean():.3f} "
        f"(std {rates.std():.3f}); wall {result.wall_s:.1f} s in all, {wall:.1f} s per seed"
    )
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmark", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    t = sub.add_parser("train", help="train one configuration and print its result")
    t.add_argument("--env", default="PAMDP/UAVNav-v0", help=f"one of {sorted(envs.ENV_IDS)}")
    t.add_argument(
        "--algo", default="pdqn", help=f"one of {sorted(REGISTRY)} or package.module:Class"
    )
    t.add_argument("--her", default=None, help="HER as strategy:m, e.g. future:4, or none")
    t.add_argument("--seeds", type=parse_seeds, default=parse_seeds("0-9"))
    t.add_argument("--episodes", type=int, default=200)
    t.add_argument("--updates", type=int, default=40, help="gradient steps per episode (M)")
    t.add_argument("--eval-every", type=int, default=10)
    t.add_argument("--eval-goals", type=int, default=100)
    t.add_argument("--threads", type=int, default=1, help="torch threads")
    t.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override an algorithm hyperparameter (repeatable)",
    )
    args = parser.parse_args(argv)
    try:
        return cmd_train(args)
    except (ValueError, TypeError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
