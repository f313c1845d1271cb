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
    if not rows:
        return "no benchmark with extra_info['env_steps_per_call'] in " + str(path)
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
    return "\n".join(lines)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: python tests/benchmarks/summarise.py BENCHMARK_JSON")
    target = Path(sys.argv[1])
    if not target.is_file():
        sys.exit(f"error: {target} does not exist; run `make bench` first")
    print(summarise(target))
