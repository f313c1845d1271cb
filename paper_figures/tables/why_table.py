"""``<results>/tables/why.md``: why each claim does or does not reproduce, written from the
computed claims (:mod:`paper_figures.verdicts.claims`) and ablations
(:mod:`paper_figures.verdicts.ablation_runs`) alone, so every number and every qualitative
word ("reproduced", "the CIs overlap", "holds under ...") follows the data when it changes.
The README's ``why`` section is this file without its title
(:mod:`paper_figures.report.readme`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from paper_figures.data.formatting import fmt, write_text
from paper_figures.data.load import Results
from paper_figures.data.tolerance import above, below
from paper_figures.verdicts.ablation_runs import AblationRow
from paper_figures.verdicts.claim_2 import CLAIM_2, LIMIT_NOTE
from paper_figures.verdicts.claim_3 import CLAIM_3, retention
from paper_figures.verdicts.claims import STATEMENTS
from paper_figures.verdicts.peer_differences import GROUPS, describe, difference_rows, finding
from paper_figures.verdicts.readings import READINGS, RELABELLED_SHARE
from paper_figures.verdicts.records import NOT_EVALUATED, Claim, Verdict, Where

TITLE = "Why each claim does or does not reproduce"


def _bullet(c: Claim) -> str:
    what = f"{c.reading.name}, {c.measure}" if c.reading in READINGS else str(c.measure)
    if c.where != Where.PAPER_ENV:
        what = f"{c.where}, {what}"
    if not c.has_data:
        return f"- {what}: **no data** ({c.measured.text})."
    line = f"- {what}: **{c.verdict}**: {c.decides}."
    if c.holds_under not in (NOT_EVALUATED, ""):
        line += f" Ablations: {c.holds_under}."
    return line


def _what(c: Claim) -> str:
    what = f"{c.reading.name} ({c.measure})" if c.reading in READINGS else str(c.measure)
    return what if c.where == Where.PAPER_ENV else f"{c.where}: {what}"


def _where_line(rows: Sequence[Claim]) -> list[str]:
    """What the evidence says in each place it comes from, if it comes from more than one."""
    places = [w for w in Where if any(c.where == w for c in rows)]
    if len(places) < 2:
        return []
    parts = []
    for w in places:
        here = [c for c in rows if c.where == w]
        verdicts = sorted({str(c.verdict) for c in here}, key=lambda v: (v == "no data", v))
        parts.append(f"{w}: {' / '.join(verdicts)}")
    return [f"- Where the evidence is: {'; '.join(parts)}."]


def _together(rows: Sequence[Claim]) -> list[str]:
    """What the places say together, for each measure of a claim on HER-MPDQN's task with our
    code: the same code on two tasks (the paper's, at the same reading), then the same task
    with two codes (its results)."""
    lines = []
    for ours in (c for c in rows if c.where == Where.PEER_OURS and c.has_data):
        paper = [
            c
            for c in rows
            if c.where == Where.PAPER_ENV
            and (c.reading, c.measure) == (ours.reading, ours.measure)
            and c.has_data
        ]
        theirs = [
            c
            for c in rows
            if c.where == Where.PEER_THEIRS and c.measure == ours.measure and c.has_data
        ]
        parts = []
        if paper:
            p = paper[0]
            parts.append(
                f"our code gives '{ours.verdict}' on both tasks"
                if p.verdict == ours.verdict
                else f"our code gives '{p.verdict}' on the paper's task and '{ours.verdict}' on "
                "HER-MPDQN's: the task (with its budget) changes the verdict"
            )
        if not theirs:
            parts.append(
                "HER-MPDQN's results have no data for it, so whether the code changes it is open"
            )
        elif theirs[0].verdict == ours.verdict:
            parts.append(f"its results give '{theirs[0].verdict}' too: the code does not change it")
        else:
            parts.append(
                f"its results give '{theirs[0].verdict}': on the same task, the code changes it"
            )
        lines.append(f"- Together, {ours.measure}: {'; '.join(parts)}.")
    return lines


def _peer_code(results: Results) -> list[str]:
    """Our code against HER-MPDQN's results on its simple task, and which of that code's
    choices explains a gap (experiment peer_her); nothing without those runs."""
    found = [
        f for group in GROUPS if (f := finding(difference_rows(results, group), group)) is not None
    ]
    if not found:
        return []
    return [
        "",
        "**HER-MPDQN's task, our code against its results** (final greedy success, run - "
        "theirs with its 95% CI; experiment peer_her, results/tables/peer.md):",
        "",
        *(f"- {describe(f)}." for f in found),
    ]


def _verdicts(rows: Sequence[Claim]) -> str:
    """``"Reproduces under sample time (...), does not under store time (...)"``."""
    yes = [_what(c) for c in rows if c.verdict == Verdict.REPRODUCED]
    no = [_what(c) for c in rows if c.verdict == Verdict.NOT_REPRODUCED]
    if not yes and not no:
        return "No verdict yet: its data is missing."
    parts = []
    if yes:
        parts.append("Reproduces under " + "; ".join(yes))
    if no:
        parts.append(("does not under " if yes else "Does not reproduce under ") + "; ".join(no))
    return ", ".join(parts) + "."


def _ablations(rows: Sequence[AblationRow]) -> list[str]:
    if not rows:
        return []
    differs, alike = [], []
    for row in rows:
        if row.difference is None:
            continue
        point, low, high = row.difference
        text = f"{row.setting} ({'+' if point >= 0 else ''}{fmt(point, 3)})"
        (differs if below(high, 0.0) or above(low, 0.0) else alike).append(text)
    out = ["", "**Ablations** (final success against defaults, 95% CI of the difference):", ""]
    if differs:
        out.append(f"- the CI excludes 0 (final success changes) under: {'; '.join(differs)};")
    if alike:
        out.append(f"- the CI includes 0 (no difference shown) under: {'; '.join(alike)}.")
    return out


def why_markdown(
    results: Results, claims: Sequence[Claim], ablations: Sequence[AblationRow]
) -> str:
    """The body of the why section (no title)."""
    lines: list[str] = []
    for statement in STATEMENTS:
        rows = [c for c in claims if c.statement == statement]
        lines += ["", f"**Claim {statement.id}: {statement.text}.** {_verdicts(rows)}", ""]
        lines += [_bullet(c) for c in rows]
        lines += _where_line(rows)
        lines += _together(rows)
        if statement == CLAIM_2:
            lines.append(f"- {LIMIT_NOTE}")
        if statement == CLAIM_3:
            by_key = {r.key: c for r, c in zip(READINGS, rows, strict=True)}
            lines += retention(results, by_key)
            lines.append(f"- {RELABELLED_SHARE}")
    lines += _peer_code(results)
    lines += _ablations(ablations)
    lines += ["", "Rules and the full measurements: results/tables/claims.md."]
    return "\n".join(lines).strip("\n") + "\n"


def write_why(
    results: Results, out_dir: Path, claims: Sequence[Claim], ablations: Sequence[AblationRow]
) -> list[Path]:
    text = f"# {TITLE}\n\n" + why_markdown(results, claims, ablations)
    return [write_text(out_dir / "why.md", text)]
