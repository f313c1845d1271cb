"""The generated entries of docs/performance.md, rendered from the measurement files committed
in ``tools/perf/records/``.

An entry is a TOML file there that names one data file beside it and says what the data
cannot: a title, whether the machine was otherwise idle and how that is known, and the
commands that were typed. Date, commit and machine come from the data file itself:

- ``.json``: a pytest-benchmark file (``make bench`` writes ``.benchmarks/latest.json``): one
  row per benchmark (median, IQR, rounds), then the tables ``make bench`` prints from it
  (``tools/perf/summarise.py``: ratios between rows of the same run);
- ``.jsonl``: rows of ``results/run_log.jsonl`` (one per ``benchmark run`` or ``rollouts``):
  one row per command with its wall time, workers, the workers' busy share and seed-episodes.

An entry prints the date of its measurement, never the time of day; entries run newest first.

    .venv/bin/python -m tools.perf.perf_log            # print; exit 1 if the doc is stale
    .venv/bin/python -m tools.perf.perf_log --write    # rewrite the section of the doc
    .venv/bin/python -m tools.perf.perf_log add .benchmarks/latest.json --title "make bench" \\
        --idle yes --idle-source "nothing else ran" --typed "make bench"

``add`` copies a data file into ``tools/perf/records/`` and writes its TOML (for
``results/run_log.jsonl``, ``--commit`` keeps the rows of a commit; repeat it for a run
that spans commits of one training code); commit both, then
``--write``. ``tests/tools/test_perf_log.py`` checks that the committed section equals the
rendering.

Record file (every key but ``notes`` required)::

    title = "make bench"                    # what was measured
    data = "2026-12-17-f1db1d7-bench.json"  # the data file, in the same folder
    idle = true                             # nothing else was running on the machine
    idle_source = "how that is known"
    typed = ["make bench"]                  # the commands that produced the data file
    notes = "findings, in Markdown"         # optional
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tools.perf.summarise import summarise_data
from tools.sections import write_or_check

ROOT = Path(__file__).resolve().parents[2]
RECORDS = Path(__file__).resolve().parent / "records"
DOC = ROOT / "docs" / "performance.md"
SECTION = "perf-log"
DATE_RE = re.compile(r"^\d{4}-\d{2}-\d{2}")
KEYS = {"title": str, "data": str, "idle": bool, "idle_source": str, "typed": list, "notes": str}
OPTIONAL = {"notes"}


@dataclass(frozen=True)
class Record:
    """One entry: its TOML file and what the TOML says."""

    path: Path
    title: str
    data: str
    idle: bool
    idle_source: str
    typed: tuple[str, ...]
    notes: str = ""

    @property
    def data_path(self) -> Path:
        return self.path.parent / self.data


def load_record(path: Path) -> Record:
    """Read and check one record file: known keys only, each of its type, the data file
    present beside it and of a known kind."""
    try:
        raw = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: not valid TOML: {exc}") from None
    unknown = sorted(set(raw) - set(KEYS))
    if unknown:
        raise ValueError(f"{path}: unknown key(s) {unknown}; allowed: {sorted(KEYS)}")
    for key, kind in KEYS.items():
        if key not in raw:
            if key in OPTIONAL:
                continue
            raise ValueError(f"{path}: missing key {key!r}")
        if not isinstance(raw[key], kind):
            raise ValueError(f"{path}: {key} must be a {kind.__name__}, got {raw[key]!r}")
    typed = raw["typed"]
    if not typed or not all(isinstance(c, str) and c for c in typed):
        raise ValueError(f"{path}: typed must list at least one command")
    record = Record(
        path=path,
        title=raw["title"],
        data=raw["data"],
        idle=raw["idle"],
        idle_source=raw["idle_source"],
        typed=tuple(typed),
        notes=raw.get("notes", ""),
    )
    if record.data_path.suffix not in (".json", ".jsonl"):
        raise ValueError(f"{path}: data must be a .json (pytest-benchmark) or .jsonl (run log)")
    if not record.data_path.is_file():
        raise ValueError(f"{path}: data file {record.data_path} does not exist")
    return record


def load_records(folder: Path = RECORDS) -> list[Record]:
    return [load_record(p) for p in sorted(folder.glob("*.toml"))]


def _date(stamp: str, where: str) -> str:
    """The date of an ISO timestamp (its time of day is dropped)."""
    if not isinstance(stamp, str) or not DATE_RE.match(stamp):
        raise ValueError(f"{where}: expected an ISO date or timestamp, got {stamp!r}")
    return stamp[:10]


def _run_log_rows(path: Path) -> list[dict[str, Any]]:
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    if not rows:
        raise ValueError(f"{path}: no rows")
    return rows


def _span(dates: list[str]) -> str:
    lo, hi = min(dates), max(dates)
    return lo if lo == hi else f"{lo} to {hi}"


def _commit(commit: str | None, dirty: bool | None) -> str:
    return f"`{str(commit or 'unknown')[:12]}`" + (" (dirty tree)" if dirty else "")


def _seconds(value: float) -> str:
    if value < 1e-3:
        return f"{value * 1e6:,.1f} µs"
    if value < 1:
        return f"{value * 1e3:,.2f} ms"
    return f"{value:,.2f} s"


def _shown(path: Path) -> str:
    """``path`` relative to the repository root, when it is inside it."""
    try:
        return path.resolve().relative_to(ROOT).as_posix()
    except ValueError:
        return path.as_posix()


def _header(record: Record, date: str, commits: list[str], machines: list[str]) -> list[str]:
    shown = _shown(record.data_path)
    return [
        f"### {date}: {record.title}",
        "",
        f"- commit: {', '.join(dict.fromkeys(commits))}",
        f"- machine: {'; '.join(dict.fromkeys(machines))}",
        f"- idle: {'yes' if record.idle else 'no'} ({record.idle_source})",
        f"- typed: {'; '.join(f'`{c}`' for c in record.typed)}",
        f"- data: [`{shown}`](../{shown})",
    ]


def _footer(record: Record) -> list[str]:
    return ["", record.notes.strip()] if record.notes.strip() else []


def render_run_log(record: Record) -> str:
    """An entry from rows of ``results/run_log.jsonl``: one row per ``benchmark run`` or
    ``rollouts`` with the command that gives its numbers, then their sum."""
    rows = _run_log_rows(record.data_path)
    where = str(record.data_path)
    date = _span([_date(r.get("started"), where) for r in rows])
    gits = [r.get("git") or {} for r in rows]
    commits = [_commit(git.get("commit"), git.get("dirty")) for git in gits]
    machines = [
        f"{r.get('cpu_model', 'unknown CPU')}, {r.get('cpu_count', '?')} CPUs, "
        f"{r.get('platform', 'unknown platform')}"
        for r in rows
    ]
    lines = _header(record, date, commits, machines)
    lines += [
        "",
        "| command that gives the row | wall time | workers | workers busy "
        "| seed-episodes trained | jobs trained / copied / skipped |",
        "| --- | ---: | ---: | ---: | ---: | ---: |",
    ]
    for r in rows:
        is_run = r.get("command", "run") == "run"
        if is_run:
            command = f"python -m benchmark run {' '.join(r['experiments'].split('+'))}"
            if r.get("workers"):
                command += f" --workers {r['workers']}"
            busy = f"{100 * r['utilisation']:.1f}%"
            trained = f"{r['seed_episodes_trained']:,}"
            jobs = f"{r['ran']} / {r['copied']} / {r['skipped']}"
        else:
            command = f"python -m benchmark {r['command']}"
            busy = trained = jobs = "-"
        lines.append(
            f"| `{command}` | {r['wall_s'] / 60:.1f} min ({r['wall_s']:,.1f} s) "
            f"| {r.get('workers', 1)} | {busy} | {trained} | {jobs} |"
        )
    total = sum(r["wall_s"] for r in rows)
    lines.append(f"| all rows (their sum) | {total / 60:.1f} min ({total:,.1f} s) | | | | |")
    return "\n".join(lines + _footer(record))


def _machine_info(data: dict[str, Any]) -> str:
    info = data.get("machine_info") or {}
    cpu = info.get("cpu") or {}
    model = cpu.get("brand_raw") or info.get("processor") or "unknown CPU"
    return (
        f"{model}, {cpu.get('count', '?')} CPUs, {info.get('system', '?')} "
        f"{info.get('release', '?')}, Python {info.get('python_version', '?')}"
    )


def render_benchmark(record: Record) -> str:
    """An entry from a pytest-benchmark JSON file: every benchmark's median, IQR and rounds,
    then the tables ``make bench`` prints from the same file."""
    where = str(record.data_path)
    data = json.loads(record.data_path.read_text())
    if not isinstance(data.get("benchmarks"), list) or not data["benchmarks"]:
        raise ValueError(f"{where}: no benchmarks (not a pytest-benchmark JSON file?)")
    info = data.get("commit_info") or {}
    lines = _header(
        record,
        _date(data.get("datetime"), where),
        [_commit(info.get("id"), info.get("dirty"))],
        [_machine_info(data)],
    )
    lines += [
        "- every number: `make bench` (all benchmarks in one process, in turn); one benchmark "
        "alone: `.venv/bin/python -m pytest -p no:xdist --benchmark-only '<benchmark>'`",
        "",
        "| benchmark | median | IQR | rounds |",
        "| --- | ---: | ---: | ---: |",
    ]
    for bench in data["benchmarks"]:
        stats = bench["stats"]
        lines.append(
            f"| `{bench['fullname']}` | {_seconds(stats['median'])} | {_seconds(stats['iqr'])} "
            f"| {stats['rounds']} |"
        )
    lines += [
        "",
        "The tables `make bench` prints from this file (`tools/perf/summarise.py`):",
        "",
        summarise_data(data, f"`{_shown(record.data_path)}`"),
    ]
    return "\n".join(lines + _footer(record))


def _entry_date(record: Record) -> str:
    where = str(record.data_path)
    if record.data_path.suffix == ".json":
        return _date(json.loads(record.data_path.read_text()).get("datetime"), where)
    return max(_date(r.get("started"), where) for r in _run_log_rows(record.data_path))


def render(folder: Path = RECORDS) -> str:
    """Every entry of ``folder``, newest first (by date, then by file name)."""
    records = sorted(load_records(folder), key=lambda r: r.path.name)
    records.sort(key=_entry_date, reverse=True)
    intro = (
        "Generated by `.venv/bin/python -m tools.perf.perf_log --write` from "
        "`tools/perf/records/`; do not edit by hand."
    )
    entries = [
        render_benchmark(r) if r.data_path.suffix == ".json" else render_run_log(r) for r in records
    ]
    return "\n\n".join([intro, *entries])


def _slug(text: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")[:40] or "entry"


def _toml(value: Any) -> str:
    """A TOML value for a string, bool or list of strings (JSON's string escapes are TOML's)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list):
        return "[" + ", ".join(json.dumps(v) for v in value) + "]"
    return json.dumps(value)


def add(
    data: Path,
    title: str,
    idle: bool,
    idle_source: str,
    typed: list[str],
    notes: str = "",
    commits: Sequence[str] = (),
    folder: Path = RECORDS,
) -> Path:
    """Copy ``data`` into ``folder`` as a new record (for a run log, only the rows whose
    commit starts with one of ``commits``, when any is given) and write its TOML; returns the
    TOML's path."""
    if data.suffix == ".json":
        content = json.loads(data.read_text())
        date = _date(content.get("datetime"), str(data))
        sha = str((content.get("commit_info") or {}).get("id") or "unknown")
        text = data.read_text()
    elif data.suffix == ".jsonl":
        if isinstance(commits, str):  # one prefix, not its characters
            commits = [commits]
        rows = [
            r
            for r in _run_log_rows(data)
            if not commits or str((r.get("git") or {}).get("commit", "")).startswith(tuple(commits))
        ]
        if not rows:
            raise ValueError(f"{data}: no rows of commit {' or '.join(commits)}")
        date = min(_date(r.get("started"), str(data)) for r in rows)
        sha = str((rows[0].get("git") or {}).get("commit") or "unknown")
        text = "".join(json.dumps(r, sort_keys=True) + "\n" for r in rows)
    else:
        raise ValueError(f"{data}: expected a pytest-benchmark .json or a run log .jsonl")
    stem = f"{date}-{sha[:7]}-{_slug(title)}"
    target = folder / f"{stem}{data.suffix}"
    toml = folder / f"{stem}.toml"
    if target.exists() or toml.exists():
        raise ValueError(f"{toml} already exists; give another --title")
    fields: dict[str, Any] = {
        "title": title,
        "data": target.name,
        "idle": idle,
        "idle_source": idle_source,
        "typed": typed,
    }
    if notes:
        fields["notes"] = notes
    folder.mkdir(parents=True, exist_ok=True)
    target.write_text(text)
    toml.write_text("".join(f"{key} = {_toml(value)}\n" for key, value in fields.items()))
    load_record(toml)
    return toml


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--write", action="store_true", help=f"rewrite the section of {DOC}")
    sub = parser.add_subparsers(dest="action")
    new = sub.add_parser("add", help="record a data file as a new entry")
    new.add_argument("data", type=Path, help="pytest-benchmark .json or run log .jsonl")
    new.add_argument("--title", required=True)
    new.add_argument("--idle", required=True, choices=("yes", "no"))
    new.add_argument("--idle-source", required=True, help="how idleness is known")
    new.add_argument("--typed", required=True, action="append", help="a command typed")
    new.add_argument("--notes", default="")
    new.add_argument(
        "--commit",
        action="append",
        default=[],
        help="run log: keep only the rows of this commit (prefix; repeatable)",
    )
    args = parser.parse_args(argv)
    if args.action == "add":
        try:
            toml = add(
                args.data,
                args.title,
                args.idle == "yes",
                args.idle_source,
                args.typed,
                args.notes,
                args.commit,
            )
        except (OSError, ValueError) as exc:
            sys.exit(f"error: {exc}")
        print(f"wrote {_shown(toml)}; run `python -m tools.perf.perf_log --write` next")
        return 0
    try:
        body = render()
    except (OSError, ValueError) as exc:
        sys.exit(f"error: {exc}")
    return write_or_check(DOC, SECTION, body, args.write)


if __name__ == "__main__":
    sys.exit(main())
