"""The fuzzy chapter's exercises: the references pass their own checks, the cases cover edges, random
inputs and bad inputs, and plausible wrong answers fail with a message naming the failing input."""

import nbformat
import numpy as np
import pytest

from course_pkg.checker import get_exercise, notebook_exercises, run_checks
from course_pkg.fuzzy import exercises
from course_pkg.fuzzy.pid import PID
from course_pkg.fuzzy.robot import kinematics_step
from course_pkg.fuzzy.sugeno import SugenoController, triangle_memberships
from course_pkg.paths import repo_root

EX = {e.id: e for e in exercises.EXERCISES}


def _failures(result) -> str:
    """Every failing case's line in full (the message lists the first few, cut to 120 characters)."""
    return "\n".join(result.failures)


def test_ids_and_notebook():
    assert list(EX) == ["fuzzy.kinematics_step", "fuzzy.triangle_memberships", "fuzzy.sugeno_output",
                        "fuzzy.pid_voltages", "fuzzy.ir_distance", "fuzzy.anticollision", "fuzzy.avoidance_voltages"]
    assert [e.id for e in exercises.EXERCISES if e.simulation is not None] == ["fuzzy.avoidance_voltages"]
    assert exercises.NOTEBOOKS == {"fuzzy": list(EX)}
    assert [e.id for e in notebook_exercises("fuzzy")] == list(EX)
    assert get_exercise("fuzzy.sugeno_output").function == "sugeno_output"


def test_kinematics_with_h_read_as_half_the_wheel_base_fails_on_the_spin():
    wrong = run_checks(EX["fuzzy.kinematics_step"], lambda p, vr, vl, dt, b: kinematics_step(p, vr, vl, dt, b / 2))
    assert wrong.status == "failed" and 0 < wrong.points < wrong.max_points
    spin = next(line for line in wrong.failures if "spin in place" in line)
    assert "v_right=0.1, v_left=-0.1, dt=1, wheel_base=0.36" in spin
    assert "expected array([0. , 0. , 0.5556])" in spin and "returned array([0. , 0. , 1.1111])" in spin
    doubled = run_checks(EX["fuzzy.kinematics_step"], lambda p, vr, vl, dt, b: kinematics_step(p, vr, vl, dt, 2 * b))
    assert doubled.status == "failed" and "spin in place" in _failures(doubled)


def test_the_spin_case_expects_the_corrected_eq_3():
    """θ(k+1) = θ(k) + Δt (V_R − V_L) / b: a spin at ±0.1 m/s on b = 0.36 m turns 0.2/0.36 rad in 1 s."""
    ex = EX["fuzzy.kinematics_step"]
    spin = next(c for c in ex.cases(1) if c.label.startswith("spin in place"))
    assert ex.expected(spin).value == pytest.approx([0.0, 0.0, 0.2 / 0.36])


def test_sugeno_with_min_instead_of_product_fails():
    def with_min(e, de, e_range, de_range, outputs):
        return SugenoController(e_range=e_range, de_range=de_range, outputs=tuple(outputs), t_norm="min")(e, de)

    result = run_checks(EX["fuzzy.sugeno_output"], with_min)
    assert result.status == "failed"
    assert "between centres" in _failures(result) and "expected -0.025, got -0.0666667" in _failures(result)
    # on the set centres one rule fires alone, so the minimum and the product agree there
    assert "all 25 pairs of set centres" not in _failures(result)


def test_sugeno_with_table_ii_transposed_fails_on_the_off_diagonal_pairs():
    from course_pkg.fuzzy.sugeno import TABLE_II

    transposed = tuple(zip(*TABLE_II))

    def wrong(e, de, e_range, de_range, outputs):
        return SugenoController(e_range=e_range, de_range=de_range, outputs=tuple(outputs), table=transposed)(e, de)

    result = run_checks(EX["fuzzy.sugeno_output"], wrong)
    assert result.status == "failed" and "e = ZE, de = NB" in _failures(result)


def test_pid_with_anti_windup_or_a_derivative_kick_fails():
    def anti_windup(errors, kp, ki, kd, period, limit):
        e = np.asarray(errors, dtype=float)
        if e.ndim != 1:
            raise ValueError("errors must be 1-D")
        pid = PID(kp, ki, kd, period, limit, anti_windup=True)
        return np.array([pid(float(x)) for x in e])

    result = run_checks(EX["fuzzy.pid_voltages"], anti_windup)
    assert result.status == "failed" and "no anti-windup" in _failures(result)

    def kick(errors, kp, ki, kd, period, limit):
        u = exercises.pid_voltages(errors, kp, ki, kd, period, limit)
        e = np.asarray(errors, dtype=float)
        if len(e):
            u[0] = np.clip(u[0] - kd * e[0] / period, -limit, limit)   # de_0 = e_0 / T
        return u

    result = run_checks(EX["fuzzy.pid_voltages"], kick)
    assert result.status == "failed" and "no derivative kick" in _failures(result)


def test_memberships_without_shoulders_fail():
    def no_shoulders(x, centres):
        mu = triangle_memberships(x, centres)
        c = np.asarray(centres, dtype=float)
        x = np.asarray(x, dtype=float)
        mu[..., 0] = np.where(x < c[0], 0.0, mu[..., 0])
        mu[..., -1] = np.where(x > c[-1], 0.0, mu[..., -1])
        return mu

    result = run_checks(EX["fuzzy.triangle_memberships"], no_shoulders)
    assert result.status == "failed" and "shoulders" in _failures(result)


def _noiseless_calibration():
    from course_pkg.fuzzy.robot import Infrared

    ir = Infrared.from_model()
    d = np.linspace(0.1, 0.8, 8)
    return ir, d, ir.voltage_k / (d + ir.voltage_d0)


def test_ir_calibration_recovers_the_chapter_curve_found_by_scipy_curve_fit():
    """Noiseless samples: scipy's nonlinear fit of V = k / (d + d0) and the reference's line give the
    same curve, and the reference converts voltages as the chapter's sensor does."""
    from scipy.optimize import curve_fit

    ir, d, v = _noiseless_calibration()
    (k, d0), _ = curve_fit(lambda x, k, d0: k / (x + d0), d, v, p0=(0.2, 0.0))
    assert (k, d0) == pytest.approx((0.3309, 0.02727), rel=1e-6)
    volts = np.array([0.3, 0.45, 0.9, 1.7, 2.5, 2.9])
    expected = np.clip(k / volts - d0, 0.1, 0.8)
    assert exercises.ir_distance(volts, d, v) == pytest.approx(expected, rel=1e-9)
    assert exercises.ir_distance(volts, d, v) == pytest.approx(ir.distance(volts), rel=1e-9)


def test_ir_calibration_on_noisy_samples_is_scipy_linregress_of_the_reciprocal_voltage():
    from scipy.stats import linregress

    ex = EX["fuzzy.ir_distance"]
    case = next(c for c in ex.cases(3) if c.label.startswith("noisy samples: the least-squares"))
    volts, d, v = case.args
    fit = linregress(d, 1.0 / v)
    k, d0 = 1.0 / fit.slope, fit.intercept / fit.slope
    assert ex.expected(case).value == pytest.approx(np.clip(k / volts - d0, d.min(), d.max()), rel=1e-9)
    # the other regression (d on 1/V) is a different line on these samples: the case tells them apart
    other = linregress(1.0 / v, d)
    assert not np.allclose(np.clip(other.slope / volts + other.intercept, d.min(), d.max()),
                           ex.expected(case).value, rtol=1e-4)


def test_ir_with_the_other_regression_or_the_rated_range_fails():
    def d_on_reciprocal_v(voltage, distances, voltages):
        d, v = np.asarray(distances, dtype=float), np.asarray(voltages, dtype=float)
        if len(d) != len(v) or len(np.unique(d)) < 2 or np.any(v <= 0) or np.any(d < 0):
            raise ValueError("bad calibration")
        slope, icpt = np.polyfit(1.0 / v, d, 1)                   # d = k (1/V) - d0
        if slope <= 0:
            raise ValueError("rising")
        x = np.asarray(voltage, dtype=float)
        if not np.all(np.isfinite(x)):
            raise ValueError("voltage")
        with np.errstate(divide="ignore"):
            out = np.where(x > 0, slope / np.where(x > 0, x, 1.0) + icpt, d.max())
        return np.clip(out, d.min(), d.max())

    result = run_checks(EX["fuzzy.ir_distance"], d_on_reciprocal_v)
    assert result.status == "failed" and 0 < result.points < result.max_points
    assert "noisy samples: the least-squares" in _failures(result)
    assert "noiseless samples" not in _failures(result)              # on exact samples both lines agree

    def rated_range(voltage, distances, voltages):
        out = exercises.ir_distance(voltage, distances, voltages)
        from course_pkg.fuzzy.robot import calibrate_infrared

        ir = calibrate_infrared(distances, voltages)
        x = np.asarray(voltage, dtype=float)
        with np.errstate(divide="ignore"):
            raw = np.where(x > 0, ir.voltage_k / np.where(x > 0, x, 1.0) - ir.voltage_d0, 0.8)
        return np.clip(raw, 0.1, 0.8) + 0 * out                      # the data sheet's 10-80 cm, not the samples'

    result = run_checks(EX["fuzzy.ir_distance"], rated_range)
    assert result.status == "failed" and "beyond the calibrated range" in _failures(result)


# The reconstructed Fig. 8, written out by hand for every (FS, LS - RS, heading) cell: (V, dV) in V.
# Rows FS NEAR, MID, FAR; inside, balance RFREE, EVEN, LFREE; inside, heading RIGHT, AHEAD, LEFT.
HAND_FIG8 = {
    "NEAR": {"RFREE": [(-1.5, -5.0)] * 3, "EVEN": [(-1.5, -5.0), (-1.5, -5.0), (-1.5, 5.0)], "LFREE": [(-1.5, 5.0)] * 3},
    "MID": {"RFREE": [(3.0, -5.0)] * 3, "EVEN": [(3.0, -5.0), (3.0, -5.0), (3.0, 5.0)], "LFREE": [(3.0, 5.0)] * 3},
    "FAR": {"RFREE": [(6.0, -5.0)] * 3, "EVEN": [(6.0, -1.0), (6.0, 0.0), (6.0, 1.0)], "LFREE": [(6.0, 5.0)] * 3},
}
FS_C, B_C, H_C = (0.9, 1.8, 2.4), (-0.3, 0.0, 0.3), (-np.pi / 8, 0.0, np.pi / 8)


def _tri(x, c, k):
    """Membership of scalar x in set k of the shouldered triangles at the centres c, by cases."""
    if k == 0 and x <= c[0] or k == len(c) - 1 and x >= c[-1]:
        return 1.0
    if k > 0 and c[k - 1] <= x <= c[k]:
        return (x - c[k - 1]) / (c[k] - c[k - 1])
    if k < len(c) - 1 and c[k] <= x <= c[k + 1]:
        return (c[k + 1] - x) / (c[k + 1] - c[k])
    return 0.0


def _hand_anticollision(d, heading, wrap=True):
    """Scalar brute force over the 27 hand cells: sums by name, product AND, weighted mean."""
    C, D, E, F, G, H, I = (float(x) for x in d)
    ls, fs, rs = C + D + E, E + F + G, G + H + I
    phi = (heading + np.pi) % (2 * np.pi) - np.pi if wrap else heading
    num_v = num_dv = den = 0.0
    for i, fs_term in enumerate(("NEAR", "MID", "FAR")):
        for j, b_term in enumerate(("RFREE", "EVEN", "LFREE")):
            for k in range(3):
                w = _tri(fs, FS_C, i) * _tri(ls - rs, B_C, j) * _tri(phi, H_C, k)
                v, dv = HAND_FIG8[fs_term][b_term][k]
                num_v, num_dv, den = num_v + w * v, num_dv + w * dv, den + w
    return ls, fs, rs, num_v / den, num_dv / den


def _readings(fs, balance):
    """Seven distances C..I with E = F = G = FS/3 and (C + D) - (H + I) = balance."""
    side = 0.8 - abs(balance) / 2
    left, right = (0.8, side) if balance >= 0 else (side, 0.8)
    return np.array([left, left, fs / 3, fs / 3, fs / 3, right, right])


def test_anticollision_at_every_cell_centre_is_the_hand_table():
    for i, fs_term in enumerate(("NEAR", "MID", "FAR")):
        for j, b_term in enumerate(("RFREE", "EVEN", "LFREE")):
            for k in range(3):
                d = _readings(FS_C[i], B_C[j])
                ls, fs, rs, v, dv = exercises.anticollision(d, H_C[k])
                assert fs == pytest.approx(FS_C[i]) and ls - rs == pytest.approx(B_C[j], abs=1e-12)
                assert (v, dv) == pytest.approx(HAND_FIG8[fs_term][b_term][k], abs=1e-9), (fs_term, b_term, k)


def test_anticollision_between_the_cells_is_the_brute_force_sum():
    rng = np.random.default_rng(4)
    d = rng.uniform(0.1, 0.8, (200, 7))
    heading = rng.uniform(-4.0, 4.0, 200)
    got = np.array(exercises.anticollision(d, heading)).T                    # (200, 5)
    want = np.array([_hand_anticollision(x, h) for x, h in zip(d, heading)])
    assert got == pytest.approx(want, abs=1e-9)
    for case in EX["fuzzy.anticollision"].cases(11):                         # and on every valid case
        out = EX["fuzzy.anticollision"].expected(case)
        if out.error is None and np.ndim(case.args[1]) == 0:
            assert out.value == pytest.approx(_hand_anticollision(case.args[0], case.args[1]), abs=1e-9), case.label


def test_anticollision_wrong_variants_fail_on_their_cases():
    from course_pkg.fuzzy.anticollision import AvoidanceController

    ctl = AvoidanceController()

    def no_double_count(distances, heading):             # LS = C + D, RS = H + I
        ls, fs, rs, _, _ = exercises.anticollision(distances, heading)
        d = np.asarray(distances, dtype=float)
        ls, rs = ls - d[..., 2], rs - d[..., 4]
        return (ls, fs, rs, *ctl(fs, ls - rs, np.asarray(heading, dtype=float)))

    result = run_checks(EX["fuzzy.anticollision"], no_double_count)
    assert result.status == "failed" and "counted twice" in _failures(result)

    def no_wrap(distances, heading):                       # the bearing fuzzified as given: 2π − 0.2 is LEFT
        d, h = np.asarray(distances, dtype=float), np.asarray(heading, dtype=float)
        if d.shape[-1:] != (7,) or np.any(d < 0) or not np.all(np.isfinite(d)) or not np.all(np.isfinite(h)):
            raise ValueError("bad readings")
        rows = [_hand_anticollision(x, float(y), wrap=False)
                for x, y in zip(d.reshape(-1, 7), np.broadcast_to(h, d.shape[:-1]).ravel())]
        out = np.array(rows).T
        return tuple(float(o[0]) for o in out) if d.ndim == 1 else tuple(out)

    result = run_checks(EX["fuzzy.anticollision"], no_wrap)
    assert result.status == "failed" and "wraps" in _failures(result)
    assert "between the sets" not in _failures(result)

    def swapped_balance(distances, heading):               # RS - LS: turns toward the crowded side
        ls, fs, rs, _, _ = exercises.anticollision(distances, heading)
        return (ls, fs, rs, *ctl(fs, rs - ls, np.asarray(heading, dtype=float)))

    result = run_checks(EX["fuzzy.anticollision"], swapped_balance)
    assert result.status == "failed" and "ANY" in _failures(result) and "close on the left" in _failures(result)


def test_stubs_are_not_attempted():
    def stub(*args):
        raise NotImplementedError("Replace this line with your solution.")

    for ex in exercises.EXERCISES:
        assert run_checks(ex, stub).status == "not_attempted"


def test_solutions_are_written_from_the_equations():
    """The solved notebook must not call the package's references (only the checker)."""
    nb = nbformat.read(repo_root() / "solutions" / "fuzzy.ipynb", as_version=4)
    code = "\n".join(c.source for c in nb.cells if c.cell_type == "code")
    imports = [line for line in code.splitlines() if "course_pkg.fuzzy" in line]
    assert imports == ["from course_pkg.fuzzy.plots import draw_segments"], imports   # a plotting helper only
    assert "from course_pkg.checker import check" in code
    assert nb.metadata["course"] == {"chapter": "fuzzy", "notebook": "fuzzy", "role": "solution"}
    for ex in exercises.EXERCISES:
        assert f'check("{ex.id}", {ex.function})' in code
