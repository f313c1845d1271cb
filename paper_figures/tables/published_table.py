"""Our algorithms against the published tables on Platform and Robot Soccer Goal:
``<results>/tables/published.{md,csv}``, one row per published number
(:mod:`paper_figures.verdicts.published_comparison`), with its source, ours beside it where
the store has the run, and the verdict; then our runs with no published number, the start's
section (:mod:`paper_figures.verdicts.published_start`), MP-DQN's code choices
(:mod:`paper_figures.verdicts.published_code_choices`) and MP-DQN's own code beside ours, on
the original envs and on our ports (:mod:`paper_figures.verdicts.published_code`). Written
when the store has a run on either env."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from paper_figures.data.formatting import (
    csv_text,
    env_name,
    fmt,
    fmt_difference,
    markdown_table,
    write_text,
)
from paper_figures.data.load import Results
from paper_figures.verdicts.peer_comparison import RULE as PEER_RULE
from paper_figures.verdicts.published_code import SOURCE as CODE_SOURCE
from paper_figures.verdicts.published_code import (
    CodeRow,
    EnvRow,
    code_rows,
    env_finding,
    env_rows,
    launchers_text,
    refs,
    sources_text,
)
from paper_figures.verdicts.published_code import finding as code_finding
from paper_figures.verdicts.published_code_choices import ChoiceRow, choice_rows
from paper_figures.verdicts.published_comparison import (
    RULE,
    Ours,
    Published,
    PublishedRow,
    UnpublishedRow,
    published_rows,
    unpublished_rows,
)
from paper_figures.verdicts.published_start import StartRow, finding, start_rows

STANDARD_ENVS = ("PAMDP/Platform-v0", "PAMDP/Goal-v0")
PUBLISHED_COLUMNS = [
    "env", "algorithm", "metric", "env_steps", "train_episodes", "source", "locator",
    "published_runs",
    "published_mean", "published_std", "ours_seeds", "ours_mean", "ours_std", "ours_ci_low",
    "ours_ci_high", "ours_iqm", "ours_iqm_low", "ours_iqm_high", "verdict", "ours_missing",
]  # fmt: skip
PUBLISHED_HEADER = [
    "env",
    "algorithm",
    "published mean ± std (runs; source)",
    "ours: seeds, mean ± std, 95% CI of the mean, IQM [95% CI]",
    "verdict",
]


def _ours_text(o: Ours | str) -> str:
    if isinstance(o, str):
        return f"- ({o})"
    mean, lo, hi = o.ci
    iqm, ilo, ihi = o.iqm
    return (
        f"{o.values.size}, {fmt(mean, 3)} ± {fmt(o.std, 3)}, [{fmt(lo, 3)}, {fmt(hi, 3)}], "
        f"{fmt(iqm, 3)} [{fmt(ilo, 3)}, {fmt(ihi, 3)}]"
    )


def _published_cell(p: Published) -> str:
    spread = "" if p.std is None else f" ± {fmt(p.std, 2)}"
    decimals = 3 if p.std is None else 2  # as published: 0.987 alone, 0.93 ± 0.05
    runs = "runs not given" if p.runs is None else str(p.runs)
    return f"{fmt(p.mean, decimals)}{spread} ({runs}; {p.source})"


def display_rows(rows: Sequence[PublishedRow]) -> list[list[str]]:
    return [
        [
            env_name(r.published.env),
            r.published.algorithm,
            _published_cell(r.published),
            _ours_text(r.ours),
            f"**{r.verdict}**" if r.verdict != "-" else "-",
        ]
        for r in rows
    ]


def _cell(value: float | None) -> str:
    return "" if value is None else repr(value)


def csv_rows(rows: Sequence[PublishedRow]) -> list[list[str]]:
    out = []
    for r in rows:
        p, o = r.published, r.ours
        ours = (
            ["", "", "", "", "", "", "", ""]
            if isinstance(o, str)
            else [str(o.values.size), fmt(o.ci[0], 4), fmt(o.std, 4), fmt(o.ci[1], 4),
                  fmt(o.ci[2], 4), *(fmt(x, 4) for x in o.iqm)]
        )  # fmt: skip
        out.append(
            [p.env, p.algorithm, p.metric, _cell(p.env_steps), _cell(p.train_episodes),
             p.source, p.locator,
             _cell(p.runs), repr(p.mean), _cell(p.std), *ours, r.verdict,
             o if isinstance(o, str) else ""]
        )  # fmt: skip
    return out


def published_markdown(rows: Sequence[PublishedRow]) -> str:
    measures = sorted({f"{env_name(r.published.env)}: {r.published.measure}" for r in rows})
    notes = (
        f"Measures: {'; '.join(measures)}. Budgets as published: HyAR's Platform 200,000 env "
        "steps and Goal 300,000 (`standard_hyar`), MP-DQN's 20,000 training episodes "
        f"(`standard_mpdqn`). Verdict: ours {RULE}. MP-DQN's own results table (Bester, "
        "James and Konidaris 2019; its rows for P-DQN, SP-DQN, PA-DDPG and Q-PAMDP, with "
        "standard deviations) could not be read: its MP-DQN numbers are those of Papers with "
        "Code's entries of the paper, and no other number of it is used."
    )
    return markdown_table(PUBLISHED_HEADER, display_rows(rows)) + "\n" + notes + "\n"


UNPUBLISHED_HEADER = ["protocol", "env", "algorithm", PUBLISHED_HEADER[3]]


def unpublished_markdown(rows: Sequence[UnpublishedRow]) -> str:
    """Our runs under a published protocol that its source gives no number for, measured as
    that protocol's published rows on the env are; empty without such runs."""
    if not rows:
        return ""
    body = [[f"`{r.experiment}`", env_name(r.env), r.algorithm, _ours_text(r.ours)] for r in rows]
    return (
        "\n## Ours under a published protocol, with no published number\n\n"
        + markdown_table(UNPUBLISHED_HEADER, body)
        + "\nEach is measured as the published rows of its protocol and env are (their measure "
        "and budget); with nothing to compare against, there is no verdict.\n"
    )


def _pair_cells(
    env: str, algorithm: str, published: Published | None, a: Ours | str, b: Ours | str
) -> list[str]:
    """The first cells of a row that sets two runs side by side under a published protocol."""
    cell = "-" if published is None else _published_cell(published)
    return [env_name(env), algorithm, cell, _ours_text(a), _ours_text(b)]


START_HEADER = [
    "env",
    "algorithm",
    "published (MP-DQN)",
    "with the start (`standard_mpdqn`): " + PUBLISHED_HEADER[3].removeprefix("ours: "),
    "without it (`standard_start`)",
    "with - without [95% CI]",
    "verdicts with / without",
    "what it shows",
]


def start_markdown(rows: Sequence[StartRow]) -> str:
    """The start section (:mod:`paper_figures.verdicts.published_start`); empty without
    ``standard_start`` runs."""
    if not rows:
        return ""
    body = [
        [
            *_pair_cells(r.env, r.algorithm, r.published, r.with_start, r.without_start),
            fmt_difference(r.difference),
            f"{r.verdict_with} / {r.verdict_without}",
            finding(r),
        ]
        for r in rows
    ]
    return (
        "\n## What the parameter actor's start is worth (MP-DQN's protocol)\n\n"
        + markdown_table(START_HEADER, body)
        + "\nMP-DQN's scripts start the parameter actor at a hand-made policy (a frozen "
        "passthrough layer: Platform's initial parameters, Goal's kick-to and shoot weights; "
        'docs/hyperparameters.md, "The parameter actor\'s start"). `standard_start` is '
        "`standard_mpdqn`'s P-DQN and MP-DQN without it, the one change. Both sides are "
        "measured as the rows above; the difference is of the per-seed means, each side "
        "resampled on its own; the verdicts use the rule above.\n"
    )


CHOICE_HEADER = [
    "env",
    "algorithm",
    "published (MP-DQN)",
    "ours (`standard_mpdqn`): " + PUBLISHED_HEADER[3].removeprefix("ours: "),
    "with one of MP-DQN's code choices (`standard_mpdqn_code_choices`)",
    "with - ours [95% CI]",
    "verdicts ours / with",
    "what it shows",
]


def choice_markdown(rows: Sequence[ChoiceRow]) -> str:
    """The code-choice section (:mod:`paper_figures.verdicts.published_code_choices`); empty
    without ``standard_mpdqn_code_choices`` runs."""
    if not rows:
        return ""
    body = [
        [
            *_pair_cells(r.env, f"{r.algorithm}, {r.choice}", r.published, r.ours, r.with_choice),
            fmt_difference(r.difference),
            f"{r.verdict_ours} / {r.verdict_with}",
            r.finding(),
        ]
        for r in rows
    ]
    return (
        "\n## Which of MP-DQN's code choices matters (MP-DQN's protocol)\n\n"
        + markdown_table(CHOICE_HEADER, body)
        + "\nWhere MP-DQN's code and ours differ, `standard_mpdqn_code_choices` runs our "
        "MP-DQN with one of its choices at a time, then the first two together "
        "(`variants/mpdqn_code.py`; docs/experiments.md, \"Which of MP-DQN's choices matters "
        'on Platform"): the parameters stored unclipped, the time limit stored as terminal, '
        "Ornstein-Uhlenbeck noise on the chosen action's parameters. MP-DQN's update after "
        "every env step is not among them. Both sides are measured as the rows above; the "
        "difference is of the per-seed means, each side resampled on its own; the verdicts "
        "use the rule above.\n"
    )


CODE_HEADER = [
    "env",
    "algorithm",
    "published (MP-DQN)",
    f"their code, run here ({CODE_SOURCE}): " + PUBLISHED_HEADER[3].removeprefix("ours: "),
    "ours (`standard_mpdqn`)",
    "ours - theirs [95% CI]",
    "verdicts: theirs / ours vs published; ours vs theirs",
    "what it shows",
]


def code_markdown(rows: Sequence[CodeRow]) -> str:
    """The section of MP-DQN's own code (:mod:`paper_figures.verdicts.published_code`); empty
    without its imported runs."""
    if not rows:
        return ""
    body = [
        [
            *_pair_cells(r.env, r.algorithm, r.published, r.theirs, r.ours),
            fmt_difference(r.difference),
            f"{r.theirs_vs_published} / {r.ours_vs_published}; {r.ours_vs_theirs}",
            code_finding(r),
        ]
        for r in rows
    ]
    return (
        "\n## Against MP-DQN's own code, run here\n\n"
        + markdown_table(CODE_HEADER, body)
        + "\nTheir side is cycraig/MP-DQN's run script for the env (`run_goal_pdqn.py`, "
        "`run_platform_pdqn.py`) at its defaults, 20,000 training episodes and 1000 greedy "
        "evaluation episodes per seed, run in a venv of its own stack (docs/envs.md, \"MP-DQN's "
        f'own code on Goal"), {sources_text(refs(r.theirs for r in rows))}. Both sides are '
        "measured as the rows above. Verdicts against the published number use the rule "
        "above; ours against theirs: "
        f"{PEER_RULE.text}.\n"
    )


ENV_HEADER = [
    "env",
    "algorithm",
    "their code on the original env (gym-goal, gym-platform): "
    + PUBLISHED_HEADER[3].removeprefix("ours: "),
    "their code on our port",
    "ours on our port (`standard_mpdqn`)",
    "env change: on our port - on the original [95% CI]",
    "agent change: ours - theirs, on our port [95% CI]",
    "what it shows",
]


def env_markdown(rows: Sequence[EnvRow]) -> str:
    """The section of MP-DQN's own code on our port (:func:`published_code.env_rows`); empty
    without its imported runs."""
    if not rows:
        return ""
    body = [
        [
            env_name(r.env),
            r.algorithm,
            _ours_text(r.theirs),
            _ours_text(r.on_ours),
            _ours_text(r.ours),
            f"{fmt_difference(r.env_change)}: {r.env_verdict}",
            f"{fmt_difference(r.agent_change)}: {r.agent_verdict}",
            env_finding(r),
        ]
        for r in rows
    ]
    return (
        "\n## MP-DQN's own code on our port: the env change and the agent change\n\n"
        + markdown_table(ENV_HEADER, body)
        + "\nThe same script, options and seeds as the section above, with our port where it "
        f"builds the original env and its wrappers ({launchers_text(refs(r.on_ours for r in rows))}"
        '; docs/envs.md, "MP-DQN\'s own code on our Goal" and "... on our Platform"), '
        f"{sources_text(refs(r.on_ours for r in rows))}. Each step changes one "
        "thing: the env (their code on both), or the agent and loop (both codes on our port)."
        " A seed number draws other env randomness on each env, so the "
        "sides are not paired. Each verdict is the peer rule on the difference its column "
        "names (for the env change, our port in place of ours and the original env in place "
        f"of theirs): {PEER_RULE.text}.\n"
    )


def write_published(results: Results, out_dir: Path) -> list[Path]:
    """``published.{md,csv}`` if the store has a run on Platform or Goal (else nothing)."""
    if not results.runs["env"].isin(STANDARD_ENVS).any():
        return []
    rows = published_rows(results)
    md = (
        "# Against published tables on Platform and Robot Soccer Goal\n\n"
        + published_markdown(rows)
        + unpublished_markdown(unpublished_rows(results))
        + start_markdown(start_rows(results))
        + choice_markdown(choice_rows(results))
        + code_markdown(code_rows(results))
        + env_markdown(env_rows(results))
    )
    return [
        write_text(out_dir / "published.md", md),
        write_text(out_dir / "published.csv", csv_text(PUBLISHED_COLUMNS, csv_rows(rows))),
    ]
