"""Exercises of the shaping chapter (notebook ``shaping``), checked against the package's reference
implementations (themselves tested against closed forms and the paper's Table III)."""

from __future__ import annotations

import numpy as np

from course_pkg.checker import Case, Exercise
from course_pkg.checker.simulation import Bound, Simulation
from course_pkg.shaping import shaped_move
from course_pkg.shaping.modal import modes_from_denominator
from course_pkg.shaping.shapers import (convolve_shapers, fmis_zv_shaper, multimode_shaper, residual_vibration,
                                        robust_shaper, shape, shaped_derivatives, zv_shaper)
from course_pkg.validation import positive


def robust_multimode_zv(modes, r_t):
    """Reference of ``shaping.robust_multimode``: for each ``(freq_hz, zeta)`` in ``modes``, ``r_t + 1``
    convolved ZV shapers; all modes convolved together; impulses closer than 1e-9 s merged."""
    if not isinstance(modes, (list, tuple)) or not modes:
        raise ValueError("modes must be a non-empty list of (freq_hz, zeta) pairs")
    out = (np.array([1.0]), np.array([0.0]))
    for f, z in modes:
        out = convolve_shapers(out, robust_shaper(zv_shaper(f, z), r_t))
    return out


def shaped_derivative(derivative, shaper, dt):
    """Reference of ``shaping.shaped_derivative``: the sampled derivative (n,) convolved with a shaper whose
    impulse times are multiples of ``dt`` (held at its first/last value outside the samples)."""
    positive("dt", dt)
    return shape(derivative, shaper, dt)


def _zv_cases(rng):
    cases = [Case((1.0, 0.01), "edge: lightly damped 1 Hz mode"),
             Case((1.806, 0.385), "Table III joint 1 mode"),
             Case((50.0, 0.9), "edge: heavily damped fast mode"),
             Case((2.0, 0.0), "bad input: zeta = 0 must raise ValueError"),
             Case((2.0, 1.0), "bad input: zeta = 1 must raise ValueError"),
             Case((-3.0, 0.1), "bad input: negative frequency must raise ValueError")]
    for _ in range(6):
        cases.append(Case((float(rng.uniform(0.5, 30)), float(rng.uniform(0.005, 0.6))), "random mode"))
    return cases


def _fmis_cases(rng):
    cases = [Case((1.806, 0.385, 1e-3), "Table III joint 1, 1 kHz"),
             Case((10.0, 0.05, 0.02), "edge: only a few impulses (N = 4)"),
             Case((10.0, 0.05, 0.06), "bad input: dt larger than the spacing (N < 2) must raise ValueError"),
             Case((5.0, 1.2, 1e-3), "bad input: zeta > 1 must raise ValueError")]
    for _ in range(6):
        cases.append(Case((float(rng.uniform(1, 20)), float(rng.uniform(0.01, 0.4)), float(rng.choice([1e-3, 2e-3, 5e-3]))),
                          "random mode and sampling period"))
    return cases


def _residual_cases(rng):
    zv = zv_shaper(2.0, 0.1)
    cases = [Case(((np.array([1.0]), np.array([0.0])), 3.0, 0.1), "edge: no shaping leaves all the vibration (1)"),
             Case((zv, 2.0, 0.1), "edge: ZV at its design frequency leaves none"),
             Case((zv, np.linspace(0.5, 4.0, 8), 0.1), "a sensitivity curve (frequency array)"),
             Case((zv, 2.0, 0.0), "edge: undamped plant (zeta = 0 is allowed here)"),
             Case((zv, 2.0, 1.0), "bad input: zeta = 1 must raise ValueError")]
    for _ in range(5):
        n = int(rng.integers(2, 6))
        amps = rng.uniform(0.1, 1.0, n)
        amps /= amps.sum()
        times = np.concatenate([[0.0], np.sort(rng.uniform(0.01, 1.0, n - 1))])
        cases.append(Case(((amps, times), float(rng.uniform(0.3, 10)), float(rng.uniform(0, 0.5))), "random shaper"))
    return cases


def _multimode_cases(rng):
    cases = [Case(([(2.0, 0.1)], 0), "edge: one mode, R_T = 0 is plain ZV"),
             Case(([(2.0, 0.1)], 1), "one mode, R_T = 1 is ZVD"),
             Case(([(1.806, 0.385), (3.612, 0.385)], 2), "two modes, times that coincide must be merged"),
             Case(([(2.0, 0.1)], -1), "bad input: negative R_T must raise ValueError")]
    for _ in range(5):
        m = int(rng.integers(1, 4))
        modes = [(float(rng.uniform(1, 20)), float(rng.uniform(0.01, 0.3))) for _ in range(m)]
        cases.append(Case((modes, int(rng.integers(0, 3))), "random modes and robustness type"))
    return cases


def _derivative_cases(rng):
    dt = 1e-3
    t = np.arange(400) * dt
    s = np.clip(t / 0.3, 0, 1)
    ramp = 3 * s ** 2 - 2 * s ** 3          # a smooth step, and its derivative below
    vel = np.where(t < 0.3, 6 * s * (1 - s) / 0.3, 0.0)
    cases = [Case((vel, (np.array([0.5, 0.5]), np.array([0.0, 0.05])), dt), "velocity of a smooth step, two impulses"),
             Case((ramp, (np.array([1.0]), np.array([0.0])), dt), "edge: the identity shaper"),
             Case((ramp, (np.array([0.25, 0.5, 0.25]), np.array([0.0, 0.1, 0.2])), dt), "a position, ZVD-like shaper"),
             Case((vel, (np.array([0.5, 0.5]), np.array([0.0, 0.0005])), dt),
                  "bad input: impulses closer than dt must raise ValueError")]
    for _ in range(4):
        n = int(rng.integers(2, 5))
        amps = rng.uniform(0.1, 1, n)
        amps /= amps.sum()
        steps = np.concatenate([[0], np.sort(rng.choice(np.arange(1, 200), n - 1, replace=False))])
        cases.append(Case((rng.standard_normal(120).cumsum(), (amps, steps * dt), dt), "random signal and on-grid shaper"))
    return cases


def _poles_cases(rng):
    def denominator(freqs, zetas, dt):
        s = [(-z * 2 * np.pi * f) + 1j * 2 * np.pi * f * np.sqrt(1 - z * z) for f, z in zip(freqs, zetas)]
        zp = np.exp(np.array(s + [np.conj(x) for x in s]) * dt)
        return np.real(np.poly(zp))[::-1].copy()  # alpha_0 .. alpha_p

    cases = [Case((denominator([10.0], [0.05], 1e-2), 1e-2), "edge: one mode"),
             Case((denominator([9.2, 16.4, 32.7], [0.02, 0.044, 0.087], 1 / 90), 1 / 90), "three modes (this arm)"),
             Case((np.array([1.0, 2.0, 0.0]), 0.01), "bad input: leading coefficient 0 must raise ValueError"),
             Case((denominator([5.0], [0.1], 0.01), -0.01), "bad input: negative dt must raise ValueError")]
    for _ in range(5):
        m = int(rng.integers(1, 4))
        dt = float(rng.choice([0.005, 0.01, 0.02]))
        freqs = np.sort(rng.uniform(0.5, 0.4 / dt, m))
        cases.append(Case((denominator(freqs, rng.uniform(0.01, 0.3, m), dt), dt), "random modes"))
    return cases


EXERCISES = [
    Exercise(id="shaping.zv_shaper", function="zv_shaper", reference=zv_shaper, make_cases=_zv_cases, points=2.0,
             summary="ZV amplitudes and times from the constraints (23)"),
    Exercise(id="shaping.fmis_zv_shaper", function="fmis_zv_shaper", reference=fmis_zv_shaper, make_cases=_fmis_cases,
             points=2.0, summary="the FMIS-ZV shaper of eq. (26)"),
    Exercise(id="shaping.residual_vibration", function="residual_vibration", reference=residual_vibration,
             make_cases=_residual_cases, points=2.0, summary="residual vibration of a shaper, eqs. (20)-(22)"),
    Exercise(id="shaping.robust_multimode", function="robust_multimode", reference=robust_multimode_zv,
             make_cases=_multimode_cases, points=2.0, summary="robust multi-mode shaper by convolution (Table I)"),
    Exercise(id="shaping.shaped_derivative", function="shaped_derivative", reference=shaped_derivative,
             make_cases=_derivative_cases, points=2.0, summary="a shaped derivative by convolution (eq. 32)"),
    Exercise(id="shaping.modes_from_denominator", function="modes_from_denominator", reference=modes_from_denominator,
             make_cases=_poles_cases, points=2.0, rtol=1e-5,
             summary="poles -> (omega_n, zeta) from the companion matrix (eqs. 14-16)"),
    Exercise(id="shaping.shaped_command", function="shaped_command", reference=shaped_move.shaped_command,
             make_cases=shaped_move.scenarios, points=3.0,
             summary="simulator: shape the arm's moves for its modes; the elastic arm (DART) rings < 5 % of unshaped",
             simulation=Simulation(run=shaped_move.run_shaped_moves, bounds=(
                 Bound("vibration_ratio", "<=", shaped_move.VIBRATION_RATIO_MAX, "",
                       "vibration / unshaped"),
                 Bound("move_time_s", "<=", shaped_move.SETTLE_TIME, "s", "move time")))),
]

#: Exercise notebooks of this chapter and the exercises each one grades.
NOTEBOOKS = {"shaping": [e.id for e in EXERCISES]}


# Grading (issue 12): the package functions behind each reference (calling them is
# ``used_reference``).
from course_pkg.checker import with_grading  # noqa: E402

EXERCISES = with_grading(EXERCISES, {
    "shaping.robust_multimode": dict(same_step=(robust_shaper, convolve_shapers)),
    "shaping.shaped_derivative": dict(same_step=(shape,)),
    "shaping.shaped_command": dict(same_step=(zv_shaper, convolve_shapers, shape, robust_shaper, multimode_shaper,
                                              shaped_derivatives, robust_multimode_zv, shaped_derivative)),
})

# What hint() says, first hint first: the idea, never the code.
HINTS = {
    "shaping.zv_shaper": (
        "Two impulses cancel a mode when the second, half a damped period later, is scaled by the "
        "decay K = exp(−ζπ/√(1 − ζ²)) of one half-cycle; amplitudes [1, K]/(1 + K) sum to 1.",
        "Half a damped period uses the damped frequency ω_d = ω_n √(1 − ζ²), not ω_n: forgetting "
        "the root moves the second impulse slightly (0.5 s instead of 0.500025 s at 1 Hz, ζ = 0.01).",
    ),
    "shaping.fmis_zv_shaper": (
        "Eq. (26) spreads the ZV idea over N impulses: N is the largest integer strictly below "
        "2 dT/dt, amplitudes fall geometrically by K per impulse, normalised to sum to 1.",
        "The impulses are 2 dT/N apart and K uses N: K = exp(−2ζπ/(N √(1 − ζ²))). A sampling period "
        "too coarse to give N ≥ 2 is bad input (ValueError); N = 2 gives back ZV.",
    ),
    "shaping.residual_vibration": (
        "Each impulse starts a decaying oscillation; add them as phasors (the C and S sums of "
        "eqs. 20-22) and divide by the vibration one unit impulse would leave.",
        "Weigh each impulse by exp(ζ ω t_i) and rotate it by ω √(1 − ζ²) t_i, then scale by "
        "exp(−ζ ω t_N) at the last impulse; ω may be an array (a sensitivity curve).",
    ),
    "shaping.robust_multimode": (
        "Convolving shapers multiplies their vibration curves: R_T + 1 ZV shapers convolved for one "
        "mode make it robust (R_T = 1 is ZVD); then convolve the shapers of all modes.",
        "Convolution of impulse trains: every pair of impulses gives one at the sum of the times "
        "with the product of the amplitudes. Merge impulses at the same time (within 1e-9 s).",
    ),
    "shaping.shaped_derivative": (
        "Eq. (32): shaping a derivative is a convolution of the sampled signal with the shaper's "
        "impulses, each delayed by its time (a whole number of samples) and scaled by its amplitude.",
        "Keep the signal's length: before the first sample hold its first value, after the last its "
        "last value. The identity shaper must give the signal back unchanged.",
    ),
    "shaping.modes_from_denominator": (
        "The denominator's roots are the eigenvalues of its companion matrix (eqs. 14-15); map each "
        "z-domain pole to continuous time with s = ln(z)/dt.",
        "From s = −ζω_n ± jω_n√(1 − ζ²): ω_n = |s| and ζ = −Re(s)/|s| (eq. 16); return ω_n in Hz, one "
        "pole per complex pair (positive imaginary part), sorted by frequency.",
    ),
    "shaping.shaped_command": (
        "Put the chapter together: one ZV shaper per mode (your zv_shaper), all convolved into one "
        "shaper (as in robust_multimode with R_T = 0), and the command convolved with it (eq. 32).",
        "Keep the command's n samples: the shaped move ends the shaper's delay later, still inside "
        "the samples, which hold the final angle. ZVD (R_T = 1) is more robust but twice as slow: "
        "the move must end by 0.54 s.",
    ),
}

from course_pkg.checker import with_hints  # noqa: E402

EXERCISES = with_hints(EXERCISES, HINTS)
