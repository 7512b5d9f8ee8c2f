"""reproduce/bench/exercises of the shaping chapter: fixed row ids, verdicts, exercise references."""

import numpy as np
import pytest

from course_pkg.checker.exercise import run_checks
from course_pkg.shaping import exercises, reproduce

FIXED_IDS = ["table3.delay.joint1", "table3.delay.joint2", "table3.delay.joint3",
             "table5.delay_mmr_is.joint1", "table5.delay_mmr_is.joint2", "table5.delay_mmr_is.joint3",
             "table4.delay_ace.joint1", "table4.delay_ace.joint2", "table4.delay_ace.joint3",
             "sim.link_peak_unshaped_rad", "sim.link_peak_shaped_rad",
             "modal.freq_rel_error_max", "modal.damping_rel_error_max"]


@pytest.fixture(scope="module")
def rows():
    return {r.id: r for r in reproduce.reproduce(quick=True)}


def test_reproduce_has_the_fixed_row_ids(rows):
    for i in FIXED_IDS:
        assert i in rows, i
        assert isinstance(rows[i].ours, float) and np.isfinite(rows[i].ours)


def test_reproduce_verdicts(rows):
    bad = [r.id for r in rows.values() if not r.ok]
    assert not bad, bad
    assert rows["sim.link_peak_shaped_rad"].ours < 0.2 * rows["sim.link_peak_unshaped_rad"].ours


def test_exercise_references_pass_and_cases_cover_edges():
    ids = {e.id for e in exercises.EXERCISES}
    for need in ("shaping.zv_shaper", "shaping.fmis_zv", "shaping.residual_vibration", "shaping.robust_multimode",
                 "shaping.shaped_derivative", "shaping.poles_from_companion"):
        assert need in ids
    assert exercises.NOTEBOOKS == {"shaping": [e.id for e in exercises.EXERCISES]}
    for e in exercises.EXERCISES:
        result = run_checks(e, e.reference, seed=123)
        assert result.status == "passed", (e.id, result.message)
        labels = [c.label for c in e.cases(7)]
        assert any("edge" in lbl for lbl in labels) and any("random" in lbl for lbl in labels)
        assert any(lbl.startswith("bad input") for lbl in labels)
        assert any(e.expected(c).error == "ValueError" for c in e.cases(7))


def test_a_wrong_zv_fails_the_check():
    def zv_wrong(freq_hz, zeta):          # the undamped period instead of the damped one
        if not 0 < zeta < 1 or freq_hz <= 0:
            raise ValueError("bad")
        K = np.exp(-zeta * np.pi / np.sqrt(1 - zeta ** 2))
        return np.array([1, K]) / (1 + K), np.array([0, 0.5 / freq_hz])

    ex = next(e for e in exercises.EXERCISES if e.id == "shaping.zv_shaper")
    assert run_checks(ex, zv_wrong).status == "failed"


def test_bench_rows():
    from course_pkg.shaping import bench

    rows = {r.id: r for r in bench.run(quick=True)}
    assert set(rows) == {"shaped_command.6joints_10s", "elastic_sim.5s"}
    sim = rows["elastic_sim.5s"]
    assert sim.peer == "real time" and sim.peer_s == 5.0 and sim.n == 5000
    assert abs(sim.ratio - sim.ours_s / 5.0) < 1e-12
