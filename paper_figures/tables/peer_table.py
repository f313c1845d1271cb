"""The comparison with the public HER + P-DQN code on its tasks:
``<results>/tables/peer.{md,csv}``, only if the store has its imported results or our runs on
its tasks (:mod:`paper_figures.verdicts.peer_comparison`), and with experiment ``peer_her``'s
runs a section that locates a disagreement one difference at a time, also as
``peer_differences.csv`` (:mod:`paper_figures.verdicts.peer_differences`)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from paper_figures.data import metrics
from paper_figures.data.formatting import (
    csv_text,
    fmt,
    fmt_difference,
    fmt_episode,
    markdown_table,
    write_text,
)
from paper_figures.data.load import Results
from paper_figures.verdicts.peer_comparison import (
    CONVERGE_FRACTION,
    RULE,
    SOURCE,
    TASKS,
    PeerRow,
    Side,
    has_peer_runs,
    peer_rows,
)
from paper_figures.verdicts.peer_differences import (
    GROUPS,
    DifferenceGroup,
    DifferenceRow,
    describe,
    difference_rows,
    finding,
    run_label,
)

PEER_COLUMNS = [
    "task", "env", "algorithm", "measure", "theirs_seeds", "theirs_mean", "theirs_iqm",
    "theirs_iqm_low", "theirs_iqm_high", "ours_seeds", "ours_mean", "ours_iqm", "ours_iqm_low",
    "ours_iqm_high", "difference", "difference_low", "difference_high", "verdict",
    "theirs_converged_episode", "ours_converged_episode", "theirs_missing", "ours_missing",
]  # fmt: skip
PEER_HEADER = [
    "task",
    "algorithm",
    f"theirs ({SOURCE}): seeds, mean, IQM [95% CI]",
    "ours: seeds, mean, IQM [95% CI]",
    "ours - theirs [95% CI]",
    "verdict",
    f"{CONVERGE_FRACTION} x final training success at episode: theirs / ours",
]
NO_PEER = (
    "No run on the public HER-MPDQN tasks in this results store: the comparison needs the "
    "imported results (python -m benchmark import her-mpdqn data/outside/her_mpdqn.csv) and "
    "experiments peer_moving and peer_catching."
)


def _side_cells(s: Side | str) -> str:
    if isinstance(s, str):
        return f"- ({s})"
    lo, hi = s.iqm[1], s.iqm[2]
    return f"{s.values.size}, {fmt(s.mean, 3)}, {fmt(s.iqm[0], 3)} [{fmt(lo, 3)}, {fmt(hi, 3)}]"


def _converged(s: Side | str) -> str:
    return "-" if isinstance(s, str) else fmt_episode(s.converged)


def display_rows(rows: Sequence[PeerRow]) -> list[list[str]]:
    return [
        [
            r.task.name,
            r.name,
            _side_cells(r.theirs),
            _side_cells(r.ours),
            fmt_difference(r.difference),
            f"**{r.verdict}**" if r.verdict != "-" else "-",
            f"{_converged(r.theirs)} / {_converged(r.ours)}",
        ]
        for r in rows
    ]


def _csv_side(s: Side | str) -> list[str]:
    if isinstance(s, str):
        return ["", "", "", "", ""]
    return [str(s.values.size), *(fmt(x, 4, "") for x in (s.mean, *s.iqm))]


def csv_rows(rows: Sequence[PeerRow]) -> list[list[str]]:
    out = []
    for r in rows:
        d = r.difference or (float("nan"),) * 3
        out.append(
            [r.task.name, r.task.env, r.name, r.task.measure, *_csv_side(r.theirs),
             *_csv_side(r.ours), *(fmt(x, 4, "") for x in d), r.verdict,
             fmt_episode(r.theirs.converged) if not isinstance(r.theirs, str) else "",
             fmt_episode(r.ours.converged) if not isinstance(r.ours, str) else "",
             r.theirs if isinstance(r.theirs, str) else "",
             r.ours if isinstance(r.ours, str) else ""]
        )  # fmt: skip
    return out


def peer_markdown(rows: Sequence[PeerRow]) -> str:
    measures = "; ".join(f"{t.name} task ({t.env}): {t.measure}" for t in TASKS)
    notes = (
        f"What is compared, per seed: {measures}. Theirs: the committed per-seed results of "
        f"{SOURCE} (No-human-is-limited/HER-MPDQN, imported from data/outside/her_mpdqn.csv; "
        "its seeds 0, 1, 20, 40, 60, 80, 100); ours: 10 seeds of experiments peer_moving and "
        "peer_catching, whose files list every setting and every difference from its scripts. "
        f"IQM with a 95% stratified-bootstrap interval ({metrics.REPS} resamples, "
        f"default_rng({metrics.BOOTSTRAP_SEED})). Verdict: {RULE.text}. The last column: the "
        f"first episode at which the seed-mean training success (its window: 10 episodes on "
        f"the simple task, 100 on the complex one) reaches {CONVERGE_FRACTION} x its last "
        "value (on the complex task, within the compared 3000 episodes)."
    )
    return markdown_table(PEER_HEADER, display_rows(rows)) + "\n" + notes + "\n"


DIFFERENCES_HEADER = [
    "run",
    "changes from ours",
    "seeds, mean, IQM [95% CI]",
    "run - ours [95% CI]",
    "run - theirs [95% CI]",
    "against theirs",
]
DIFFERENCES_COLUMNS = [
    "role", "label", "changes", "seeds", "mean", "iqm", "iqm_low", "iqm_high", "versus_ours",
    "versus_ours_low", "versus_ours_high", "versus_theirs", "versus_theirs_low",
    "versus_theirs_high", "verdict", "missing",
]  # fmt: skip


def differences_markdown(rows: Sequence[DifferenceRow], group: DifferenceGroup = GROUPS[0]) -> str:
    """A section of peer.md that locates a disagreement, one difference at a time."""
    table = [
        [
            run_label(r),
            r.role.what,
            _side_cells(r.run),
            fmt_difference(r.versus_ours),
            fmt_difference(r.versus_theirs),
            f"**{r.verdict}**" if r.verdict != "-" else "-",
        ]
        for r in rows
    ]
    what = (
        "with one of the public code's choices at a time, then all five"
        if group is GROUPS[0]
        else "with the choices that the HER-MP-DQN runs above single out"
    )
    notes = (
        f"Experiment peer_her: our {group.algorithm} on the simple task at peer_moving's "
        f"budget and settings, {what} (benchmark/experiments/peer_her.toml says how each is "
        "read from its code). Measure, intervals and the verdict against theirs (its "
        f"{group.algorithm}, 7 seeds) as in the table above; run - ours is the same unpaired "
        "difference of per-seed means against the first row. A choice explains the gap when "
        "its run agrees with theirs and ours does not."
    )
    found = finding(list(rows), group)
    if found is not None:
        notes += f" Here, {describe(found)}."
    return (
        f"## Which difference matters ({group.algorithm}, simple task)\n\n"
        + markdown_table(DIFFERENCES_HEADER, table)
        + "\n"
        + notes
        + "\n"
    )


def differences_csv(rows: Sequence[DifferenceRow]) -> list[list[str]]:
    out = []
    for r in rows:
        ours = r.versus_ours or (float("nan"),) * 3
        theirs = r.versus_theirs or (float("nan"),) * 3
        out.append(
            [r.role.name, r.run.ref.label if not isinstance(r.run, str) else "", r.role.what,
             *_csv_side(r.run), *(fmt(x, 4, "") for x in (*ours, *theirs)), r.verdict,
             r.run if isinstance(r.run, str) else ""]
        )  # fmt: skip
    return out


def write_peer(results: Results, out_dir: Path) -> list[Path]:
    """``peer.{md,csv}`` if the store has runs on the public code's tasks (else nothing)."""
    if not has_peer_runs(results):
        return []
    rows = peer_rows(results)
    md = "# Against the public HER + P-DQN code on its tasks\n\n" + (
        peer_markdown(rows) if rows else NO_PEER + "\n"
    )
    written = [write_text(out_dir / "peer.csv", csv_text(PEER_COLUMNS, csv_rows(rows)))]
    differences: list[DifferenceRow] = []
    for group in GROUPS:
        rows_of_group = difference_rows(results, group)
        if rows_of_group:
            md += "\n" + differences_markdown(rows_of_group, group)
            differences += rows_of_group
    if differences:
        csv = csv_text(DIFFERENCES_COLUMNS, differences_csv(differences))
        written.append(write_text(out_dir / "peer_differences.csv", csv))
    return [write_text(out_dir / "peer.md", md), *written]
