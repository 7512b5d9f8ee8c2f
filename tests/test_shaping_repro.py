"""reproduce/bench/exercises of the shaping chapter: fixed row ids, verdicts, exercise references."""

import numpy as np
import pytest

from course_pkg.checker.exercise import run_checks
from course_pkg.shaping import exercises, reproduce

FIXED_IDS = ["table3.delay.joint1", "table3.delay.joint2", "table3.delay.joint3",
             "table5.delay_mmr_is.joint1", "table5.delay_mmr_is.joint2", "table5.delay_mmr_is.joint3",
             "table4.delay_ace.joint1", "table4.delay_ace.joint2", "table4.delay_ace.joint3",
             "claim.delay_reduction_min_pct", "claim.table5_reduction_min_pct",
             "sim.link_peak_unshaped_rad", "sim.link_peak_shaped_over_unshaped", "sim.link_peak_ace_over_unshaped",
             "modal.freq_rel_error_max", "modal.damping_rel_error_max"]


@pytest.fixture(scope="module")
def rows():
    return {r.id: r for r in reproduce.reproduce(quick=True)}


def test_reproduce_has_the_fixed_row_ids(rows):
    for i in FIXED_IDS:
        assert i in rows, i
        assert isinstance(rows[i].ours, float) and np.isfinite(rows[i].ours)


def test_reproduce_has_exactly_the_fixed_ids_in_order(rows):
    assert list(rows) == FIXED_IDS


def test_reproduce_verdicts(rows):
    # Table IV: with T = t_n (eq. 24's own definition) joint 2 reproduces, joints 1 and 3 miss by
    # 0.1 s; MMR-IS-ACE leaves about half the unshaped vibration. Both are shown, not hidden.
    expected_misses = {"table4.delay_ace.joint1", "table4.delay_ace.joint3", "sim.link_peak_ace_over_unshaped"}
    bad = {r.id for r in rows.values() if not r.ok}
    assert bad == expected_misses, bad
    assert rows["sim.link_peak_shaped_over_unshaped"].ours < 0.1


def test_table4_has_no_common_command_duration():
    found = reproduce.table4_search()
    assert all(r["common"] is None for r in found.values())
    # each joint alone has a T that gives its delay: the misses are between joints, not within one
    assert all(all(iv is not None for iv in r["per_joint"]) for r in found.values())


def test_exercise_references_pass_and_cases_cover_edges():
    ids = {e.id for e in exercises.EXERCISES}
    for need in ("shaping.zv_shaper", "shaping.fmis_zv_shaper", "shaping.residual_vibration", "shaping.robust_multimode",
                 "shaping.shaped_derivative", "shaping.modes_from_denominator"):
        assert need in ids
    assert exercises.NOTEBOOKS == {"shaping": [e.id for e in exercises.EXERCISES]}
    for e in exercises.EXERCISES:
        result = run_checks(e, e.reference, seed=123)
        assert result.status == "passed", (e.id, result.message)
        labels = [c.label for c in e.cases(7)]
        assert any("edge" in lbl for lbl in labels) and any("random" in lbl for lbl in labels)
        if e.simulation is not None:      # scenarios of the loop: no bad input (tests/test_shaping_sim_exercise.py)
            continue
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
