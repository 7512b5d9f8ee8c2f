"""Every reproduce row's criterion can fail (issue 14, COURSE.md "Command-line contract").

For every chapter that has a ``reproduce`` module (found the way the CLI finds them), its module
must define ``CRITERIA = {row_id: Criterion}`` and ``WRONG = {row_id: (value, "which wrong
implementation gives it")}`` with the same keys, every criterion must reject its wrong value, and
the rows ``reproduce(quick=True)`` returns must be exactly ``CRITERIA``'s keys with
``ok == CRITERIA[id](ours)``. No chapter is skipped: one without CRITERIA/WRONG fails.
"""

from __future__ import annotations

import math

import pytest

from course_pkg import chapter_module
from course_pkg.cli import chapters_with
from course_pkg.report import ROW_KINDS, Criterion

#: Chapters whose CRITERIA/WRONG are written on other branches at the time of writing: fuzzy
#: (branch fuzzy-pid, issue 14) and restaurant (issue 11). Their tests are strict xfails, so they
#: start failing (XPASS) the moment the chapter gains CRITERIA/WRONG: the lead empties this list
#: when merging those branches. Nothing else may be exempted.
EXPECTED_MISSING_UNTIL_MERGE: list[str] = []

#: Chapters whose quick reproduction is too long for this test: the same ``reproduce`` code path
#: with a smaller sweep. Row ids do not depend on these arguments (only on the schemes), so the ids
#: and verdicts proven here are those of ``reproduce(quick=True)``.
SMALLER_RUN = {"localization": dict(quick=True, seeds=1, processes=1, max_time=4.0)}

CHAPTERS = chapters_with("reproduce")


def _params():
    return [pytest.param(c, marks=pytest.mark.xfail(strict=True, reason=f"{c}: CRITERIA/WRONG on another branch"))
            if c in EXPECTED_MISSING_UNTIL_MERGE else c for c in CHAPTERS]


def _tables(chapter):
    mod = chapter_module(chapter, "reproduce")
    assert hasattr(mod, "CRITERIA") and hasattr(mod, "WRONG"), f"{chapter}.reproduce lacks CRITERIA or WRONG"
    return mod, mod.CRITERIA, mod.WRONG


def test_the_chapters_with_reproductions_are_all_here():
    assert {"impedance", "shaping", "localization"} <= set(CHAPTERS)
    assert set(EXPECTED_MISSING_UNTIL_MERGE) <= set(CHAPTERS) | {"vision"}


@pytest.mark.parametrize("chapter", _params())
def test_criteria_and_wrong_values_have_the_same_rows(chapter):
    _, criteria, wrong = _tables(chapter)
    assert criteria and set(wrong) == set(criteria)
    for rid, crit in criteria.items():
        assert isinstance(crit, Criterion) and crit.text, rid
        value, why = wrong[rid]
        assert isinstance(why, str) and why.strip(), rid
        assert math.isfinite(float(value)), rid


@pytest.mark.parametrize("chapter", _params())
def test_every_criterion_rejects_its_wrong_value(chapter):
    _, criteria, wrong = _tables(chapter)
    accepted = {rid: (wrong[rid][0], wrong[rid][1], criteria[rid].text)
                for rid in criteria if criteria[rid](wrong[rid][0])}
    assert not accepted, accepted


@pytest.mark.parametrize("chapter", _params())
def test_reproduce_rows_are_the_criteria_rows_and_ok_is_the_criterion(chapter):
    mod, criteria, _ = _tables(chapter)
    rows = mod.reproduce(**SMALLER_RUN.get(chapter, {"quick": True}))
    ids = [r.id for r in rows]
    assert len(ids) == len(set(ids)), "duplicate row ids"
    assert set(ids) == set(criteria), (set(ids) ^ set(criteria))
    for r in rows:
        assert r.kind in ROW_KINDS, r.id
        assert r.criterion == criteria[r.id].text, r.id
        assert r.ok == criteria[r.id](r.ours), (r.id, r.ours, r.ok)
        if r.kind == "reproduction":
            assert r.paper is not None, f"{r.id}: a reproduction row compares with a number the paper printed"
