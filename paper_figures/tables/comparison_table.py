"""The suite's comparison table: every algorithm x every current env, one number each, with the
published value beside ours where one exists: ``<results>/tables/comparison.{md,csv}``, the
first table of the README's summary.

Rows are the roles of :data:`paper_figures.data.roles.COMPARE_ROLES`; columns the current envs
of :data:`COLUMNS`, each read from the experiment that trains it at its documented budget
(the superseded v0 obstacle envs are not columns: at 200 episodes every algorithm is at
random's level there). A cell is the final evaluation of the run with that role on that env:
mean ± std over its non-diverged seeds (ddof = 0, as ``summary.csv``) of the env's measure,
success rate on the goal envs and Goal, mean return on Platform (the share of the level covered,
as published). Beside it, the published mean ± std of the same algorithm, env and protocol
(``data/published/hybrid_benchmarks.csv``), and ``published.md`` has the verdicts. A cell
without its run says why: HER does not apply to the plain envs, or which experiment would
provide it. A run that trained less than its column's budget on its shortest seed (a shrunk
run) is drawn with "short" and that count, and without the published value. Written when the
store has a run of any comparison role.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from paper_figures.data.formatting import csv_text, env_name, fmt, markdown_table, write_text
from paper_figures.data.load import Results
from paper_figures.data.roles import COMPARE_ROLES, Role, has_role
from paper_figures.data.runs import role_run
from paper_figures.verdicts.published_comparison import (
    PROTOCOLS,
    Published,
    final_values,
    read_published,
    shortfall,
)


@dataclass(frozen=True)
class Column:
    env: str
    experiment: str
    """The experiment that trains every comparison role on this env."""
    metric: str
    """``success_rate`` or ``return`` (the evaluation's mean return)."""
    goal_env: bool
    """False for a plain env, where HER does not apply."""
    episodes: int | None = None
    """The experiment's budget in training episodes per seed ..."""
    env_steps: int | None = None
    """... or in env steps per seed (one of the two)."""
    outside_protocol: tuple[str, ...] = ()
    """Roles the column's experiment leaves out by design: not in the published protocol it
    runs (the discretised DQN is no baseline of HyAR's)."""

    @property
    def budget(self) -> str:
        if self.env_steps is not None:
            return f"{self.env_steps // 1000}k env steps"
        return f"{self.episodes} episodes"


COLUMNS = (
    Column("PAMDP/UAVNav-v0", "baselines", "success_rate", True, episodes=200),
    Column("PAMDP/UAVNavClutter-v0", "baselines", "success_rate", True, episodes=200),
    Column("PAMDP/UAVNavObstacles-v1", "baselines_v1", "success_rate", True, episodes=1000),
    Column("PAMDP/UAVNavWall-v1", "baselines_v1", "success_rate", True, episodes=1000),
    Column(
        "PAMDP/Platform-v0", "standard_hyar", "return", False, env_steps=200_000,
        outside_protocol=("compare.dqn",),
    ),
    Column(
        "PAMDP/Goal-v0", "standard_hyar", "success_rate", False, env_steps=300_000,
        outside_protocol=("compare.dqn",),
    ),
)  # fmt: skip
PUBLISHED_NAME = {
    "compare.pdqn": "P-DQN",
    "compare.mpdqn": "MP-DQN",
    "compare.paddpg": "PA-DDPG",
    "compare.hppo": "H-PPO",
}
"""The name a comparison role's algorithm has in the published tables."""
DISPLAY = {
    "compare.her_pdqn": "HER-PDQN",
    "compare.pdqn": "P-DQN",
    "compare.her_mpdqn": "HER-MP-DQN",
    "compare.mpdqn": "MP-DQN",
    "compare.her_dqn": "HER-DQN (discretised)",
    "compare.dqn": "DQN (discretised)",
    "compare.her_paddpg": "HER-PA-DDPG",
    "compare.paddpg": "PA-DDPG",
    "compare.hppo": "H-PPO",
    "compare.random": "Random",
}
NOT_APPLICABLE = ("HER does not apply", "not run: not in the published protocol")
"""How the cells that are empty by design begin (drawn n/a; a missing run is drawn -)."""
COMPARISON_COLUMNS = [
    "algorithm", "role", "env", "experiment", "metric", "seeds", "mean", "std",
    "published_mean", "published_std", "published_source", "missing", "short",
]  # fmt: skip


@dataclass(frozen=True)
class Cell:
    role: Role
    column: Column
    values: np.ndarray | None
    """float64 [seeds], the final evaluations; None when the run is missing."""
    published: Published | None
    missing: str
    short: str = ""
    """``"69 env steps of 200,000"`` when a seed trained short of the column's budget (a shrunk
    run): its number is shown but not set beside the published one."""


def _published(role: Role, column: Column, table: Sequence[Published]) -> Published | None:
    name = PUBLISHED_NAME.get(role.name)
    for entry in table:
        same = (entry.env, entry.algorithm, entry.metric) == (column.env, name, column.metric)
        if same and PROTOCOLS.get(entry.source) == column.experiment:
            return entry
    return None


def _cell(results: Results, role: Role, column: Column, table: Sequence[Published]) -> Cell:
    published = _published(role, column, table)
    if not column.goal_env and role.name.startswith("compare.her_"):
        return Cell(role, column, None, published, "HER does not apply: a plain env, no goals")
    if role.name in column.outside_protocol:
        why = f"not run: not in the published protocol of {column.experiment}"
        return Cell(role, column, None, published, why)
    ref = role_run(results, role, column.experiment, column.env)
    if ref is None:
        why = f"no run: experiment {column.experiment} provides it"
        return Cell(role, column, None, published, why)
    values = final_values(ref, column.metric)
    values = values[np.isfinite(values)]
    if values.size == 0:
        return Cell(role, column, None, published, f"{ref.name} has no final evaluation")
    short = shortfall(ref, column.env_steps, column.episodes)
    if short is None:
        return Cell(role, column, values, published, "")
    least, budget, unit = short
    return Cell(role, column, values, published, "", f"{least:,} {unit} of {budget:,}")


def comparison_cells(results: Results) -> list[list[Cell]]:
    """One list of cells per comparison role (rows), one cell per :data:`COLUMNS` entry."""
    table = read_published()
    return [[_cell(results, role, c, table) for c in COLUMNS] for role in COMPARE_ROLES]


def _text(cell: Cell) -> str:
    if cell.values is None:
        ours = "n/a" if cell.missing.startswith(NOT_APPLICABLE) else "-"
    else:
        ours = f"{fmt(float(cell.values.mean()), 2)} ± {fmt(float(cell.values.std()), 2)}"
    if cell.short:
        return f"{ours} (short: {cell.short})"
    p = cell.published
    if p is None:
        return ours
    spread = "" if p.std is None else f" ± {fmt(p.std, 2)}"
    return f"{ours} (published {fmt(p.mean, 2)}{spread})"


def comparison_markdown(rows: Sequence[Sequence[Cell]]) -> str:
    header = ["algorithm"] + [
        f"{env_name(c.env)} ({'return' if c.metric == 'return' else 'success'}, {c.budget})"
        for c in COLUMNS
    ]
    body = [[DISPLAY[row[0].role.name]] + [_text(c) for c in row] for row in rows]
    missing = sorted(
        {c.column.experiment for row in rows for c in row if c.missing.startswith("no run")}
    )
    sources = sorted({c.published.source for row in rows for c in row if c.published})
    counts = sorted({c.values.size for row in rows for c in row if c.values is not None})
    seeds = (
        f"{counts[0]} per run"
        if len(counts) == 1
        else "per cell in comparison.csv"
        if counts
        else "none yet"
    )
    notes = [
        f"Final evaluation, mean ± std over the non-diverged seeds ({seeds}). Columns: the "
        "current envs, each at the budget of the experiment that trains it ("
        + ", ".join(f"{env_name(c.env)}: `{c.experiment}`" for c in COLUMNS)
        + "). n/a: HER does not apply to a plain env (no goals), or the algorithm is not in "
        "the published protocol that column runs.",
    ]
    if sources:
        # a verdict needs our number beside the published one: only then is there one to link
        judged = any(c.published and c.values is not None for row in rows for c in row)
        where = "; the verdicts are in [published.md](published.md)." if judged else "."
        notes.append("Published: " + "; ".join(sources) + ", at the same protocol" + where)
    if any(c.short for row in rows for c in row):
        notes.append(
            "short: the run trained less than the column's budget on its shortest seed (a "
            "shrunk run), so its number is not the budget's and no published value is set "
            "beside it."
        )
    if missing:
        notes.append(
            "-: no finished run yet; experiments that provide the missing cells: "
            + ", ".join(f"`{e}`" for e in missing)
            + "."
        )
    return markdown_table(header, body) + "\n" + "\n\n".join(notes) + "\n"


def _csv_rows(rows: Sequence[Sequence[Cell]]) -> list[list[str]]:
    out = []
    for row in rows:
        for c in row:
            p, v = c.published, c.values
            ours = (
                ["0", "", ""]
                if v is None
                else [str(v.size), fmt(float(v.mean()), 4), fmt(float(v.std()), 4)]
            )
            theirs = (
                ["", "", ""]
                if p is None
                else [repr(p.mean), "" if p.std is None else repr(p.std), p.source]
            )
            out.append(
                [DISPLAY[c.role.name], c.role.name, c.column.env, c.column.experiment,
                 c.column.metric, *ours, *theirs, c.missing, c.short]
            )  # fmt: skip
    return out


def write_comparison(results: Results, out_dir: Path) -> list[Path]:
    """``comparison.{md,csv}`` if the store has a run of any comparison role (else nothing)."""
    if not any(has_role(results.runs["roles"], role).any() for role in COMPARE_ROLES):
        return []
    rows = comparison_cells(results)
    md = "# The suite's comparison: every algorithm on every current env\n\n"
    return [
        write_text(out_dir / "comparison.md", md + comparison_markdown(rows)),
        write_text(out_dir / "comparison.csv", csv_text(COMPARISON_COLUMNS, _csv_rows(rows))),
    ]
