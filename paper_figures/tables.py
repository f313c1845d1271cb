"""Summary and claims tables: ``<results>/tables/summary.{md,csv,tex}`` and
``<results>/tables/claims.{md,csv}``.

Deterministic: rows are sorted (experiment, env, then the label order of
:func:`paper_figures.style.label_key`), floats are written with fixed decimals (``-0`` as
``0``), bootstraps use ``np.random.default_rng(0)`` afresh for every interval
(:mod:`paper_figures.metrics`), and files end with one newline. The same inputs give the
same bytes.

Summary columns (per experiment x env x run): seeds, diverged seeds, final evaluation
success mean +- std (ddof = 0, non-diverged seeds), its IQM with a 95 % stratified-bootstrap
interval (2000 resamples), episodes until the mean curve first reaches 90 % success, final
training return (mean of each seed's last 10 training episodes, mean over seeds), mean steps
to goal at the final evaluation and its ratio to the scripted controller's, and wall time per
seed (manifest ``wall_s`` / seeds in the job, averaged over the run's jobs). Multi-UAV runs
appear with their individual success as the final success and ``-`` as the steps ratio (there
is no scripted multi-UAV controller).

Multi-UAV table (``<results>/tables/multi_agent.{md,csv}``, only if experiment ``multi_agent``
has finished jobs): one row per run, sorted by n_agents then run, with team success,
individual success and collision rate at the final evaluation (mean +- std over the
non-diverged seeds) and the final training return.
"""

from __future__ import annotations

import csv
import io
import itertools
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from paper_figures import metrics, stats
from paper_figures.load import MULTI_AGENT, Results, View, experiments, select
from paper_figures.metrics import MultiRunStats, RunStats

SUMMARY_COLUMNS = [
    "experiment",
    "env",
    "run",
    "episodes",
    "seeds",
    "diverged",
    "final_success_mean",
    "final_success_std",
    "final_success_iqm",
    "iqm_ci_low",
    "iqm_ci_high",
    "episodes_to_90",
    "final_train_return",
    "final_mean_steps",
    "scripted_mean_steps",
    "steps_ratio",
    "wall_s_per_seed",
]

NOT_REACHED = "not reached"
NO_REFERENCE = "-"
"""Steps ratio of a run whose env has no scripted reference (e.g. multi-UAV)."""


# ----------------------------------------------------------------------------- formatting
def fmt(x: float, decimals: int, missing: str = "n/a") -> str:
    """``x`` with fixed ``decimals``; ``missing`` for NaN/inf; never ``-0.00``."""
    if x is None or not math.isfinite(float(x)):
        return missing
    text = f"{float(x):.{decimals}f}"
    if text.startswith("-") and float(text) == 0.0:
        text = text[1:]
    return text


def fmt_episode(x: float) -> str:
    return NOT_REACHED if not math.isfinite(x) else str(int(x))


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
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(text.encode("utf-8"))
    return path


# -------------------------------------------------------------------------------- summary
def summary_stats(results: Results) -> list[RunStats]:
    """:class:`RunStats` of every run of every experiment, sorted."""
    out: list[RunStats] = []
    for experiment in experiments(results):
        view = select(results, experiment, fallback=False)
        assert view is not None
        out.extend(metrics.all_run_stats(view, results.references))
    return out


def summary_csv_rows(stats_list: Sequence[RunStats]) -> list[list[str]]:
    rows = []
    for s in stats_list:
        rows.append(
            [
                s.experiment,
                env_name(s.env),
                s.label,
                str(s.episodes),
                str(s.seeds),
                str(s.diverged),
                fmt(s.final_mean, 4, ""),
                fmt(s.final_std, 4, ""),
                fmt(s.iqm, 4, ""),
                fmt(s.iqm_low, 4, ""),
                fmt(s.iqm_high, 4, ""),
                fmt_episode(s.episodes_to_90) if s.seeds > s.diverged else "",
                fmt(s.final_train_return, 2, ""),
                fmt(s.final_mean_steps, 2, ""),
                fmt(s.scripted_steps, 2, ""),
                fmt(s.steps_ratio, 3, ""),
                fmt(s.wall_per_seed, 2, ""),
            ]
        )
    return rows


SUMMARY_HEADER = [
    "experiment",
    "env",
    "run",
    "episodes",
    "seeds",
    "diverged",
    "final success (mean ± std)",
    "IQM [95% CI]",
    "episodes to 90%",
    "final return",
    "steps to goal (× scripted)",
    "wall s / seed",
]


def summary_display_rows(stats_list: Sequence[RunStats]) -> list[list[str]]:
    rows = []
    for s in stats_list:
        alive = s.seeds > s.diverged
        steps = fmt(s.final_mean_steps, 1)
        if math.isfinite(s.steps_ratio):
            steps += f" ({fmt(s.steps_ratio, 2)}×)"
        elif not math.isfinite(s.scripted_steps):
            steps += f" ({NO_REFERENCE})"
        rows.append(
            [
                s.experiment,
                env_name(s.env),
                s.label,
                str(s.episodes),
                str(s.seeds),
                str(s.diverged),
                f"{fmt(s.final_mean, 3)} ± {fmt(s.final_std, 3)}" if alive else "n/a",
                f"{fmt(s.iqm, 3)} [{fmt(s.iqm_low, 3)}, {fmt(s.iqm_high, 3)}]" if alive else "n/a",
                fmt_episode(s.episodes_to_90) if alive else "n/a",
                fmt(s.final_train_return, 1),
                steps,
                fmt(s.wall_per_seed, 1),
            ]
        )
    return rows


SUMMARY_NOTES = (
    "Final success: the last evaluation's success rate per seed (greedy policy, fixed "
    "evaluation goals); mean ± population std (ddof = 0) over the non-diverged seeds. "
    "IQM [95% CI]: interquartile mean of those scores with a stratified-bootstrap percentile "
    f"interval ({metrics.REPS} resamples, np.random.default_rng({metrics.BOOTSTRAP_SEED}) "
    "per interval). Episodes to 90%: first evaluation at which the mean success over seeds is "
    ">= 0.9. Final return: mean over seeds of each seed's mean training return in its last "
    "10 episodes. Steps to goal: mean over seeds of the final evaluation's mean steps of the "
    "successful episodes, with its ratio to the scripted controller's (references.csv; "
    f"'{NO_REFERENCE}' where the env has none, e.g. multi_uav_nav_v0, whose final success is "
    "the individual success: the fraction of UAVs that reached their own goal). "
    "Wall s / seed: manifest wall_s divided by the seeds of the job, averaged over the run's "
    "jobs. Diverged seeds are counted, never averaged in."
)


def summary_tex(stats_list: Sequence[RunStats]) -> str:
    header = [
        "Exp.",
        "Env",
        "Run",
        "Seeds",
        "Div.",
        r"Final success",
        r"IQM [95\% CI]",
        r"Ep.\ to 90\%",
        "Final return",
        "Steps (ratio)",
        "Wall s/seed",
    ]
    lines = [
        "% Generated by `python -m paper_figures tables`; do not edit.",
        r"\begin{table*}[t]",
        r"\centering",
        r"\small",
        r"\caption{Final evaluation success per experiment, environment and run "
        r"(mean $\pm$ std over non-diverged seeds, IQM with 95\% stratified-bootstrap CI).}",
        r"\label{tab:summary}",
        r"\begin{tabular}{lll rr l l r r l r}",
        r"\toprule",
        " & ".join(header) + r" \\",
        r"\midrule",
    ]
    for row in summary_display_rows(stats_list):
        cells = [tex_escape(c) for c in row[:3]] + row[4:6]
        cells += [
            row[6].replace("±", r"$\pm$"),
            row[7],
            tex_escape(row[8]),
            row[9],
            row[10].replace("×", r"$\times$"),
            row[11],
        ]
        lines.append(" & ".join(cells) + r" \\")
    lines += [r"\bottomrule", r"\end{tabular}", r"\end{table*}"]
    return "\n".join(lines) + "\n"


def write_summary(results: Results, out_dir: Path) -> list[Path]:
    stats_list = summary_stats(results)
    md = "# Summary\n\n" + markdown_table(SUMMARY_HEADER, summary_display_rows(stats_list))
    md += "\n" + SUMMARY_NOTES + "\n"
    return [
        write_text(out_dir / "summary.md", md),
        write_text(
            out_dir / "summary.csv", csv_text(SUMMARY_COLUMNS, summary_csv_rows(stats_list))
        ),
        write_text(out_dir / "summary.tex", summary_tex(stats_list)),
    ]


# --------------------------------------------------------------------------------- claims
REPRODUCED = "reproduced"
NOT_REPRODUCED = "not reproduced"
NO_DATA = "no data"

CLAIMS_COLUMNS = ["id", "claim", "paper", "rule", "measured", "verdict"]

FAIL_MAX = 0.2
FAIL_MARGIN = 0.5
LONG_RETURN_MAX = -90.0
CONVERGE_FRACTION = 0.9
CONVERGE_EPISODES = 100
CONVERGE_MIN_FINAL = 0.5
EQUAL_SPREAD = 0.1
TURN_START_MAX_T = 5
TURN_DEG = 5.0
"""A step turns if it changes the heading by more than this; a 'turn' action with ~0 angular
acceleration holds the heading (it is how a policy flies straight at constant speed)."""
CORRECTIONS_MAX = 1
CORRECTION_MAX_LEN = 2

RULE_1 = (
    f"reproduced if P-DQN's final mean success (fig3, 200 episodes) < {FAIL_MAX} and < "
    f"HER-PDQN's final mean success - {FAIL_MARGIN}"
)
RULE_1B = (
    f"reproduced if P-DQN 1000's final mean success < {FAIL_MAX} and its final training "
    f"return (mean over seeds of the last 10 episodes) <= {LONG_RETURN_MAX:g}"
)
RULE_2 = (
    f"reproduced if HER-PDQN's final mean success >= {CONVERGE_MIN_FINAL} and the first "
    f"evaluation at which the mean success over seeds >= {CONVERGE_FRACTION} x its final mean "
    f"is at <= {CONVERGE_EPISODES} training episodes"
)
RULE_3 = (
    "reproduced if m=2's final mean success is strictly the lowest of m = 2, 4, 8, 32 and "
    f"either the spread (max - min) of the m = 4, 8, 32 final means is <= {EQUAL_SPREAD} or "
    "their 95% bootstrap CIs of the mean (2000 resamples, default_rng(0)) overlap pairwise"
)
RULE_4 = (
    "from trajectories/fig5.json, a turn phase being a maximal run of steps that change the "
    f"heading by more than {TURN_DEG:g} deg: reproduced if the episode reaches the goal, the "
    f"first turn phase starts at t <= {TURN_START_MAX_T}, and after it at most "
    f"{CORRECTIONS_MAX} further turn phase (a correction) of at most {CORRECTION_MAX_LEN} "
    "steps occurs; every other step holds the heading"
)


@dataclass(frozen=True)
class Claim:
    id: str
    claim: str
    paper: str
    rule: str
    measured: str
    verdict: str

    def row(self) -> list[str]:
        return [self.id, self.claim, self.paper, self.rule, self.measured, self.verdict]


def _verdict(ok: bool) -> str:
    return REPRODUCED if ok else NOT_REPRODUCED


def _source(view: View) -> str:
    return f" [from {view.note}]" if view.note else ""


def _stats_of(view: View | None, display: str, refs: Any) -> RunStats | None:
    if view is None:
        return None
    found = metrics.find_run(view, display)
    if found is None:
        return None
    s = metrics.run_stats(view, *found, refs)
    return s if s.seeds > s.diverged else None


def _ran(s: RunStats) -> str:
    extra = f", {s.diverged} diverged" if s.diverged else ""
    return f"{s.seeds - s.diverged} seeds{extra}, {s.episodes} episodes"


def claim_pdqn_fails(results: Results) -> list[Claim]:
    view = select(results, "fig3")
    her = _stats_of(view, "HER-PDQN", results.references)
    pdqn = _stats_of(view, "P-DQN", results.references)
    long = _stats_of(view, "P-DQN 1000", results.references)
    text1 = "P-DQN without HER fails on the sparse-reward task (HER-PDQN learns it)"
    paper1 = "Sec. III.B, Fig. 3: 'the original P-DQN performs poorly'"
    if her is None or pdqn is None:
        c1 = Claim("1", text1, paper1, RULE_1, "fig3 HER-PDQN and P-DQN runs needed", NO_DATA)
    else:
        ok = pdqn.final_mean < FAIL_MAX and pdqn.final_mean < her.final_mean - FAIL_MARGIN
        measured = (
            f"P-DQN {fmt(pdqn.final_mean, 3)} ({_ran(pdqn)}); HER-PDQN {fmt(her.final_mean, 3)} "
            f"({_ran(her)})"
        )
        if long is not None:
            measured += f"; P-DQN 1000: {fmt(long.final_mean, 3)} after {long.episodes} episodes"
        c1 = Claim("1", text1, paper1, RULE_1, measured + _source(view), _verdict(ok))
    text1b = "P-DQN still fails after 1000 episodes (return around -100)"
    paper1b = "Sec. III.B: 'P-DQN receives an averaged return around -100 even after 1000 epochs'"
    if long is None:
        c1b = Claim("1b", text1b, paper1b, RULE_1B, "fig3 P-DQN 1000 run needed", NO_DATA)
    else:
        ok = long.final_mean < FAIL_MAX and long.final_train_return <= LONG_RETURN_MAX
        measured = (
            f"final success {fmt(long.final_mean, 3)}, final training return "
            f"{fmt(long.final_train_return, 1)} ({_ran(long)})"
        )
        c1b = Claim("1b", text1b, paper1b, RULE_1B, measured + _source(view), _verdict(ok))
    return [c1, c1b]


def claim_converges(results: Results) -> Claim:
    text = "HER-PDQN converges to a stable policy within about 50 episodes"
    paper = "Sec. III.B, Fig. 3: 'converged to a stable policy around 50 episodes of training'"
    view = select(results, "fig3")
    her = _stats_of(view, "HER-PDQN", results.references)
    if view is None or her is None:
        return Claim("2", text, paper, RULE_2, "fig3 HER-PDQN run needed", NO_DATA)
    env, label = metrics.find_run(view, "HER-PDQN")  # type: ignore[misc]
    curve = metrics.eval_curve(view, env, label)
    target = CONVERGE_FRACTION * her.final_mean
    first = stats.episodes_to_threshold(curve["episode"], curve["mean"], target)
    sustained = stats.first_sustained(curve["episode"], curve["mean"], target)
    ok = (
        her.final_mean >= CONVERGE_MIN_FINAL and math.isfinite(first) and first <= CONVERGE_EPISODES
    )
    measured = (
        f"final mean success {fmt(her.final_mean, 3)}; mean first >= {fmt(target, 3)} at episode "
        f"{fmt_episode(first)} (and stays from episode {fmt_episode(sustained)}); {_ran(her)}"
    )
    return Claim("2", text, paper, RULE_2, measured + _source(view), _verdict(ok))


def _overlap(intervals: Sequence[tuple[float, float]]) -> bool:
    return all(
        max(a[0], b[0]) <= min(a[1], b[1])
        for i, a in enumerate(intervals)
        for b in intervals[i + 1 :]
    )


def claim_m_sweep(results: Results) -> Claim:
    text = "m = 2 performs worst; m = 4, 8, 32 perform nearly the same"
    paper = "Sec. III.C, Fig. 4"
    view = select(results, "fig4")
    if view is None:
        return Claim("3", text, paper, RULE_3, "fig4 runs needed", NO_DATA)
    by_m: dict[int, RunStats] = {}
    for env in view.envs():
        for label in view.labels(env):
            run = view.runs[(view.runs["env"] == env) & (view.runs["label"] == label)]
            m = float(run["her_m"].iloc[0])
            if not math.isfinite(m):  # no HER config: read "m=<int>" from the label
                found = re.search(r"\bm=(\d+)\b", label)
                m = float(found.group(1)) if found else m
            s = metrics.run_stats(view, env, label, results.references)
            if math.isfinite(m) and int(m) in (2, 4, 8, 32) and s.seeds > s.diverged:
                by_m.setdefault(int(m), s)
    missing = [m for m in (2, 4, 8, 32) if m not in by_m]
    if missing:
        return Claim("3", text, paper, RULE_3, f"fig4 runs with m = {missing} missing", NO_DATA)
    means = {m: by_m[m].final_mean for m in (2, 4, 8, 32)}
    worst = all(means[2] < means[m] for m in (4, 8, 32))
    rest = [means[m] for m in (4, 8, 32)]
    spread = max(rest) - min(rest)
    cis = [(by_m[m].mean_low, by_m[m].mean_high) for m in (4, 8, 32)]
    overlap = _overlap(cis)
    ok = worst and (spread <= EQUAL_SPREAD or overlap)
    measured = (
        "final mean success "
        + ", ".join(f"m={m}: {fmt(means[m], 3)}" for m in (2, 4, 8, 32))
        + f"; m=2 lowest: {'yes' if worst else 'no'}; spread of m=4/8/32: {fmt(spread, 3)}; "
        + "mean CIs "
        + ", ".join(
            f"m={m} [{fmt(by_m[m].mean_low, 3)}, {fmt(by_m[m].mean_high, 3)}]" for m in (4, 8, 32)
        )
        + f" ({'overlap' if overlap else 'do not all overlap'})"
    )
    return Claim("3", text, paper, RULE_3, measured + _source(view), _verdict(ok))


def actions(trajectory: dict[str, Any]) -> list[str]:
    """The actions of a trajectory's steps (the final end-state entry, ``k`` null, dropped)."""
    return [str(s["action"]) for s in trajectory["steps"] if s.get("k") is not None]


def turning(trajectory: dict[str, Any]) -> list[bool]:
    """Per action step: does it change the heading by more than ``TURN_DEG``?"""
    steps = trajectory["steps"]
    limit = math.radians(TURN_DEG)
    return [
        abs(math.remainder(float(b["heading"]) - float(a["heading"]), 2 * math.pi)) > limit
        for a, b in itertools.pairwise(steps)
        if a.get("k") is not None
    ]


def turn_phases(flags: Sequence[bool]) -> list[tuple[int, int]]:
    """``(start step, length)`` of each maximal run of consecutive turning steps."""
    phases: list[tuple[int, int]] = []
    for t, turns in enumerate(flags):
        if not turns:
            continue
        if phases and phases[-1][0] + phases[-1][1] == t:
            phases[-1] = (phases[-1][0], phases[-1][1] + 1)
        else:
            phases.append((t, 1))
    return phases


def one_turn_then_straight(trajectory: dict[str, Any]) -> tuple[bool, str]:
    """``(verdict, description)`` of :data:`RULE_4` on one trajectory document."""
    acts = actions(trajectory)
    phases = turn_phases(turning(trajectory))
    success = bool(trajectory.get("success"))
    ok = (
        success
        and len(phases) >= 1
        and phases[0][0] <= TURN_START_MAX_T
        and len(phases) - 1 <= CORRECTIONS_MAX
        and all(length <= CORRECTION_MAX_LEN for _, length in phases[1:])
    )
    steps = trajectory["steps"]
    parts = []
    for start, length in phases:
        before = float(steps[start]["heading"])
        after = float(steps[start + length]["heading"])
        delta = math.degrees(math.remainder(after - before, 2 * math.pi))
        span = f"t={start}" if length == 1 else f"t={start}-{start + length - 1}"
        parts.append(f"{span} ({fmt(delta, 1)} deg)")
    forward = sum(a == "forward" for a in acts)
    described = (
        f"{len(acts)} actions, {'goal reached' if success else 'goal not reached'}; "
        f"{len(phases)} turn phase(s){': ' + ', '.join(parts) if parts else ''}; "
        f"{forward} forward and {len(acts) - forward} turn actions"
    )
    return ok, described


def claim_one_turn(results: Results) -> Claim:
    text = "The trained HER-PDQN policy turns towards the goal once, then flies straight to it"
    paper = "Sec. III.D, Fig. 5"
    traj = results.trajectories.get("fig5")
    if traj is None:
        return Claim("4", text, paper, RULE_4, "trajectories/fig5.json needed", NO_DATA)
    ok, described = one_turn_then_straight(traj)
    who = f" [{traj.get('experiment', '?')}/{traj.get('label', '?')} seed {traj.get('seed', '?')}]"
    return Claim("4", text, paper, RULE_4, described + who, _verdict(ok))


def claims(results: Results) -> list[Claim]:
    return [
        *claim_pdqn_fails(results),
        claim_converges(results),
        claim_m_sweep(results),
        claim_one_turn(results),
    ]


def write_claims(results: Results, out_dir: Path) -> list[Path]:
    rows = [c.row() for c in claims(results)]
    md = "# Claims of the paper\n\n" + markdown_table(
        ["#", "claim", "paper", "rule", "measured", "verdict"], rows
    )
    return [
        write_text(out_dir / "claims.md", md),
        write_text(out_dir / "claims.csv", csv_text(CLAIMS_COLUMNS, rows)),
    ]


# ------------------------------------------------------------------------------ multi-UAV
MULTI_COLUMNS = [
    "run",
    "env",
    "n_agents",
    "episodes",
    "seeds",
    "diverged",
    "team_success_mean",
    "team_success_std",
    "success_mean",
    "success_std",
    "collision_rate_mean",
    "collision_rate_std",
    "final_train_return",
]
MULTI_HEADER = [
    "run",
    "UAVs",
    "episodes",
    "seeds",
    "diverged",
    "team success (mean ± std)",
    "individual success (mean ± std)",
    "collision rate (mean ± std)",
    "final return",
]
MULTI_NOTES = (
    "Final evaluation of each seed (greedy policy, 20 fixed joint evaluation episodes): team "
    "success = fraction of the episodes in which every UAV reached its own goal; individual "
    "success = fraction of UAVs that reached their own goal; collision rate = fraction of UAVs "
    "that collided with another UAV. Mean ± population std (ddof = 0) over the non-diverged "
    "seeds; diverged seeds are counted, never averaged in. Final return: mean over seeds of "
    "each seed's mean training return per UAV in its last 10 episodes. Rows sorted by the "
    "number of UAVs, then run. No scripted multi-UAV controller exists, so nothing is "
    "normalised."
)


def multi_agent_view(results: Results) -> View | None:
    """The runs of experiment ``multi_agent`` (or ``multi_agent/...`` runs of an including
    experiment), None if there are none."""
    return select(results, MULTI_AGENT)


def multi_agent_missing(results: Results) -> str | None:
    """Why the multi-UAV table and figures cannot be made, or None if they can."""
    if multi_agent_view(results) is None:
        return f"experiment '{MULTI_AGENT}' has no finished jobs"
    return None


def multi_stats(results: Results) -> list[MultiRunStats]:
    view = multi_agent_view(results)
    return [] if view is None else metrics.all_multi_run_stats(view)


def _n(x: float, missing: str) -> str:
    return str(int(x)) if math.isfinite(x) else missing


def multi_csv_rows(stats_list: Sequence[MultiRunStats]) -> list[list[str]]:
    return [
        [
            s.label,
            env_name(s.env),
            _n(s.n_agents, ""),
            str(s.episodes),
            str(s.seeds),
            str(s.diverged),
            fmt(s.team_mean, 4, ""),
            fmt(s.team_std, 4, ""),
            fmt(s.individual_mean, 4, ""),
            fmt(s.individual_std, 4, ""),
            fmt(s.collision_mean, 4, ""),
            fmt(s.collision_std, 4, ""),
            fmt(s.final_train_return, 2, ""),
        ]
        for s in stats_list
    ]


def _pm(mean: float, std: float) -> str:
    return f"{fmt(mean, 3)} ± {fmt(std, 3)}" if math.isfinite(mean) else "n/a"


def multi_display_rows(stats_list: Sequence[MultiRunStats]) -> list[list[str]]:
    return [
        [
            s.display,
            _n(s.n_agents, "n/a"),
            str(s.episodes),
            str(s.seeds),
            str(s.diverged),
            _pm(s.team_mean, s.team_std),
            _pm(s.individual_mean, s.individual_std),
            _pm(s.collision_mean, s.collision_std),
            fmt(s.final_train_return, 1),
        ]
        for s in stats_list
    ]


def multi_markdown(results: Results) -> str | None:
    """The multi-UAV table (markdown, without title) and its notes; None without data."""
    view = multi_agent_view(results)
    if view is None:
        return None
    stats_list = metrics.all_multi_run_stats(view)
    envs = ", ".join(env_name(e) for e in view.envs())
    source = f" Data: {view.note}." if view.note else ""
    return (
        f"Experiment `{MULTI_AGENT}` on {envs}.{source}\n\n"
        + markdown_table(MULTI_HEADER, multi_display_rows(stats_list))
        + "\n"
        + MULTI_NOTES
        + "\n"
    )


def write_multi_agent(results: Results, out_dir: Path) -> list[Path]:
    """``multi_agent.{md,csv}`` in ``out_dir``; nothing (``[]``) without multi-UAV runs."""
    body = multi_markdown(results)
    if body is None:
        return []
    rows = multi_csv_rows(multi_stats(results))
    return [
        write_text(out_dir / "multi_agent.md", "# Multi-UAV\n\n" + body),
        write_text(out_dir / "multi_agent.csv", csv_text(MULTI_COLUMNS, rows)),
    ]


def write_tables(results: Results, out_dir: Path | None = None) -> list[Path]:
    """Write summary and claims tables, and the multi-UAV table if experiment ``multi_agent``
    has results (see :func:`multi_agent_missing`), into ``out_dir`` (default
    ``<results>/tables``)."""
    out_dir = Path(out_dir) if out_dir is not None else results.root / "tables"
    return (
        write_summary(results, out_dir)
        + write_claims(results, out_dir)
        + write_multi_agent(results, out_dir)
    )
