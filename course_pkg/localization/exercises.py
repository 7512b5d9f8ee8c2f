"""Exercises of the localization chapter (notebook ``localization``): the pieces of the filter,
each checked against the package's reference on edge cases and seeded random inputs.

Resampling exercises take the uniform draw(s) ``u`` as an argument instead of a generator, so that
the student's answer and the reference see the same random numbers, and they return offspring
counts n_i (the order of the indices does not matter to a particle filter).
"""

from __future__ import annotations

import numpy as np

from course_pkg.checker import Case, Exercise
from course_pkg.checker.simulation import Bound, Simulation
from course_pkg.localization.features import abd_labels, fit_line, iepf_split, particle_weights_rho_alpha
from course_pkg.localization.pf import particle_filter_step
from course_pkg.localization.resampling import residual_counts, rsr_counts, stratified_indices, systematic_counts
from course_pkg.localization.robot import dead_reckoning, wrap_angle
from course_pkg.localization.simulate import run_resampler_route

DA = np.radians(1.0)      # the chapter scanner's beam spacing
LAM = np.radians(10.0)
SIGMA = 0.01


def _wall_ranges(n, dist, angle0, da):
    """Ranges of n beams (spacing da, first at angle0) onto the wall x = dist."""
    a = angle0 + np.arange(n) * da
    return dist / np.cos(a)


def _labels_cases(rng):
    two_walls = np.concatenate([_wall_ranges(20, 2.0, -0.3, DA), _wall_ranges(20, 4.0, -0.3 + 20 * DA, DA)])
    grazing = _wall_ranges(30, 1.0, np.radians(50), DA)                 # wall seen at a grazing angle
    cases = [
        Case((np.zeros(0), DA, LAM, SIGMA), "edge: empty scan gives no labels"),
        Case((np.array([3.0]), DA, LAM, SIGMA), "edge: a single beam"),
        Case((np.full(12, 2.0), DA, LAM, SIGMA), "edge: a circle of radius 2 m around the sensor, one cluster"),
        Case((two_walls, DA, LAM, SIGMA), "a near wall, then a far one: two clusters"),
        Case((grazing, DA, LAM, SIGMA), "a wall at a grazing angle"),
        Case((np.array([2.0, 2.0, 5.0, 5.0, 2.0]), DA, LAM, SIGMA), "jumps in and out"),
        Case((np.array([1.0, 1.0, 1.0, 1.5, 1.5, 8.0, 8.0, 8.5, 8.5]), DA, LAM, SIGMA),
             "threshold grows with the range: a 0.5 m step breaks near the sensor, not at 8 m"),
        Case((np.array([4.0, 4.0, 4.5, 4.5, 4.0, 4.0]), DA, LAM, SIGMA),
             "threshold at the earlier beam's range r_n: 4 → 4.5 m breaks, 4.5 → 4 m does not"),
        Case((np.array([1.0, 1.0, 1.14, 1.14, 1.28]), DA, LAM, 0.0),
             "no noise (δr = 0): 14 cm steps at 1 m break"),
        Case((np.array([1.0, 1.0, 1.14, 1.14, 1.28]), DA, LAM, 0.02),
             "noise δr = 2 cm: 3 δr = 6 cm more joins the same 14 cm steps"),
        Case((np.array([1.0, 2.0]), DA, DA / 2, SIGMA), "bad input: λ < Δα must raise ValueError"),
        Case((np.array([1.0, 2.0]), DA, np.pi, SIGMA), "bad input: λ = π must raise ValueError"),
        Case((np.array([1.0, 2.0]), 0.0, LAM, SIGMA), "bad input: Δα = 0 must raise ValueError"),
        Case((np.array([1.0, 2.0]), DA, LAM, -0.01), "bad input: negative δr must raise ValueError"),
        Case((np.array([1.0, -2.0]), DA, LAM, SIGMA), "bad input: a negative range must raise ValueError"),
    ]
    for _ in range(4):
        n = int(rng.integers(10, 60))
        r = np.repeat(rng.uniform(0.5, 6.0, size=4), n // 4 + 1)[:n] + rng.normal(0, SIGMA, n)
        cases.append(Case((np.abs(r), DA, LAM, SIGMA), "random piecewise-constant scan with noise"))
    return cases


def _polyline(corners, per_edge, rng=None, noise=0.0):
    pts = []
    for a, b in zip(corners[:-1], corners[1:]):
        t = np.linspace(0, 1, per_edge, endpoint=False)
        pts.append(np.outer(1 - t, a) + np.outer(t, b))
    pts.append(np.array([corners[-1]]))
    p = np.vstack(pts)
    if rng is not None and noise:
        p = p + rng.normal(0, noise, p.shape)
    return p


def _iepf_cases(rng):
    cases = [
        Case((np.zeros((0, 2)), 0.05), "edge: no point, no segment"),
        Case((np.array([[1.0, 2.0]]), 0.05), "edge: one point"),
        Case((np.array([[0.0, 0.0], [1.0, 0.0]]), 0.05), "edge: two points"),
        Case((_polyline(np.array([[0.0, 0.0], [3.0, 0.0]]), 10), 0.05), "a straight line: one segment"),
        Case((_polyline(np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]]), 10), 0.05), "an L: two segments"),
        Case((_polyline(np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0], [3.0, 1.0]]), 8), 0.05), "a zig-zag: three"),
        Case((np.array([[0.0, 0.0], [1.0, 0.0]]), 0.0), "bad input: threshold 0 must raise ValueError"),
    ]
    for _ in range(4):
        k = int(rng.integers(2, 5))
        corners = np.cumsum(rng.uniform(-2, 2, size=(k + 1, 2)), axis=0)
        cases.append(Case((_polyline(corners, int(rng.integers(6, 15)), rng, 0.003), 0.05),
                          "random polyline with 3 mm noise"))
    return cases


def _fit_cases(rng):
    x = np.linspace(0.0, 2.0, 11)
    cases = [
        Case((np.column_stack([x, np.full_like(x, 1.5)]),), "edge: the horizontal line y = 1.5 (α = π/2)"),
        Case((np.column_stack([np.full_like(x, -2.0), x]),), "edge: the vertical line x = −2 (α = π, ρ = 2)"),
        Case((np.column_stack([x, 3.0 - x]),), "a line at 45°"),
        Case((np.array([[1.0, 0.0], [0.0, 1.0]]),), "edge: two points"),
        Case((np.array([[1.0, 1.0]]),), "bad input: one point must raise ValueError"),
        Case((np.array([[1.0, 1.0], [1.0, 1.0], [1.0, 1.0]]),), "bad input: coincident points must raise ValueError"),
    ]
    for _ in range(5):
        alpha = rng.uniform(-np.pi, np.pi)
        rho = rng.uniform(0.2, 8.0)
        t = rng.uniform(-2, 2, size=int(rng.integers(5, 40)))
        n, d = np.array([np.cos(alpha), np.sin(alpha)]), np.array([-np.sin(alpha), np.cos(alpha)])
        pts = rho * n + np.outer(t, d) + rng.normal(0, 0.01, (len(t), 2))
        cases.append(Case((pts,), "random line with 1 cm noise"))
    return cases


def _weight_cases(rng, with_u: str):
    """Weights (and u) for the resampling exercises; ``with_u``: 'scalar' or 'array'."""
    def u_for(n):
        return float(rng.random()) if with_u == "scalar" else rng.random(n)

    edge = [
        (np.array([0.0, 0.0, 1.0, 0.0]), "edge: one dominant weight"),
        (np.full(8, 0.125), "edge: uniform weights"),
        (np.array([1.0]), "edge: N = 1"),
        (np.array([0.3, 0.7]), "edge: tiny N = 2"),
        (np.array([2.0, 6.0, 2.0]), "unnormalised weights (normalise them)"),
        (np.array([1e-9, 1.0, 1e-9, 1e-9, 3.0]), "a few heavy weights among tiny ones"),
    ]
    cases = [Case((w, 0.5 if with_u == "scalar" else np.full(len(w), 0.5)), label) for w, label in edge]
    bad = [(np.zeros(4), "bad input: all-zero weights must raise ValueError"),
           (np.array([0.5, -0.1, 0.6]), "bad input: a negative weight must raise ValueError"),
           (np.array([0.5, np.nan, 0.5]), "bad input: NaN must raise ValueError"),
           (np.zeros(0), "bad input: no weights must raise ValueError")]
    cases += [Case((w, 0.5 if with_u == "scalar" else np.full(len(w), 0.5)), label) for w, label in bad]
    for _ in range(6):
        n = int(rng.integers(3, 60))
        w = rng.random(n) ** 3
        cases.append(Case((w, u_for(n)), "random weights"))
    return cases


def _particle_weight_cases(rng):
    """Lines [ρ, α]: the corrected eq. (9) of the chapter weighs Δα as well as Δρ."""
    R_RHO, R_ALPHA = 0.0025, 0.0025
    one = np.array([[2.0, 0.5]])
    cases = [
        Case((one, np.array([[[2.0, 0.5]], [[2.0, 0.5]], [[2.0, 0.5]]]), 0.01, 0.01),
             "edge: identical particles weigh alike"),
        Case((np.array([[2.0, 0.5], [1.0, -1.0]]),
              np.array([[[2.0, 0.5], [1.0, -1.0]], [[2.3, 0.5], [1.0, -1.0]], [[2.0, 0.5], [0.5, -1.0]]]),
              R_RHO, R_ALPHA), "two lines, three particles, same headings"),
        Case((one, np.array([[[2.0, 0.5]], [[2.0, 0.6]], [[2.0, 0.3]]]), R_RHO, R_ALPHA),
             "same ρ, headings off by 0.1 and 0.2 rad: only α tells them apart"),
        Case((np.array([[2.0, 3.1]]), np.array([[[2.0, -3.1]], [[2.0, 2.9]]]), R_RHO, R_ALPHA),
             "edge: α near ±π: the difference must be wrapped"),
        Case((one, np.array([[[1.0, 0.5]], [[9.0, 0.5]]]), R_RHO, R_ALPHA),
             "edge: one far particle underflows, must not give NaN"),
        Case((one, np.array([[[9.0, 0.5]], [[9.5, 0.5]], [[10.0, 0.5]]]), R_RHO, R_ALPHA),
             "numerical care: all particles far from the measurement (weigh in logarithms)"),
        Case((np.zeros((0, 2)), np.zeros((4, 0, 2)), 0.01, 0.01), "edge: no matched line: uniform weights"),
        Case((one, np.array([[[2.0, 0.5]]]), 0.0, 0.01), "bad input: range_var = 0 must raise ValueError"),
        Case((one, np.array([[[2.0, 0.5]]]), 0.01, -1.0), "bad input: angle_var < 0 must raise ValueError"),
        Case((np.array([[1.0, 0.0], [2.0, 1.0]]), np.array([[[1.0, 0.0], [2.0, 1.0], [3.0, 0.0]]]), 0.01, 0.01),
             "bad input: shapes that do not match"),
    ]
    for _ in range(5):
        k, m = int(rng.integers(1, 6)), int(rng.integers(2, 30))
        obs = np.column_stack([rng.uniform(0.3, 8, size=k), rng.uniform(-np.pi, np.pi, size=k)])
        pred = obs[None] + np.stack([rng.normal(0, 0.1, size=(m, k)), rng.normal(0, 0.1, size=(m, k))], axis=-1)
        cases.append(Case((obs, pred, float(rng.uniform(0.001, 0.02)), float(rng.uniform(0.001, 0.02))),
                          "random lines and particles"))
    return cases

# The chapter's robot (models/localization_robot.json): wheel angles β_i, base radius L, wheel radius
# r, encoder pulses per wheel revolution n · ι (500 per motor revolution, gear ratio 19), period ΔT.
BETA = np.radians([90.0, 210.0, 330.0])
ROBOT = (0.2, 0.05, 9500.0, 0.05)


def _pulses_for(twists, beta=BETA, robot=ROBOT):
    """Whole encoder counts per cycle for body twists (T, 3) [v_x, v_y, ω] (m/s, m/s, rad/s)."""
    L, r, per_rev, dt = robot
    J = np.column_stack([-np.sin(beta), np.cos(beta), np.full(3, L)])
    return np.round(np.atleast_2d(twists) @ J.T * dt * per_rev / (2 * np.pi * r))


def _odometry_cases(rng):
    def case(pose, twists, label, beta=BETA, robot=ROBOT, pulses=None):
        p = _pulses_for(twists, beta, robot) if pulses is None else pulses
        return Case((np.array(pose, dtype=float), p, np.array(beta, dtype=float), *robot), label)

    arc = np.tile([0.4, 0.0, 0.8], (6, 1))
    cases = [
        case([1.0, 2.0, 0.3], np.zeros((0, 3)), "edge: no cycle (T = 0): an empty (0, 3) array"),
        case([1.0, 2.0, 0.3], np.zeros((1, 3)), "edge: no pulse: the pose stays"),
        case([0.0, 0.0, 0.0], np.tile([0.0, 0.0, 1.0], (3, 1)), "edge: equal pulses on the three wheels: turning in place"),
        case([2.0, 1.0, np.pi / 2], np.tile([0.5, 0.0, 0.0], (4, 1)), "straight ahead (body x) at heading 90°: up the y axis"),
        case([2.0, 1.0, 0.0], np.tile([0.0, 0.3, 0.0], (4, 1)), "sideways (body y): the omni robot's lateral motion"),
        case([0.0, 0.0, 0.0], arc, "an arc: driving while turning, at the mid-cycle heading"),
        case([5.0, 5.0, 3.1], np.tile([0.3, 0.1, 1.0], (5, 1)), "heading wraps past π to −π"),
        case([0.0, 0.0, 0.0], np.zeros((2, 2)), "bad input: pulses of shape (T, 2) must raise ValueError", pulses=np.zeros((2, 2))),
        case([0.0, 0.0, 0.0], arc[:1], "bad input: dt = 0 must raise ValueError", robot=ROBOT[:3] + (0.0,)),
        case([0.0, 0.0, 0.0], arc[:1], "bad input: a negative wheel radius must raise ValueError",
             robot=(0.2, -0.05, 9500.0, 0.05), pulses=_pulses_for(arc[:1])),
        case([0.0, 0.0, 0.0], arc[:1], "bad input: pulses_per_rev = 0 must raise ValueError",
             robot=(0.2, 0.05, 0.0, 0.05), pulses=_pulses_for(arc[:1])),
        case([0.0, 0.0, 0.0], arc[:1], "bad input: two parallel wheels (singular J) must raise ValueError",
             beta=np.array([0.0, np.pi, 0.0]), pulses=_pulses_for(arc[:1])),
    ]
    for _ in range(3):
        T = int(rng.integers(5, 40))
        tw = np.column_stack([rng.uniform(-0.5, 0.5, T), rng.uniform(-0.5, 0.5, T), rng.uniform(-1, 1, T)])
        pose = [rng.uniform(0, 20), rng.uniform(0, 12), rng.uniform(-np.pi, np.pi)]
        cases.append(case(pose, np.cumsum(tw, axis=0) / np.arange(1, T + 1)[:, None],
                          "random drive of the chapter's robot"))
    for _ in range(2):
        beta = np.radians([90.0, 210.0, 330.0]) + rng.uniform(-0.3, 0.3, 3)
        robot = (float(rng.uniform(0.1, 0.4)), float(rng.uniform(0.02, 0.1)),
                 float(rng.integers(100, 2000) * rng.uniform(5, 50)), float(rng.uniform(0.01, 0.1)))
        pulses = rng.integers(-800, 800, size=(int(rng.integers(3, 15)), 3)).astype(float)
        cases.append(case([rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-np.pi, np.pi)], None,
                          "random wheel geometry and pulse counts", beta=beta, robot=robot, pulses=pulses))
    return cases


def _pf_step_cases(rng):
    """(particles, delta, noise, lines, map_lines, range_var, angle_var, u)."""
    wall_x2 = np.array([[2.0, 0.0]])                       # the wall x = 2 (ρ = 2, α = 0)
    three = np.array([[1.0, 0.0, 0.0], [1.1, 0.0, 0.0], [0.8, 0.0, 0.0]])
    z3 = np.zeros((3, 3))
    room = np.array([[0.0, -np.pi / 2], [4.0, 0.0], [3.0, np.pi / 2], [0.0, np.pi]])  # y=0, x=4, y=3, x=0
    m5 = np.array([[1.0, 1.0, 0.0], [1.0, 1.0, 0.1], [1.0, 1.0, -0.1], [1.0, 1.0, 0.2], [1.0, 1.0, 0.05]])
    seen5 = np.array([[1.0, -np.pi / 2], [3.0, 0.0]])      # walls y = 0 and x = 4 from (1, 1, 0)
    cases = [
        Case((three, np.zeros(3), z3, np.zeros((0, 2)), np.zeros((0, 2)), 0.01, 0.01, 0.5),
             "edge: no line (K = 0): equal weights, one copy of each"),
        Case((three[:1], np.array([0.1, 0.0, 0.0]), np.zeros((1, 3)), np.array([[0.9, 0.0]]), wall_x2, 0.01, 0.01, 0.3),
             "edge: one particle: it is moved and kept"),
        Case((three, np.zeros(3), z3, np.array([[1.0, 0.0]]), wall_x2, 0.01, 0.01, 0.5),
             "three particles, one wall: weights 1, e^-0.5, e^-2"),
        Case((m5, np.zeros(3), np.zeros((5, 3)), seen5, room[:2], 0.01, 0.01, 0.4),
             "same position, headings differ: only α tells them apart"),
        Case((three, np.array([0.2, 0.0, 0.0]), np.array([[0.0, 0.0, 0.0], [0.05, 0.0, 0.0], [-0.2, 0.1, 0.0]]),
              np.array([[0.8, 0.0]]), wall_x2, 0.01, 0.01, 0.5),
             "prediction first: particles moved by δ + noise, then weighed"),
        Case((np.array([[1.8, 0.0, 0.0], [2.1, 0.0, 0.0], [2.05, 0.0, 0.3]]), np.zeros(3), z3,
              np.array([[0.1, np.pi]]), wall_x2, 0.01, 0.01, 0.2),
             "a particle on the far side of the wall: ρ_p < 0 flips the line (α + π)"),
        Case((np.array([[1.0, 1.0, 3.1], [1.0, 1.0, -3.1], [1.0, 1.0, 2.9]]), np.zeros(3), z3,
              np.array([[3.0, np.pi - 3.1]]), room[1:2], 0.01, 0.01, 0.5),
             "headings near ±π: Δα must be wrapped"),
        Case((three + np.array([5.0, 0.0, 0.0]), np.zeros(3), z3, np.array([[1.0, 0.0]]), wall_x2 + [[10.0, 0.0]],
              0.0025, 0.0025, 0.5), "numerical care: every particle far from the measurement (weigh in logs)"),
        Case((three, np.zeros(3), z3, np.array([[1.0, 0.0]]), wall_x2, 0.0, 0.01, 0.5),
             "bad input: range_var = 0 must raise ValueError"),
        Case((three, np.zeros(3), np.zeros((2, 3)), np.array([[1.0, 0.0]]), wall_x2, 0.01, 0.01, 0.5),
             "bad input: noise of shape (2, 3) for 3 particles must raise ValueError"),
        Case((three, np.zeros(3), z3, np.array([[1.0, 0.0]]), room[:2], 0.01, 0.01, 0.5),
             "bad input: 1 observed line, 2 map lines must raise ValueError"),
        Case((three, np.zeros(3), z3, np.array([[1.0, 0.0]]), wall_x2, 0.01, 0.01, 1.0),
             "bad input: u = 1 must raise ValueError"),
        Case((np.zeros((0, 3)), np.zeros(3), np.zeros((0, 3)), np.array([[1.0, 0.0]]), wall_x2, 0.01, 0.01, 0.5),
             "bad input: no particle must raise ValueError"),
    ]
    for _ in range(5):
        m = int(rng.integers(5, 40))
        true = np.array([rng.uniform(0.8, 3.2), rng.uniform(0.8, 2.2), rng.uniform(-np.pi, np.pi)])
        parts = true + rng.normal(0, [0.1, 0.1, 0.05], size=(m, 3))
        parts[:, 2] = wrap_angle(parts[:, 2])
        delta = np.array([rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05)])
        noise = rng.normal(0, [0.01, 0.01, 0.005], size=(m, 3))
        k = np.sort(rng.choice(4, size=int(rng.integers(1, 5)), replace=False))
        moved = true.copy()
        moved[:2] += delta[:2]
        moved[2] += delta[2]
        c, s_ = np.cos(room[k, 1]), np.sin(room[k, 1])
        rho = room[k, 0] - (moved[0] * c + moved[1] * s_)
        alpha = room[k, 1] - moved[2]
        alpha = np.where(rho < 0, alpha + np.pi, alpha)
        obs = np.column_stack([np.abs(rho) + rng.normal(0, 0.02, len(k)), wrap_angle(alpha + rng.normal(0, 0.02, len(k)))])
        cases.append(Case((parts, delta, noise, obs, room[k], 0.004, 0.004, float(rng.uniform(0.01, 0.99))),
                          "random cloud in a 4 m × 3 m room"))
    return cases


#: The simulator exercise's bounds: the closed-loop localisation error on a leg of the route.
RESAMPLER_BOUNDS = (Bound("rms_error_m", "<=", 0.10, "m", "RMS position error"),
                    Bound("final_error_m", "<=", 0.10, "m", "final position error"))


def _route_scenarios(rng):
    """(seed, start, waypoints, init_offset, init_std): legs of the chapter's route, 100 particles;
    the filter's initial cloud starts off the true pose, so only weighing + resampling can find it."""
    half = np.pi / 2
    legs = [
        ((2.0, 1.2, 0.0), [[11.0, 1.2, 0.0], [11.0, 5.0, half], [11.0, 1.2, -half]],
         (0.15, -0.1, 0.04), (0.15, 0.15, 0.05), "first leg, into room A and back, cloud 0.18 m off"),
        ((2.0, 1.2, 0.0), [[11.0, 1.2, 0.0], [11.0, 1.2, half]],
         (0.3, -0.2, 0.08), (0.3, 0.3, 0.1), "south corridor, cloud 0.36 m and 0.08 rad off"),
        ((22.8, 1.2, half), [[22.8, 12.8, half], [18.0, 12.8, np.pi]],
         (-0.2, 0.25, -0.06), (0.25, 0.25, 0.08), "east corridor and a turn, cloud 0.32 m off"),
    ]
    return [Case((int(rng.integers(0, 2 ** 31)), np.array(start), np.array(wps), np.array(off), np.array(std)), label)
            for start, wps, off, std, label in legs]


EXERCISES = [
    Exercise(id="localization.odometry", function="odometry", reference=dead_reckoning,
             make_cases=_odometry_cases, points=2.0,
             summary="eq. (1), J⁻¹ and the motion model: encoder pulses → dead-reckoned poses"),
    Exercise(id="localization.abd_labels", function="abd_labels", reference=abd_labels,
             make_cases=_labels_cases, points=2.0,
             summary="eqs. (3)-(4): the ABD threshold, then the cluster label of each beam"),
    Exercise(id="localization.iepf_split", function="iepf_split", reference=iepf_split,
             make_cases=_iepf_cases, points=2.0,
             summary="Iterative End-Point Fit: split a cluster into line segments"),
    Exercise(id="localization.fit_line", function="fit_line", reference=fit_line, make_cases=_fit_cases,
             points=2.0, summary="eqs. (5)-(8), corrected: the least-squares line [ρ, α]"),
    Exercise(id="localization.systematic_counts", function="systematic_counts", reference=systematic_counts,
             make_cases=lambda rng: _weight_cases(rng, "scalar"), points=1.0,
             summary="offspring counts of systematic resampling for an offset u"),
    Exercise(id="localization.residual_counts", function="residual_counts", reference=residual_counts,
             make_cases=lambda rng: _weight_cases(rng, "array"), points=2.0,
             summary="offspring counts of residual resampling (multinomial on the residuals)"),
    Exercise(id="localization.rsr_counts", function="rsr_counts", reference=rsr_counts,
             make_cases=lambda rng: _weight_cases(rng, "scalar"), points=2.0,
             summary="offspring counts of residual-systematic resampling (Bolić's one-pass loop)"),
    Exercise(id="localization.particle_weights", function="particle_weights", reference=particle_weights_rho_alpha,
             make_cases=_particle_weight_cases, points=1.0,
             summary="eq. (9) corrected (ρ and α): normalised particle weights"),
    Exercise(id="localization.pf_step", function="pf_step", reference=particle_filter_step,
             make_cases=_pf_step_cases, points=3.0,
             summary="Fig. 7: one filter cycle with given draws: predict, weigh, resample"),
    Exercise(id="localization.resample_indices", function="resample_indices", reference=stratified_indices,
             make_cases=_route_scenarios, points=3.0,
             summary="simulator: your resampler inside the filter on the route, scored on the localisation error",
             simulation=Simulation(run=run_resampler_route, bounds=RESAMPLER_BOUNDS)),
]

#: Exercise notebooks of this chapter and the exercises each one grades.
NOTEBOOKS = {"localization": [e.id for e in EXERCISES]}


# Grading (issue 12): the package functions that do the same step (calling them is
# ``used_reference``), the labels of the key-idea cases, and the printed erratum (at most 25 %).
from course_pkg.checker import with_grading  # noqa: E402
from course_pkg.localization import features as _features  # noqa: E402
from course_pkg.localization import pf as _pf  # noqa: E402
from course_pkg.localization import resampling as _resampling  # noqa: E402
from course_pkg.localization import robot as _robot  # noqa: E402
from course_pkg.localization.features import fit_line_as_printed  # noqa: E402

_RESAMPLING_KEY = ("unnormalised", "heavy weights", "random weights")
EXERCISES = with_grading(EXERCISES, {
    "localization.odometry": dict(
        same_step=(_robot.Odometry, _robot.compose, _robot.wheel_matrix, _robot.wheel_speeds_to_twist,
                   _robot.pulses_to_wheel_speed),
        key_cases=("arc", "wraps", "sideways", "random")),
    "localization.abd_labels": dict(key_cases=("two clusters", "grazing", "jumps", "threshold", "noise",
                                               "random")),
    "localization.iepf_split": dict(key_cases=("an L", "zig-zag", "random polyline")),
    "localization.fit_line": dict(erratum=fit_line_as_printed, key_cases=("vertical", "45°", "random")),
    "localization.systematic_counts": dict(
        same_step=(_resampling.systematic_indices, _resampling.systematic_counts_fast,
                   _resampling.systematic_resample), key_cases=_RESAMPLING_KEY),
    "localization.residual_counts": dict(
        same_step=(_resampling.residual_resample, _resampling._residual_counts_in_blocks),
        key_cases=_RESAMPLING_KEY),
    "localization.rsr_counts": dict(
        same_step=(_resampling.rsr_counts_vectorised, _resampling.rsr_resample), key_cases=_RESAMPLING_KEY),
    "localization.particle_weights": dict(key_cases=("far", "two lines", "only α", "random")),
    "localization.pf_step": dict(
        same_step=(_robot.compose, _pf.sample_motion, _pf.ParticleFilter, _features.map_seen_from,
                   _features.particle_weights_rho_alpha, _features.match_log_likelihood,
                   _resampling.systematic_indices, _resampling.systematic_counts,
                   _resampling.systematic_counts_fast, _resampling.systematic_resample),
        key_cases=("weights 1", "only α", "prediction", "flips", "wrapped", "numerical", "random")),
    "localization.resample_indices": dict(same_step=(
        _resampling.stratified_counts_fast, _resampling.systematic_indices, _resampling.systematic_counts,
        _resampling.systematic_counts_fast, _resampling.residual_counts, _resampling.rsr_counts,
        _resampling.rsr_counts_vectorised, _resampling.multinomial_resample, _resampling.stratified_resample,
        _resampling.systematic_resample, _resampling.residual_resample, _resampling.rsr_resample,
        _resampling.guide_table_inversion)),
})

# What hint() says, first hint first: the idea, never the code.
HINTS = {
    "localization.odometry": (
        "Each cycle: eq. (1) turns pulses into rim speeds, v_i = pulses_i · 2π r / (ΔT n ι) (n ι pulses per "
        "wheel turn); solving J · twist = v (rows [−sin β_i, cos β_i, L]) gives the body twist, × ΔT the step.",
        "Turn that step into the world frame at the mid-cycle heading θ + δθ/2 (the robot "
        "turns while it drives), add it, wrap θ to (−π, π]; start each cycle from the pose the last one reached.",
    ),
    "localization.abd_labels": (
        "Eq. (4): neighbouring beams stay in one cluster while their distance (eq. 3) is below "
        "D_thd = r_n sin Δα / sin(λ − Δα) + 3 δr, which grows with the earlier beam's range r_n.",
        "A break is D ≥ D_thd; labels count from 0 and go up by one at each break. Compare the "
        "distance between the points, not the difference of ranges; λ ∉ (Δα, π) or δr < 0 is bad input.",
    ),
    "localization.iepf_split": (
        "Iterative End-Point Fit: join the first and last points, find the point farthest from that "
        "line; if it is farther than the threshold, split there and repeat on both halves.",
        "Segments share their split point and are listed in order along the scan as inclusive index "
        "ranges; a cluster that is straight enough stays one segment.",
    ),
    "localization.fit_line": (
        "Fit the line in normal form x cos α + y sin α = ρ that minimises the squared perpendicular "
        "distances: α comes from the centred second moments, ρ from the centroid (eqs. 5-8).",
        "The printed eqs. use a plain atan and no sign fix: use the two-argument arctangent and turn "
        "the line so ρ ≥ 0 (add π to α when ρ < 0). Test on a vertical and a 45° line.",
    ),
    "localization.systematic_counts": (
        "One random offset u places N equally spaced pointers (u + i)/N on the cumulative sum of the "
        "weights; particle i gets as many offspring as pointers fall in its slice.",
        "Normalise the weights first (they need not sum to 1), and count with integers; the "
        "counts always add up to N.",
    ),
    "localization.residual_counts": (
        "First give particle i ⌊N w_i⌋ offspring for sure; the R left over are drawn from the "
        "residuals N w_i − ⌊N w_i⌋, normalised, one uniform each.",
        "Use the first R of the given uniforms, in order, on the cumulative residuals (multinomial). "
        "Normalise unnormalised weights first; the counts add up to N.",
    ),
    "localization.rsr_counts": (
        "Residual-systematic resampling is one pass: carry a pointer U that starts at u/N; each "
        "particle's count is how many steps of 1/N its weight covers beyond U.",
        "After particle i the pointer moves on by its count over N minus its weight (Bolić's "
        "recursion); counts are integers that add up to N, weights normalised first.",
    ),
    "localization.particle_weights": (
        "A particle's weight is the likelihood of the measured lines given the lines it predicts: a "
        "Gaussian in the range difference Δρ and one in the angle difference Δα, multiplied over lines.",
        "The printed eq. (9) drops the α factor, so heading errors go unseen: keep both. Wrap Δα "
        "into (−π, π], sum logs rather than multiplying small numbers, and normalise at the end.",
    ),
    "localization.pf_step": (
        "Predict: move every particle by δ + its noise with the motion model of the odometry exercise. "
        "Weigh: for each matched map line, the line as that particle sees it, then eq. (9) with ρ and α.",
        "A map line [ρ_j, α_j] seen from (x, y, θ) is ρ_j − x cos α_j − y sin α_j at angle α_j − θ "
        "(negative ρ: flip it and add π). Resample systematically with u and keep the parents' order.",
    ),
    "localization.resample_indices": (
        "Any unbiased scheme will do: N points on the cumulative sum of the weights (systematic: (k + u_0)/N; "
        "stratified: (k + u_k)/N); each point picks the particle whose slice of [0, 1) it falls in.",
        "Return N integer parent indices in 0..N−1 (not counts, not weights). Copying the best particle N "
        "times, or keeping the cloud as it is, loses the robot: the check shows it on the route.",
    ),
}

from course_pkg.checker import with_hints  # noqa: E402

EXERCISES = with_hints(EXERCISES, HINTS)
