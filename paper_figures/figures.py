"""The paper's Figs. 3-5 and the extra figures, drawn from a results root alone.

Each figure is written as ``<out>/<name>.png`` and ``.pdf`` (style: :mod:`paper_figures.style`)
and listed with its caption in ``<out>/figures.json``, which the report reads. A figure whose
data is absent is skipped with the reason printed and recorded (never drawn from placeholder
data).

- ``fig3``: experiment fig3. (a) training return per episode of HER-PDQN and P-DQN, each seed
  smoothed with a trailing 10-episode moving average, mean +- 1 std over seeds; (b) greedy
  evaluation success rate vs training episodes, mean +- 1 std; (c) if present, the long
  P-DQN run ("P-DQN 1000") evaluation success up to its last episode.
- ``fig4``: experiment fig4, HER-PDQN with m = 2, 4, 8, 32, panels as (a), (b) of fig3.
- ``fig5``: trajectories/fig5.json: field, target area, trajectory, heading arrows, turn
  phases with their heading change in degrees, start marker.
- ``curves_<experiment>``: evaluation success of every run, one panel per env (for every
  experiment but fig3 and fig4, whose curves are Figs. 3 and 4).
- ``trajectories_<name>``: every other trajectory file (obstacles drawn).
- ``aggregate_<experiment>``: IQM of the final (normalised) score with stratified-bootstrap
  95 % CIs per algorithm across the experiment's envs, probability of improvement of
  HER-PDQN over each other algorithm, performance profiles with 95 % CI bands. Multi-UAV
  envs (no scripted reference) are left out; ``aggregate_multi_agent`` is skipped.
- ``multi_agent_curves``: experiment multi_agent, individual success, team success and
  collision rate vs training episodes (evaluation, mean +- std), one line per run: colour by
  algorithm, line style by number of UAVs (n=2 solid, n=3 dashed).
- ``multi_agent_episode_<label>``: every ``trajectories/multi_<label>.json``: field, each
  UAV's trajectory, start, heading (every 5 steps) and target area in its own colour, a cross
  where it collided, its outcome in the legend.

The multi-UAV figures are attempted only when the results hold experiment ``multi_agent`` or
a multi-UAV trajectory (otherwise a message is printed and nothing is recorded).
"""

from __future__ import annotations

import functools
import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.lines import Line2D
from matplotlib.patches import Arc, Circle, Rectangle
from matplotlib.ticker import MaxNLocator

from paper_figures import metrics, stats, style
from paper_figures.load import MULTI_AGENT, Results, View, experiments, select
from paper_figures.tables import env_name, multi_agent_missing, turn_phases, turning

LONG_RUN = "P-DQN 1000"
FIG3_MAIN = ("HER-PDQN", "P-DQN")
PAPER_EXPERIMENTS = ("fig3", "fig4")
"""Experiments drawn as the paper's figures; they get no ``curves_`` figure of their own."""
REFERENCE_RUN = "HER-PDQN"
"""The algorithm whose probability of improvement over the others is shown."""
OWN_CURVES = (*PAPER_EXPERIMENTS, MULTI_AGENT)
"""Experiments with their own learning-curve figure (no ``curves_<experiment>``)."""
HEADING_EVERY = 5
"""Heading arrows of a multi-UAV episode: one every this many steps."""
MULTI_PREFIX = "multi_"
"""File-stem prefix of multi-UAV trajectories (``multi_<label>.json``)."""


class Skip(Exception):
    """A figure cannot be drawn from the results (the message says why)."""


def styled(func: Callable[..., Any]) -> Callable[..., Any]:
    """Run a figure function inside ``matplotlib.rc_context(style.RC)`` (drawing and saving)."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        with matplotlib.rc_context(style.RC):
            return func(*args, **kwargs)

    return wrapper


@dataclass
class FigureLog:
    made: list[dict[str, Any]] = field(default_factory=list)
    skipped: list[dict[str, str]] = field(default_factory=list)

    def as_json(self) -> str:
        doc = {"figures": self.made, "skipped": self.skipped}
        return json.dumps(doc, indent=1, sort_keys=True) + "\n"


# ------------------------------------------------------------------------------ helpers
def _band(ax: Axes, x, mean, std, colour: str, ls: str, label: str, clip=None) -> None:
    x = np.asarray(x, dtype=float)
    mean = np.asarray(mean, dtype=float)
    std = np.asarray(std, dtype=float)
    lo, hi = mean - std, mean + std
    if clip is not None:
        lo, hi = np.clip(lo, *clip), np.clip(hi, *clip)
    ax.fill_between(x, lo, hi, color=colour, alpha=0.2, linewidth=0)
    ax.plot(x, mean, color=colour, linestyle=ls, label=label)


def _display(view: View, label: str) -> str:
    return str(view.runs.loc[view.runs["label"] == label, "display"].iloc[0])


def _label(view: View, env: str, label: str) -> str:
    """Legend text: the display name, plus the excluded diverged seeds if any."""
    seeds = metrics.run_rows(view.seeds, env, label)
    display = str(seeds["display"].iloc[0])
    dropped = int(seeds["diverged"].astype(bool).sum())
    return f"{display} ({dropped} diverged excl.)" if dropped else display


def _seed_note(view: View, env: str, labels: list[str]) -> str:
    parts = []
    for label in labels:
        seeds = metrics.run_rows(view.seeds, env, label)
        ok = int((~seeds["diverged"].astype(bool)).sum())
        parts.append(f"{seeds['display'].iloc[0]}: {ok}")
    return "seeds per run: " + ", ".join(parts)


def _episode_axis(ax: Axes) -> None:
    ax.set_xlabel(style.TRAIN_EPISODE)
    ax.xaxis.set_major_locator(MaxNLocator(nbins=5, integer=True))


def _success_axes(ax: Axes) -> None:
    _episode_axis(ax)
    ax.set_ylabel(style.EVAL_SUCCESS)
    ax.set_ylim(-0.02, 1.02)


def _diverged_note(view: View) -> str:
    """ " Diverged seeds (excluded): <run> on <env>: n; ..." or "" if none diverged."""
    parts = []
    for env in view.envs():
        for label in view.labels(env):
            seeds = metrics.run_rows(view.seeds, env, label)
            n = int(seeds["diverged"].astype(bool).sum())
            if n:
                parts.append(f"{seeds['display'].iloc[0]} on {env_name(env)}: {n}")
    return f" Diverged seeds (excluded): {'; '.join(parts)}." if parts else ""


def _plot_success(
    ax: Axes, view: View, env: str, labels: list[str], diverged_in_legend: bool = True
) -> None:
    for label in labels:
        curve = metrics.eval_curve(view, env, label)
        if curve.empty:
            continue
        _band(
            ax,
            curve["episode"],
            curve["mean"],
            curve["std"],
            style.colour(label),
            style.linestyle(label),
            _label(view, env, label) if diverged_in_legend else _display(view, label),
            clip=(0.0, 1.0),
        )
    _success_axes(ax)


def _plot_return(ax: Axes, view: View, env: str, labels: list[str], max_episode: int) -> None:
    for label in labels:
        curve = metrics.train_curve(view, env, label)
        curve = curve[curve["episode"] < max_episode]
        if curve.empty:
            continue
        _band(
            ax,
            curve["episode"],
            curve["mean"],
            curve["std"],
            style.colour(label),
            style.linestyle(label),
            _label(view, env, label),
        )
    _episode_axis(ax)
    ax.set_ylabel(style.RETURN)


def _view(results: Results, experiment: str) -> View:
    view = select(results, experiment)
    if view is None:
        raise Skip(f"experiment '{experiment}' has no finished jobs")
    return view


def _main_env(view: View, wanted: tuple[str, ...]) -> str:
    """The env holding the most of the ``wanted`` display names (ties: sorted first)."""
    best, count = None, -1
    for env in view.envs():
        names = set(view.runs.loc[view.runs["env"] == env, "display"])
        n = len(names & set(wanted)) if wanted else len(names)
        if n > count:
            best, count = env, n
    assert best is not None
    return best


def _source_note(view: View) -> str:
    return f" Data: {view.note}." if view.note else ""


# ------------------------------------------------------------------------- Figs. 3 and 4
def _learning_curves(view: View, env: str, main: list[str], long: list[str], title: str):
    episodes = int(
        view.runs[view.runs["label"].isin(main) & (view.runs["env"] == env)]["episodes"].max()
    )
    panels = 3 if long else 2
    fig = style.figure(style.DOUBLE_COLUMN, 2.5)
    axes = fig.subplots(1, panels)
    _plot_return(axes[0], view, env, main, episodes)
    axes[0].set_title(f"(a) training return ({metrics.SMOOTH_WINDOW}-ep. moving avg.)")
    axes[0].set_xlim(0, max(episodes - 1, 1))
    _plot_success(axes[1], view, env, main)
    axes[1].set_title("(b) evaluation success")
    axes[1].set_xlim(0, max(episodes, 1))
    axes[1].legend(loc="best")
    if long:
        _plot_success(axes[2], view, env, long)
        long_eps = int(view.runs[view.runs["label"].isin(long)]["episodes"].max())
        axes[2].set_xlim(0, max(long_eps, 1))
        axes[2].set_title(f"(c) {', '.join(style.algo_name(x) for x in long)}: eval. success")
        axes[2].legend(loc="best")
    fig.suptitle(title)
    return fig


@styled
def fig3(results: Results, out: Path) -> tuple[list[Path], str]:
    view = _view(results, "fig3")
    env = _main_env(view, (*FIG3_MAIN, LONG_RUN))
    labels = view.labels(env)
    long = [lab for lab in labels if style.algo_name(lab) == LONG_RUN]
    main = [lab for lab in labels if lab not in long]
    if not main:
        raise Skip(f"experiment 'fig3' has only the {LONG_RUN} run")
    fig = _learning_curves(view, env, main, long, f"HER-PDQN vs P-DQN on {env_name(env)}")
    paths = style.save(fig, out, "fig3")
    caption = (
        f"Learning curves on {env_name(env)} (paper Fig. 3). (a) Training return per episode, "
        f"each seed smoothed with a trailing {metrics.SMOOTH_WINDOW}-episode moving average; "
        "(b) greedy evaluation success rate on the fixed evaluation goals"
        + (f"; (c) {LONG_RUN}, the P-DQN run continued to its last episode" if long else "")
        + ". Lines: mean over seeds; bands: ±1 std (ddof = 0; success bands clipped to [0, 1]); "
        f"diverged seeds excluded. {_seed_note(view, env, main + long)}.{_source_note(view)}"
    )
    return paths, caption


def _m_of(view: View, label: str) -> float:
    m = float(view.runs.loc[view.runs["label"] == label, "her_m"].iloc[0])
    return m if math.isfinite(m) else math.inf


@styled
def fig4(results: Results, out: Path) -> tuple[list[Path], str]:
    view = _view(results, "fig4")
    env = _main_env(view, ())
    labels = sorted(view.labels(env), key=lambda lab: (_m_of(view, lab), style.label_key(lab)))
    fig = _learning_curves(
        view, env, labels, [], f"HER-PDQN with m relabelled goals on {env_name(env)}"
    )
    paths = style.save(fig, out, "fig4")
    caption = (
        f"HER-PDQN with future goal sampling m = 2, 4, 8, 32 on {env_name(env)} (paper Fig. 4). "
        f"(a) Training return per episode ({metrics.SMOOTH_WINDOW}-episode trailing moving "
        "average per seed); (b) greedy evaluation success rate. Mean ± 1 std over seeds, "
        f"diverged seeds excluded. {_seed_note(view, env, labels)}.{_source_note(view)}"
    )
    return paths, caption


# -------------------------------------------------------------------------- trajectories
def _turn_phases(steps: list[dict[str, Any]]) -> list[tuple[int, int]]:
    return turn_phases(turning({"steps": steps}))


def draw_trajectory(ax: Axes, doc: dict[str, Any]) -> None:
    """Field, obstacles, target area, trajectory, heading arrows, turn phases, start."""
    half = float(doc.get("field_half_size", 100.0))
    steps = doc["steps"]
    xs = np.array([float(s["x"]) for s in steps])
    ys = np.array([float(s["y"]) for s in steps])
    heads = np.array([float(s["heading"]) for s in steps])
    ax.add_patch(
        Rectangle((-half, -half), 2 * half, 2 * half, fill=False, edgecolor="black", lw=0.8)
    )
    obstacles = doc.get("obstacles") or {}
    for cx, cy, r in obstacles.get("circles", []):
        ax.add_patch(Circle((cx, cy), r, facecolor=style.OBSTACLE, edgecolor="#777777", lw=0.5))
    for x0, y0, x1, y1 in obstacles.get("rects", []):
        ax.add_patch(
            Rectangle(
                (x0, y0), x1 - x0, y1 - y0, facecolor=style.OBSTACLE, edgecolor="#777777", lw=0.5
            )
        )
    gx, gy = (float(v) for v in doc["goal"])
    ax.add_patch(
        Circle(
            (gx, gy),
            float(doc.get("goal_radius", 10.0)),
            facecolor=style.GOAL,
            alpha=0.15,
            edgecolor=style.GOAL,
            lw=0.8,
            linestyle="--",
        )
    )
    ax.plot([gx], [gy], marker="*", color=style.GOAL, markersize=6, linestyle="none")
    ax.plot(xs, ys, color=style.TRAJECTORY, lw=1.2, zorder=5)
    arrow = 0.045 * half
    ax.quiver(
        xs,
        ys,
        arrow * np.cos(heads),
        arrow * np.sin(heads),
        angles="xy",
        scale_units="xy",
        scale=1.0,
        color=style.HEADING,
        width=0.003,
        headwidth=4,
        headlength=4.5,
        zorder=4,
    )
    sx, sy = (float(v) for v in doc.get("start", [xs[0], ys[0]]))
    ax.plot([sx], [sy], marker="s", color="black", markersize=4, linestyle="none", zorder=6)
    acts = [s for s in steps if s.get("k") is not None]
    turn_x = [float(s["x"]) for s in acts if s["action"] == "turn"]
    turn_y = [float(s["y"]) for s in acts if s["action"] == "turn"]
    ax.plot(
        turn_x, turn_y, marker="o", color=style.TURN, markersize=1.8, linestyle="none", zorder=3
    )
    radius = 0.1 * half
    listing: list[str] = []
    for number, (start, length) in enumerate(_turn_phases(steps), start=1):
        before, after = heads[start], heads[start + length]
        delta = math.remainder(after - before, 2 * math.pi)
        cx, cy = xs[start], ys[start]
        lo, hi = (before, before + delta) if delta >= 0 else (before + delta, before)
        ax.add_patch(
            Arc(
                (cx, cy),
                2 * radius,
                2 * radius,
                theta1=math.degrees(lo),
                theta2=math.degrees(hi),
                color=style.TURN,
                lw=1.4,
                zorder=6,
            )
        )
        end = (cx + radius * math.cos(after), cy + radius * math.sin(after))
        back = after - math.copysign(math.radians(8), delta if delta else 1.0)
        tail = (cx + radius * math.cos(back), cy + radius * math.sin(back))
        ax.annotate(
            "",
            xy=end,
            xytext=tail,
            arrowprops={"arrowstyle": "-|>", "color": style.TURN, "lw": 1.4, "mutation_scale": 9},
            zorder=6,
        )
        mid = before + delta / 2
        ax.annotate(
            str(number),
            xy=(cx + 1.25 * radius * math.cos(mid), cy + 1.25 * radius * math.sin(mid)),
            fontsize=6,
            color=style.TURN,
            fontweight="bold",
            ha="center",
            va="center",
            zorder=7,
        )
        span = f"t={start}" if length == 1 else f"t={start}-{start + length - 1}"
        listing.append(f"{number}: {span}, {math.degrees(delta):+.0f}°")
    if listing:
        ax.text(
            0.02,
            0.98,
            "turn phases (heading change)\n" + "\n".join(listing),
            transform=ax.transAxes,
            fontsize=6,
            va="top",
            ha="left",
            zorder=8,
            bbox={"facecolor": "white", "edgecolor": "#CCCCCC", "linewidth": 0.5, "alpha": 0.9},
        )
    ax.set_xlim(-1.05 * half, 1.05 * half)
    ax.set_ylim(-1.05 * half, 1.05 * half)
    ax.set_aspect("equal")
    ax.set_xlabel(style.POSITION_X)
    ax.set_ylabel(style.POSITION_Y)
    handles = [
        Line2D([], [], color=style.TRAJECTORY, lw=1.0, label="trajectory"),
        Line2D(
            [],
            [],
            color=style.HEADING,
            marker=r"$\rightarrow$",
            linestyle="none",
            markersize=7,
            label="heading",
        ),
        Line2D(
            [], [], color=style.TURN, marker="o", markersize=1.8, lw=1.4, label="turn (numbered)"
        ),
        Line2D([], [], color="black", marker="s", markersize=4, linestyle="none", label="start"),
        Line2D(
            [],
            [],
            color=style.GOAL,
            marker="*",
            markersize=6,
            linestyle="--",
            lw=0.8,
            label="target area",
        ),
    ]
    ax.legend(handles=handles, loc="lower right", fontsize=6)


def _trajectory_caption(doc: dict[str, Any]) -> str:
    acts = [s for s in doc["steps"] if s.get("k") is not None]
    n_turn = sum(s["action"] == "turn" for s in acts)
    return (
        f"Greedy episode of {doc.get('label', '?')} (experiment {doc.get('experiment', '?')}, "
        f"seed {doc.get('seed', '?')}) on {env_name(str(doc.get('env', '?')))}: "
        f"{len(acts)} steps, {'goal reached' if doc.get('success') else 'goal not reached'}; "
        f"{n_turn} turn and {len(acts) - n_turn} forward actions. Blue: trajectory; green: "
        "heading at each step; orange dots: turn actions; orange arcs: the heading change of each "
        "turn phase (maximal run of consecutive turn actions), numbered and listed with its "
        "steps and angle in degrees; square: start; dashed circle: target area."
    )


@styled
def fig5(results: Results, out: Path) -> tuple[list[Path], str]:
    doc = results.trajectories.get("fig5")
    if doc is None:
        raise Skip("trajectories/fig5.json is absent")
    fig = style.figure(style.SINGLE_COLUMN, 3.5)
    ax = fig.subplots()
    draw_trajectory(ax, doc)
    ax.set_title(f"{doc.get('label', '')} policy after training")
    paths = style.save(fig, out, "fig5")
    return (
        paths,
        "Visualisation of the hybrid policy after training (paper Fig. 5). "
        + _trajectory_caption(doc),
    )


@styled
def trajectory_figure(results: Results, out: Path, name: str) -> tuple[list[Path], str]:
    doc = results.trajectories[name]
    fig = style.figure(style.SINGLE_COLUMN, 3.5)
    ax = fig.subplots()
    draw_trajectory(ax, doc)
    ax.set_title(
        f"{style.algo_name(str(doc.get('label', '')))} on {env_name(str(doc.get('env', '')))}"
    )
    paths = style.save(fig, out, f"trajectories_{name}")
    return paths, _trajectory_caption(doc)


# -------------------------------------------------------------------------------- extras
@styled
def curves(results: Results, out: Path, experiment: str) -> tuple[list[Path], str]:
    view = _view(results, experiment)
    envs = view.envs()
    ncols = min(len(envs), 2 if len(envs) == 4 else 3)
    nrows = math.ceil(len(envs) / ncols)
    width = style.SINGLE_COLUMN if len(envs) == 1 else style.DOUBLE_COLUMN
    fig = style.figure(width, 2.1 * nrows + 0.5)
    axes = np.atleast_1d(fig.subplots(nrows, ncols, squeeze=False)).ravel()
    handles: dict[str, Any] = {}
    for ax, env in zip(axes, envs, strict=False):
        labels = view.labels(env)
        _plot_success(ax, view, env, labels, diverged_in_legend=False)
        ax.set_title(env_name(env))
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(lab, h)
    for ax in axes[len(envs) :]:
        ax.set_visible(False)
    order = list(dict.fromkeys(_display(view, lab) for lab in view.labels()))
    order = [d for d in order if d in handles]
    fig.legend(
        [handles[d] for d in order],
        order,
        loc="outside lower center",
        ncol=min(len(handles), 4),
    )
    fig.suptitle(f"Experiment {experiment}: evaluation success")
    name = f"curves_{experiment}"
    paths = style.save(fig, out, name)
    caption = (
        f"Greedy evaluation success rate vs training episodes of every run of experiment "
        f"{experiment}, one panel per env; mean ± 1 std over seeds (ddof = 0, clipped to "
        "[0, 1]), diverged seeds excluded." + _diverged_note(view) + _source_note(view)
    )
    return paths, caption


def _interval_plot(ax: Axes, names: list[str], values: list[tuple[float, float, float]]) -> None:
    ys = np.arange(len(names))[::-1]
    for y, name, (point, lo, hi) in zip(ys, names, values, strict=True):
        c = style.colour(name)
        ax.plot([lo, hi], [y, y], color=c, lw=4, alpha=0.45, solid_capstyle="butt")
        ax.plot([point], [y], marker="|", color=c, markersize=10, mew=1.5)
    ax.set_yticks(ys, names)
    ax.set_ylim(-0.7, len(names) - 0.3)
    ax.grid(axis="y", visible=False)


@styled
def aggregate(
    results: Results, out: Path, experiment: str, formats: tuple[str, ...] = ("png", "pdf")
) -> tuple[list[Path], str]:
    view = _view(results, experiment)
    scores = metrics.score_matrices(view, results.references)
    if not scores.envs:
        raise Skip(
            f"experiment '{experiment}' has only multi-UAV envs "
            f"({', '.join(env_name(e) for e in view.envs())}), which have no scripted or random "
            "reference to normalise by: its final scores are in tables/multi_agent.md and "
            "multi_agent_curves"
        )
    names = list(scores.matrices)
    if not names:
        raise Skip(f"experiment '{experiment}': no algorithm with scores on every env")
    score_label = "normalised score" if scores.normalised else "success rate"
    iqms = [
        stats.stratified_bootstrap_ci_named(scores.matrices[n], "iqm", metrics.rng(), metrics.REPS)
        for n in names
    ]
    ref = next((n for n in names if style.algo_name(n) == REFERENCE_RUN), None)
    others = [n for n in names if n != ref]
    show_poi = ref is not None and bool(others)
    height = max(2.2, 0.28 * len(names) + 1.2) + 0.2 * math.ceil(len(names) / 5)  # + legend
    fig = style.figure(style.DOUBLE_COLUMN, height)
    axes = fig.subplots(1, 3 if show_poi else 2, width_ratios=[1, 1, 1.1][: 3 if show_poi else 2])
    _interval_plot(axes[0], names, iqms)
    axes[0].set_xlabel(f"IQM of final {score_label}")
    axes[0].set_title("(a) IQM, 95% CI")
    if show_poi:
        assert ref is not None
        pois = [
            stats.probability_of_improvement_ci(
                scores.matrices[ref], scores.matrices[n], metrics.rng(), metrics.REPS
            )
            for n in others
        ]
        _interval_plot(axes[1], others, pois)
        axes[1].axvline(0.5, color="black", lw=0.6, linestyle="--")
        axes[1].set_xlim(-0.02, 1.02)
        axes[1].set_xlabel(f"P({ref} > algorithm)")
        axes[1].set_title("(b) probability of improvement")
    ax = axes[-1]
    allv = np.concatenate([m.ravel() for m in scores.matrices.values()])
    taus = np.linspace(min(0.0, float(allv.min())), max(1.0, float(allv.max())), 101)
    for n in names:
        prof, lo, hi = stats.performance_profile_ci(
            scores.matrices[n], taus, metrics.rng(), metrics.REPS
        )
        c = style.colour(n)
        ax.fill_between(taus, lo, hi, color=c, alpha=0.2, linewidth=0)
        ax.plot(taus, prof, color=c, linestyle=style.linestyle(n), label=n)
    ax.set_xlabel(f"final {score_label} τ")
    ax.set_ylabel("fraction of runs > τ")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title(f"({'c' if show_poi else 'b'}) performance profiles")
    fig.legend(loc="outside lower center", ncol=min(len(names), 5))
    fig.suptitle(f"Experiment {experiment}: aggregate final scores over {len(scores.envs)} env(s)")
    name = f"aggregate_{experiment}"
    paths = style.save(fig, out, name, formats)
    norm = (
        "normalised per env with references.csv (random policy = 0, scripted controller = 1)"
        if scores.normalised
        else "raw success rates"
    )
    caption = (
        f"Aggregate final scores of experiment {experiment} over "
        f"{', '.join(env_name(e) for e in scores.envs)}: a run's score is its last evaluation's "
        f"success rate, {norm}. (a) Interquartile mean with a 95% stratified-bootstrap "
        f"percentile interval; "
        + (
            f"(b) probability that {ref} scores higher than each algorithm (Mann-Whitney, "
            "averaged over envs), 95% CI; "
            if show_poi
            else ""
        )
        + f"({'c' if show_poi else 'b'}) performance profiles (fraction of runs scoring above τ) "
        f"with pointwise 95% CI bands. Bootstraps: {metrics.REPS} resamples, "
        f"np.random.default_rng({metrics.BOOTSTRAP_SEED}) per interval (Agarwal et al. 2021)."
        + (" Notes: " + "; ".join(scores.notes) + "." if scores.notes else "")
    )
    return paths, caption


# ------------------------------------------------------------------------------ multi-UAV
MULTI_PANELS = (
    ("success_rate", style.INDIVIDUAL_SUCCESS, "(a) individual success"),
    ("team_success_rate", style.TEAM_SUCCESS, "(b) team success"),
    ("collision_rate", style.COLLISION_RATE, "(c) collision rate"),
)


def _multi_labels(view: View, env: str) -> list[str]:
    """The env's labels by number of UAVs, then label order."""
    return sorted(
        view.labels(env),
        key=lambda lab: (
            n if math.isfinite(n := metrics.n_agents(view, env, lab)) else math.inf,
            style.label_key(lab),
        ),
    )


def _rows_by_n(entries: dict[str, float]) -> tuple[list[str], int]:
    """Legend texts (text -> number of UAVs, in order) reordered so that each legend row holds
    one number of UAVs (matplotlib fills legends column by column), and the column count;
    plain order (at most 3 columns) if the numbers of runs per UAV count differ."""
    texts = list(entries)
    groups: dict[float, list[str]] = {}
    for text, n in entries.items():
        groups.setdefault(n, []).append(text)
    rows = list(groups.values())
    ncol = len(rows[0])
    if any(len(r) != ncol for r in rows) or ncol > 4:
        return texts, min(len(texts), 3)
    return [row[c] for c in range(ncol) for row in rows], ncol


@styled
def multi_agent_curves(results: Results, out: Path) -> tuple[list[Path], str]:
    view = select(results, MULTI_AGENT)
    if view is None:
        raise Skip(str(multi_agent_missing(results)))
    envs = view.envs()
    fig = style.figure(style.DOUBLE_COLUMN, 2.8)
    axes = fig.subplots(1, len(MULTI_PANELS))
    handles: dict[str, Any] = {}
    order: dict[str, float] = {}  # legend text -> number of UAVs
    for ax, (column, ylabel, title) in zip(axes, MULTI_PANELS, strict=True):
        drawn = 0
        for env in envs:
            for label in _multi_labels(view, env):
                curve = metrics.eval_curve(view, env, label, column)
                text = _label(view, env, label)
                if len(envs) > 1:
                    text += f" ({env_name(env)})"
                order.setdefault(text, metrics.n_agents(view, env, label))
                if curve.empty:
                    continue
                _band(
                    ax,
                    curve["episode"],
                    curve["mean"],
                    curve["std"],
                    style.colour(label),
                    style.linestyle(label),
                    text,
                    clip=(0.0, 1.0),
                )
                drawn += 1
        if not drawn:
            ax.text(0.5, 0.5, f"no {column} in eval.csv", transform=ax.transAxes, ha="center")
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(lab, h)
        _episode_axis(ax)
        ax.set_ylabel(ylabel)
        ax.set_ylim(-0.02, 1.02)
        ax.set_title(title)
    order = {t: n for t, n in order.items() if t in handles}
    if order:
        texts, ncol = _rows_by_n(order)
        fig.legend([handles[t] for t in texts], texts, loc="outside lower center", ncol=ncol)
    fig.suptitle(f"Experiment {MULTI_AGENT}: {', '.join(env_name(e) for e in envs)}")
    paths = style.save(fig, out, "multi_agent_curves")
    seeds = "; ".join(_seed_note(view, env, _multi_labels(view, env)) for env in envs)
    seeds = seeds[:1].upper() + seeds[1:]
    caption = (
        f"Multi-UAV learning curves of experiment {MULTI_AGENT} on "
        f"{', '.join(env_name(e) for e in envs)}: greedy evaluation on the fixed joint "
        "evaluation episodes vs training episodes. (a) Individual success: fraction of UAVs "
        "that reached their own goal; (b) team success: fraction of episodes in which every "
        "UAV reached its goal; (c) collision rate: fraction of UAVs that collided with another "
        "UAV. Lines: mean over seeds; bands: ±1 std (ddof = 0, clipped to [0, 1]); diverged "
        "seeds excluded. Colour by algorithm (parameter sharing across UAVs), line style by "
        "number of UAVs: n=2 solid, n=3 dashed. "
        f"{seeds}.{_diverged_note(view)}{_source_note(view)}"
    )
    return paths, caption


def uav_outcome(uav: dict[str, Any], half: float) -> str:
    """``"reached"``, ``"collided"``, ``"left field"`` (ended outside the field) or
    ``"timeout"``."""
    if uav.get("success"):
        return "reached"
    if uav.get("collided"):
        return "collided"
    last = uav["steps"][-1]
    if max(abs(float(last["x"])), abs(float(last["y"]))) > half:
        return "left field"
    return "timeout"


def _uav_length(uav: dict[str, Any]) -> int:
    return int(uav.get("length", sum(s.get("k") is not None for s in uav["steps"])))


def draw_multi_episode(ax: Axes, doc: dict[str, Any]) -> None:
    """Field; per UAV (own colour): target area (light tint), goal, trajectory, heading every
    :data:`HEADING_EVERY` steps, start square, a cross where it collided; outcome legend."""
    half = float(doc.get("field_half_size", 100.0))
    radius = float(doc.get("goal_radius", 10.0))
    ax.add_patch(
        Rectangle((-half, -half), 2 * half, 2 * half, fill=False, edgecolor="black", lw=0.8)
    )
    arrow = 0.045 * half
    handles = []
    for j, uav in enumerate(doc["uavs"]):
        c = style.uav_colour(j)
        steps = uav["steps"]
        xs = np.array([float(s["x"]) for s in steps])
        ys = np.array([float(s["y"]) for s in steps])
        heads = np.array([float(s["heading"]) for s in steps])
        gx, gy = (float(v) for v in uav["goal"])
        ax.add_patch(
            Circle(
                (gx, gy),
                radius,
                facecolor=style.tint(c),
                edgecolor=c,
                lw=0.8,
                linestyle="--",
                zorder=1,
            )
        )
        ax.plot([gx], [gy], marker="*", color=c, markersize=6, linestyle="none", zorder=2)
        ax.plot(xs, ys, color=c, lw=1.2, zorder=5)
        every = slice(0, len(steps), HEADING_EVERY)
        ax.quiver(
            xs[every],
            ys[every],
            arrow * np.cos(heads[every]),
            arrow * np.sin(heads[every]),
            angles="xy",
            scale_units="xy",
            scale=1.0,
            color=c,
            width=0.004,
            headwidth=4,
            headlength=4.5,
            zorder=4,
        )
        ax.plot(
            [xs[0]],
            [ys[0]],
            marker="s",
            color=c,
            markeredgecolor="black",
            markeredgewidth=0.5,
            markersize=4,
            linestyle="none",
            zorder=6,
        )
        outcome = uav_outcome(uav, half)
        if uav.get("collided"):
            ax.plot(
                [xs[-1]],
                [ys[-1]],
                marker="X",
                color=c,
                markeredgecolor="black",
                markeredgewidth=0.6,
                markersize=8,
                linestyle="none",
                zorder=7,
            )
        handles.append(
            Line2D(
                [],
                [],
                color=c,
                lw=1.2,
                label=f"{uav.get('agent', f'uav_{j}')}: {outcome} ({_uav_length(uav)} steps)",
            )
        )
    handles += [
        Line2D([], [], color="black", marker="s", markersize=4, linestyle="none", label="start"),
        Line2D(
            [],
            [],
            color="black",
            marker=r"$\rightarrow$",
            linestyle="none",
            markersize=7,
            label=f"heading (every {HEADING_EVERY} steps)",
        ),
        Line2D(
            [], [], color="#777777", marker="*", markersize=6, lw=0.8, ls="--", label="target area"
        ),
        Line2D(
            [],
            [],
            color="#777777",
            marker="X",
            markeredgecolor="black",
            markersize=6,
            linestyle="none",
            label="collision",
        ),
    ]
    ax.set_xlim(-1.05 * half, 1.05 * half)
    ax.set_ylim(-1.05 * half, 1.05 * half)
    ax.set_aspect("equal")
    ax.set_xlabel(style.POSITION_X)
    ax.set_ylabel(style.POSITION_Y)
    ax.figure.legend(handles=handles, loc="outside lower center", ncol=2, fontsize=6)


def multi_episode_name(stem: str) -> str:
    """``"multi_HER-PDQN_n=3"`` -> ``"multi_agent_episode_HER-PDQN_n=3"``."""
    return "multi_agent_episode_" + stem.removeprefix(MULTI_PREFIX)


def _multi_caption(doc: dict[str, Any]) -> str:
    half = float(doc.get("field_half_size", 100.0))
    parts = []
    for j, uav in enumerate(doc["uavs"]):
        outcome = uav_outcome(uav, half)
        verb = {
            "reached": "reached its goal in",
            "collided": "collided after",
            "left field": "left the field after",
        }.get(outcome, "timed out after")
        parts.append(f"{uav.get('agent', f'uav_{j}')} {verb} {_uav_length(uav)} steps")
    return (
        f"Greedy joint episode of {doc.get('label', '?')} ({len(doc['uavs'])} UAVs, shared "
        f"policy; experiment {doc.get('experiment', '?')}, seed {doc.get('seed', '?')}) on "
        f"{env_name(str(doc.get('env', '?')))}: {'; '.join(parts)}; team success: "
        f"{'yes' if doc.get('team_success') else 'no'}. Each UAV in its own colour: line: "
        f"trajectory; square: start; arrows: heading every {HEADING_EVERY} steps; star and "
        f"light disc with dashed rim: its goal and target area (radius "
        f"{fmt_m(doc.get('goal_radius', 10.0))} m); cross: collision with another UAV "
        f"(within {fmt_m(doc.get('collision_distance', float('nan')))} m)."
    )


def fmt_m(x: Any) -> str:
    try:
        value = float(x)
    except (TypeError, ValueError):
        return "?"
    return f"{value:g}" if math.isfinite(value) else "?"


@styled
def multi_episode_figure(results: Results, out: Path, stem: str) -> tuple[list[Path], str]:
    doc = results.multi_trajectories[stem]
    fig = style.figure(style.SINGLE_COLUMN, 4.2)
    ax = fig.subplots()
    draw_multi_episode(ax, doc)
    team = "team success" if doc.get("team_success") else "no team success"
    ax.set_title(f"{style.algo_name(str(doc.get('label', '')))}: {team}")
    paths = style.save(fig, out, multi_episode_name(stem))
    return paths, _multi_caption(doc)


def _multi_jobs(
    results: Results, out: Path, verbose: bool
) -> list[tuple[str, Callable[[], tuple[list[Path], str]]]]:
    """The multi-UAV figure jobs; a skip entry for absent episodes of present runs."""
    why = multi_agent_missing(results)
    if why and not results.multi_trajectories:
        if verbose:
            print(f"skipped multi-UAV figures: {why}")
        return []
    jobs: list[tuple[str, Callable[[], tuple[list[Path], str]]]] = [
        ("multi_agent_curves", lambda: multi_agent_curves(results, out))
    ]
    for stem in sorted(results.multi_trajectories):
        jobs.append(
            (multi_episode_name(stem), lambda n=stem: multi_episode_figure(results, out, n))
        )
    if not results.multi_trajectories:
        jobs.append(("multi_agent_episode", _no_multi_trajectory))
    return jobs


def _no_multi_trajectory() -> tuple[list[Path], str]:
    raise Skip(f"no trajectories/{MULTI_PREFIX}*.json (written by `python -m benchmark rollouts`)")


# -------------------------------------------------------------------------------- driver
def build_figures(results: Results, out: Path, verbose: bool = True) -> FigureLog:
    """Draw every figure the results allow into ``out``; write ``out/figures.json``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    log = FigureLog()
    jobs: list[tuple[str, Callable[[], tuple[list[Path], str]]]] = [
        ("fig3", lambda: fig3(results, out)),
        ("fig4", lambda: fig4(results, out)),
        ("fig5", lambda: fig5(results, out)),
    ]
    for experiment in experiments(results):
        if experiment not in OWN_CURVES:  # Figs. 3 and 4 (b), multi_agent_curves
            jobs.append((f"curves_{experiment}", lambda e=experiment: curves(results, out, e)))
        jobs.append((f"aggregate_{experiment}", lambda e=experiment: aggregate(results, out, e)))
    for name in sorted(results.trajectories):
        if name != "fig5":
            jobs.append((f"trajectories_{name}", lambda n=name: trajectory_figure(results, out, n)))
    jobs += _multi_jobs(results, out, verbose)
    for name, make in jobs:
        try:
            paths, caption = make()
        except Skip as why:
            log.skipped.append({"name": name, "reason": str(why)})
            if verbose:
                print(f"skipped {name}: {why}")
            continue
        files = [p.name for p in paths]
        log.made.append({"name": name, "files": files, "caption": caption})
        if verbose:
            print(f"wrote {', '.join(str(p) for p in paths)}")
    (out / "figures.json").write_text(log.as_json())
    return log
