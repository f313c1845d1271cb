"""Text formatting shared by the tables, figures and report: numbers with fixed decimals,
env names, and markdown / CSV / TeX table text written byte for byte.

Deterministic: floats get fixed decimals (``-0`` written as ``0``), missing values a fixed
marker, and files are written as UTF-8 bytes exactly as given.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

NOT_REACHED = "not reached"
"""Episodes-to-threshold of a curve that never reaches it."""


def fmt(x: float, decimals: int, missing: str = "n/a") -> str:
    """``x`` with fixed ``decimals``; ``missing`` for NaN/inf; never ``-0.00``."""
    if x is None or not math.isfinite(float(x)):
        return missing
    text = f"{float(x):.{decimals}f}"
    if text.startswith("-") and float(text) == 0.0:
        text = text[1:]
    return text


def fmt_difference(d: tuple[float, float, float] | None) -> str:
    """A difference and its CI, ``(point, low, high)``, as ``+0.123 [0.050, 0.200]``; "-"
    for None."""
    if d is None:
        return "-"
    return f"{'+' if d[0] >= 0 else ''}{fmt(d[0], 3)} [{fmt(d[1], 3)}, {fmt(d[2], 3)}]"


def fmt_episode(x: float) -> str:
    """A training episode as an integer, :data:`NOT_REACHED` if infinite or NaN."""
    return NOT_REACHED if not math.isfinite(x) else str(int(x))


def fmt_m(x: Any) -> str:
    """A length in metres in the shortest form (``"10"``, ``"2.5"``); ``"?"`` if it is not
    a finite number."""
    try:
        value = float(x)
    except (TypeError, ValueError):
        return "?"
    return f"{value:g}" if math.isfinite(value) else "?"


def env_name(env: str) -> str:
    """``"PAMDP/UAVNav-v0"`` -> ``"UAVNav-v0"``."""
    return env.split("/", 1)[1] if env.startswith("PAMDP/") else env


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    def line(cells: Sequence[str]) -> str:
        return "| " + " | ".join(str(c).replace("|", "\\|") for c in cells) + " |"

    out = [line(header), "|" + "|".join("---" for _ in header) + "|"]
    out += [line(r) for r in rows]
    return "\n".join(out) + "\n"


def csv_text(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(rows)
    return buf.getvalue()


_TEX = {
    "\\": r"\textbackslash{}",
    "&": r"\&",
    "%": r"\%",
    "$": r"\$",
    "#": r"\#",
    "_": r"\_",
    "{": r"\{",
    "}": r"\}",
    "~": r"\textasciitilde{}",
    "^": r"\^{}",
}


def tex_escape(text: str) -> str:
    return "".join(_TEX.get(c, c) for c in str(text))


def write_text(path: Path, text: str) -> Path:
    """Write ``text`` as UTF-8 bytes (no newline translation), creating the folder."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(text.encode("utf-8"))
    return path
