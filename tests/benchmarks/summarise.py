"""Print throughput and ratios from one pytest-benchmark JSON file (``make bench``).

Every benchmark that records ``extra_info["env_steps_per_call"]`` gets a row with its median
call time and env steps per second; ratios are taken between rows of the same run, which is
what is comparable on a shared, noisy machine.

    python tests/benchmarks/summarise.py .benchmarks/latest.json
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def summarise(path: Path) -> str:
    data = json.loads(path.read_text())
    rows = []
    for bench in data["benchmarks"]:
        per_call = bench.get("extra_info", {}).get("env_steps_per_call")
        if per_call is None:
            continue
        median = bench["stats"]["median"]
        rows.append((bench["group"] or "", bench["name"], per_call, median, per_call / median))
    lines_train = _training_rows(data)
    if not rows and not lines_train:
        return "no benchmark with extra_info['env_steps_per_call'] or ['seeds'] in " + str(path)
    base = {}
    for group, name, per_call, _, rate in rows:
        if per_call == 1 and "single" in name:
            base.setdefault(group, rate)
    lines = [
        f"Env throughput from {path} (medians; ratios against the single env of the same run)",
        "",
        "| benchmark | env steps per call | median per call | env steps/s | vs single env |",
        "| --- | ---: | ---: | ---: | ---: |",
    ]
    for group, name, per_call, median, rate in rows:
        ref = base.get(group)
        ratio = f"{rate / ref:.1f}x" if ref else "-"
        lines.append(f"| `{name}` | {per_call} | {median * 1e6:,.0f} µs | {rate:,.0f} | {ratio} |")
    return "\n".join(lines + lines_train)


REFERENCE_MS = 150.0  # a public HER-PDQN implementation per training episode (DESIGN sec. 9)


def _training_rows(data: dict) -> list[str]:
    rows = []
    for bench in data["benchmarks"]:
        seeds = bench.get("extra_info", {}).get("seeds")
        if seeds:
            rows.append((bench["group"] or "", bench["name"], seeds, bench["stats"]["median"]))
    if not rows:
        return []
    single = {group: median for group, _, seeds, median in rows if seeds == 1}
    lines = [
        "",
        "Training episode cost (medians; per seed = median / population)",
        "",
        "| benchmark | population | median per episode | per seed | per-seed vs population 1 "
        f"| {REFERENCE_MS:.0f} ms reference / per seed |",
        "| --- | ---: | ---: | ---: | ---: | ---: |",
    ]
    for group, name, seeds, median in rows:
        per_seed = median / seeds
        ref = single.get(group)
        ratio = f"{per_seed / ref:.2f}x" if ref else "-"
        lines.append(
            f"| `{name}` | {seeds} | {median * 1e3:,.0f} ms | {per_seed * 1e3:,.1f} ms | {ratio} "
            f"| {REFERENCE_MS / (per_seed * 1e3):.2f} |"
        )
    return lines


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: python tests/benchmarks/summarise.py BENCHMARK_JSON")
    target = Path(sys.argv[1])
    if not target.is_file():
        sys.exit(f"error: {target} does not exist; run `make bench` first")
    print(summarise(target))
