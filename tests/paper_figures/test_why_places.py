"""The why section's reading of one claim's evidence across its places: the same code on the
paper's task and HER-MPDQN's (at the same reading and measure), then the same task with our
code and with HER-MPDQN's results; a measure HER-MPDQN's results lack leaves the second open."""

from __future__ import annotations

from paper_figures.tables.why_table import _together
from paper_figures.verdicts.readings import SAMPLE, STORE
from paper_figures.verdicts.records import Measure, Verdict, Where
from tests.paper_figures.test_claim_records import make

YES, NO, NONE = Verdict.REPRODUCED, Verdict.NOT_REPRODUCED, Verdict.NO_DATA
RETURN, SUCCESS = Measure.TRAINING_RETURN, Measure.EVALUATION_SUCCESS


def _claim(where: Where, verdict: Verdict, measure: Measure = RETURN, reading=STORE):
    return make(where=where, verdict=verdict, measure=measure, reading=reading)


def test_same_code_and_same_task_each_compared() -> None:
    rows = [
        _claim(Where.PAPER_ENV, YES, reading=SAMPLE),  # another reading: not compared
        _claim(Where.PAPER_ENV, NO),
        _claim(Where.PEER_THEIRS, NO),
        _claim(Where.PEER_OURS, NO),
    ]
    assert _together(rows) == [
        "- Together, training return (paper): our code gives 'not reproduced' on both tasks; "
        "its results give 'not reproduced' too: the code does not change it."
    ]


def test_a_verdict_that_changes_with_the_task_or_the_code() -> None:
    rows = [
        _claim(Where.PAPER_ENV, YES),
        _claim(Where.PEER_THEIRS, YES),
        _claim(Where.PEER_OURS, NO),
        _claim(Where.PAPER_ENV, NO, SUCCESS),  # compared with the same measure only
        _claim(Where.PEER_OURS, YES, SUCCESS),
    ]
    assert _together(rows) == [
        "- Together, training return (paper): our code gives 'reproduced' on the paper's task "
        "and 'not reproduced' on HER-MPDQN's: the task (with its budget) changes the verdict; "
        "its results give 'reproduced': on the same task, the code changes it.",
        "- Together, evaluation success (ours): our code gives 'not reproduced' on the paper's "
        "task and 'reproduced' on HER-MPDQN's: the task (with its budget) changes the verdict; "
        "HER-MPDQN's results have no data for it, so whether the code changes it is open.",
    ]


def test_places_without_data_are_left_out() -> None:
    assert _together([_claim(Where.PAPER_ENV, YES), _claim(Where.PEER_OURS, NONE)]) == []
    rows = [
        _claim(Where.PAPER_ENV, NONE),
        _claim(Where.PEER_THEIRS, NONE),
        _claim(Where.PEER_OURS, NO),
    ]
    assert _together(rows) == [
        "- Together, training return (paper): HER-MPDQN's results have no data for it, so "
        "whether the code changes it is open."
    ]
