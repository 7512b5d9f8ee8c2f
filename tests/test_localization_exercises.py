"""The localization exercises (issue 15): the references of the new ones checked against independent
computations (an exact arc, an ODE solver, a hand-computed filter cycle, a brute-force Bayes grid),
wrong variants failing their checks (the case-label convention is tests/test_exercise_definitions.py's)."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from course_pkg.checker import run_checks
from course_pkg.localization import exercises
from course_pkg.localization.features import abd_labels
from course_pkg.localization.pf import particle_filter_step
from course_pkg.localization.robot import dead_reckoning

EX = {e.id: e for e in exercises.EXERCISES}
BETA = np.radians([90.0, 210.0, 330.0])
L, R_WHEEL, N_PULSES, GEAR, DT = 0.2, 0.05, 500, 19.0, 0.05
ROBOT = (L, R_WHEEL, N_PULSES * GEAR, DT)                             # pulses per wheel turn: n · ι


# ----------------------------------------------------------------------------- the exercise set

def test_the_chapter_has_its_exercises_and_no_trivial_threshold():
    ids = [e.id for e in exercises.EXERCISES]
    assert "localization.abd_threshold" not in ids
    assert {"localization.odometry", "localization.pf_step", "localization.abd_labels"} <= set(ids)
    assert len(ids) >= 6 and len(set(ids)) == len(ids)
    assert all(e.id == f"localization.{e.function}" for e in exercises.EXERCISES)
    assert all(len(e.hints) == 2 for e in exercises.EXERCISES)
    assert exercises.NOTEBOOKS == {"localization": ids}


VALUE_EXERCISES = [e for e in exercises.EXERCISES if getattr(e, "simulation", None) is None]


@pytest.mark.parametrize("ex", VALUE_EXERCISES, ids=lambda e: e.id)
def test_reference_passes_on_another_seed(ex):
    # seeds 123 and 20261213, and the label convention, are tests/test_exercise_definitions.py's
    assert run_checks(ex, ex.reference, seed=99).status == "passed"


# ----------------------------------------------------------------------------- abd_labels (eq. 4 merged in)

def _labels_from_points(ranges, da, lam, sigma):
    """Breaks from the Cartesian distance of neighbouring points (not the law of cosines)."""
    a = np.arange(len(ranges)) * da
    p = np.column_stack([ranges * np.cos(a), ranges * np.sin(a)])
    gap = np.hypot(*np.diff(p, axis=0).T)
    thd = ranges[:-1] * np.sin(da) / np.sin(lam - da) + 3 * sigma
    return np.concatenate([[0], np.cumsum(gap >= thd)])


def test_abd_threshold_grows_with_the_earlier_beams_range():
    da, lam = np.radians(1.0), np.radians(10.0)
    assert list(abd_labels(np.array([1.0, 1.0, 1.0, 1.5, 1.5, 8.0, 8.0, 8.5, 8.5]), da, lam, 0.01)) == \
        [0, 0, 0, 1, 1, 2, 2, 2, 2]
    # 4 → 4.5 m: |ΔR| = 0.505 m lies between D_thd(4) = 0.476 and D_thd(4.5) = 0.532
    assert list(abd_labels(np.array([4.0, 4.0, 4.5, 4.5, 4.0, 4.0]), da, lam, 0.01)) == [0, 0, 1, 1, 1, 1]
    assert list(abd_labels(np.array([1.0, 1.0, 1.14, 1.14, 1.28]), da, lam, 0.0)) == [0, 0, 1, 1, 2]
    assert list(abd_labels(np.array([1.0, 1.0, 1.14, 1.14, 1.28]), da, lam, 0.02)) == [0, 0, 0, 0, 0]
    rng = np.random.default_rng(5)
    for _ in range(20):
        r = np.repeat(rng.uniform(0.5, 8, 6), 5) + rng.normal(0, 0.01, 30)
        assert np.array_equal(abd_labels(r, da, lam, 0.01), _labels_from_points(r, da, lam, 0.01))


def test_abd_labels_with_the_threshold_at_the_later_beam_fails():
    ex = EX["localization.abd_labels"]

    def later_beam(ranges, delta_alpha, lam, sigma_r):
        r = np.asarray(ranges, float)
        if np.any(r < 0) or not delta_alpha > 0 or not delta_alpha < lam < np.pi or sigma_r < 0:
            raise ValueError("bad input")
        if len(r) == 0:
            return np.zeros(0, int)
        d = np.sqrt(np.maximum(r[:-1] ** 2 + r[1:] ** 2 - 2 * r[:-1] * r[1:] * np.cos(delta_alpha), 0))
        thd = r[1:] * np.sin(delta_alpha) / np.sin(lam - delta_alpha) + 3 * sigma_r
        return np.concatenate([[0], np.cumsum(d >= thd)]).astype(int)

    res = run_checks(ex, later_beam)
    assert res.status == "failed" and any("earlier beam" in f for f in res.failures)


# ----------------------------------------------------------------------------- odometry

def _rim_speed_matrix(beta, base_radius):
    """Rim speed of wheel i for a body twist, from the geometry: wheel i sits at p_i = L(cos β_i, sin β_i)
    and rolls along the tangent t_i = (−sin β_i, cos β_i); its contact point moves at v + ω × p_i."""
    rows = []
    for b in beta:
        p = base_radius * np.array([np.cos(b), np.sin(b)])
        t = np.array([-np.sin(b), np.cos(b)])
        rows.append([t[0], t[1], t @ np.array([-p[1], p[0]])])        # (ω × p) · t
    return np.array(rows)


def _pulses(twist, dt=DT):
    """Encoder counts (float, not rounded) of one cycle at a constant body twist."""
    return _rim_speed_matrix(BETA, L) @ np.asarray(twist) * dt * N_PULSES * GEAR / (2 * np.pi * R_WHEEL)


def _exact_arc(pose, twist, t):
    """Pose after driving the constant body twist [v_x, v_y, ω] for t seconds (closed form)."""
    x, y, th = pose
    vx, vy, w = twist
    if abs(w) < 1e-12:
        c, s = np.cos(th), np.sin(th)
        return np.array([x + (c * vx - s * vy) * t, y + (s * vx + c * vy) * t, th])
    th1 = th + w * t
    # ∫ R(θ(τ)) v dτ with θ(τ) = θ + ωτ
    ix = (np.sin(th1) - np.sin(th)) / w
    iy = (np.cos(th) - np.cos(th1)) / w
    return np.array([x + ix * vx - iy * vy, y + iy * vx + ix * vy, np.angle(np.exp(1j * th1))])


@pytest.mark.parametrize("twist", [[0.5, 0.0, 0.0], [0.0, 0.4, 0.0], [0.4, 0.0, 0.8], [0.3, -0.2, -1.0],
                                   [0.0, 0.0, 1.0]])
def test_dead_reckoning_follows_the_exact_arc(twist):
    pose0, T = np.array([1.0, 2.0, 2.8]), 60                           # 3 s, heading crosses ±π for ω > 0
    poses = dead_reckoning(pose0, np.tile(_pulses(twist), (T, 1)), BETA, *ROBOT)
    exact = np.array([_exact_arc(pose0, twist, (k + 1) * DT) for k in range(T)])
    assert poses.shape == (T, 3)
    assert np.max(np.hypot(*(poses[:, :2] - exact[:, :2]).T)) < 2e-4     # mid-cycle heading: O(δθ²) per cycle
    assert np.max(np.abs(np.angle(np.exp(1j * (poses[:, 2] - exact[:, 2]))))) < 1e-9
    assert np.all((poses[:, 2] > -np.pi) & (poses[:, 2] <= np.pi))


def test_dead_reckoning_matches_an_ode_solution_for_a_varying_twist():
    """Smooth twist v(t); the pulses are the rim displacement of each cycle (integrated finely);
    scipy's solve_ivp integrates ẋ = R(θ) v(t) with tight tolerances."""
    def twist(t):
        return np.array([0.3 + 0.1 * np.sin(t), 0.15 * np.cos(2 * t), 0.8 * np.sin(0.7 * t)])

    T = 160                                                            # 8 s
    M = _rim_speed_matrix(BETA, L)
    pulses = []
    for k in range(T):
        ts = np.linspace(k * DT, (k + 1) * DT, 201)
        rim = np.array([M @ twist(t) for t in ts])
        disp = np.trapezoid(rim, ts, axis=0) if hasattr(np, "trapezoid") else np.trapz(rim, ts, axis=0)
        pulses.append(disp * N_PULSES * GEAR / (2 * np.pi * R_WHEEL))
    poses = dead_reckoning([0.0, 0.0, 0.0], np.array(pulses), BETA, *ROBOT)

    def rhs(t, s):
        vx, vy, w = twist(t)
        c, sn = np.cos(s[2]), np.sin(s[2])
        return [c * vx - sn * vy, sn * vx + c * vy, w]

    sol = solve_ivp(rhs, (0, T * DT), [0.0, 0.0, 0.0], t_eval=DT * np.arange(1, T + 1), rtol=1e-11, atol=1e-12)
    err = np.hypot(*(poses[:, :2] - sol.y[:2].T).T)
    assert np.max(err) < 2e-3 and abs(np.angle(np.exp(1j * (poses[-1, 2] - sol.y[2, -1])))) < 1e-4


def _euler_odometry(pose, pulses, beta, base_radius, wheel_radius, pulses_per_rev, dt):
    """The common slip: the step turned into the world frame at the heading of the cycle's start."""
    if not (dt > 0 and wheel_radius > 0 and base_radius > 0 and pulses_per_rev > 0):
        raise ValueError("bad parameter")
    n = np.asarray(pulses, float)
    if n.ndim != 2 or n.shape[1] != 3:
        raise ValueError("pulses must be (T, 3)")
    b = np.asarray(beta, float)
    J = np.column_stack([-np.sin(b), np.cos(b), np.full(3, base_radius)])
    if abs(np.linalg.det(J)) < 1e-9:
        raise ValueError("singular")
    p = np.array(pose, float)
    out = []
    for row in n:
        d = np.linalg.solve(J, row * 2 * np.pi * wheel_radius / pulses_per_rev)
        c, s = np.cos(p[2]), np.sin(p[2])
        p = p + [c * d[0] - s * d[1], s * d[0] + c * d[1], d[2]]
        p[2] = np.angle(np.exp(1j * p[2]))
        out.append(p.copy())
    return np.array(out).reshape(-1, 3)


def test_odometry_at_the_start_heading_is_worse_and_fails_the_check():
    twist, T = [0.4, 0.0, 0.8], 60
    exact = _exact_arc([0.0, 0.0, 0.0], twist, T * DT)
    euler = _euler_odometry([0.0, 0.0, 0.0], np.tile(_pulses(twist), (T, 1)), BETA, *ROBOT)[-1]
    assert np.hypot(*(euler[:2] - exact[:2])) > 0.01
    res = run_checks(EX["localization.odometry"], _euler_odometry)
    assert res.status == "failed" and any("arc" in f for f in res.failures)


def test_odometry_bad_inputs_raise():
    p = np.zeros((2, 3))
    for args in [(np.zeros(3), np.zeros((2, 2)), BETA, *ROBOT),
                 (np.zeros(3), p, BETA, L, R_WHEEL, N_PULSES * GEAR, 0.0),
                 (np.zeros(3), p, BETA, L, R_WHEEL, 0.0, DT),
                 (np.zeros(3), p, np.array([0.0, np.pi, 0.0]), *ROBOT),
                 (np.zeros(2), p, BETA, *ROBOT)]:
        with pytest.raises(ValueError):
            dead_reckoning(*args)
    assert dead_reckoning([1.0, 2.0, 0.3], np.zeros((0, 3)), BETA, *ROBOT).shape == (0, 3)


# ----------------------------------------------------------------------------- pf_step

def _line_seen_from(pose, map_line):
    """A world line [ρ, α] in the robot frame at ``pose``, by moving two of its points there and
    taking the normal from the robot to the line through them."""
    rho, alpha = map_line
    n, d = np.array([np.cos(alpha), np.sin(alpha)]), np.array([-np.sin(alpha), np.cos(alpha)])
    x, y, th = pose
    c, s = np.cos(th), np.sin(th)
    to_robot = np.array([[c, s], [-s, c]])
    a, b = (to_robot @ (rho * n + t * d - [x, y]) for t in (-3.0, 5.0))
    u = (b - a) / np.hypot(*(b - a))
    foot = a - (a @ u) * u                                             # closest point to the robot
    return np.hypot(*foot), np.arctan2(foot[1], foot[0])


def test_pf_step_three_particles_by_hand():
    """One wall x = 2; the robot sees it 1 m ahead. Particles at x = 1, 1.1, 0.8 (θ = 0) see it at
    ρ = 1, 0.9, 1.2: with R = 0.01 the weights are ∝ 1, e^−0.5, e^−2 = 0.574, 0.348, 0.078, and the
    systematic points 1/6, 1/2, 5/6 fall on parents 0, 0, 1."""
    P = np.array([[1.0, 0.0, 0.0], [1.1, 0.0, 0.0], [0.8, 0.0, 0.0]])
    out = particle_filter_step(P, np.zeros(3), np.zeros((3, 3)), [[1.0, 0.0]], [[2.0, 0.0]], 0.01, 0.01, 0.5)
    assert np.allclose(out, P[[0, 0, 1]])
    # u = 0.95: points 0.317, 0.650, 0.983 → parents 0, 1, 2
    out = particle_filter_step(P, np.zeros(3), np.zeros((3, 3)), [[1.0, 0.0]], [[2.0, 0.0]], 0.01, 0.01, 0.95)
    assert np.allclose(out, P)


def test_pf_step_weighs_headings_through_alpha():
    """Same position, headings 0, 0.1, −0.25; the wall y = 3 seen from (1, 1, 0) at [2, π/2].
    Δα = 0, 0.1, 0.25 with R_α = 0.01: weights ∝ 1, e^−0.5, e^−3.125 = 0.606, 0.367, 0.027; points
    1/6, 1/2, 5/6 → parents 0, 0, 1 (ρ is 2 for all three: only α tells them apart)."""
    P = np.array([[1.0, 1.0, 0.0], [1.0, 1.0, 0.1], [1.0, 1.0, -0.25]])
    seen = [_line_seen_from(p, (3.0, np.pi / 2)) for p in P]
    assert np.allclose([s[0] for s in seen], 2.0)
    assert np.allclose([s[1] for s in seen], np.pi / 2 - P[:, 2])
    out = particle_filter_step(P, np.zeros(3), np.zeros((3, 3)), [[2.0, np.pi / 2]], [[3.0, np.pi / 2]],
                               0.01, 0.01, 0.5)
    w = np.exp(-0.5 * np.array([0.0, 0.1, 0.25]) ** 2 / 0.01)
    w /= w.sum()
    parents = np.searchsorted(np.cumsum(w), (np.arange(3) + 0.5) / 3, side="right")
    assert list(parents) == [0, 0, 1] and np.allclose(out, P[parents])


def test_pf_step_flips_lines_behind_and_wraps_headings():
    """The geometric line-seen-from of the test, for poses on both sides of walls and headings
    near ±π, agrees with what pf_step weighs: a single particle consistent with the observation
    wins every copy."""
    rng = np.random.default_rng(3)
    for _ in range(30):
        line = (rng.uniform(0.5, 5), rng.uniform(-np.pi, np.pi))
        poses = np.column_stack([rng.uniform(-6, 6, 4), rng.uniform(-6, 6, 4), rng.uniform(-np.pi, np.pi, 4)])
        obs = np.array([_line_seen_from(poses[2], line)])
        out = particle_filter_step(poses, np.zeros(3), np.zeros((4, 3)), obs, [line], 1e-4, 1e-4, 0.5)
        assert np.allclose(out, poses[[2, 2, 2, 2]]), (line, poses)


def test_pf_step_agrees_with_a_bayes_grid_posterior():
    """20 000 particles from one pose, position noise only: the predicted density is Gaussian. The
    mean of the resampled cloud must be the posterior mean of a brute-force grid (prior × eq. 9)."""
    rng = np.random.default_rng(11)
    M, sig = 20000, 0.06
    p0 = np.array([1.5, 1.0, 0.3])
    delta = np.array([0.1, 0.05, 0.0])
    noise = np.column_stack([rng.normal(0, sig, (M, 2)), np.zeros(M)])
    walls = np.array([[4.0, 0.0], [3.0, np.pi / 2]])                  # x = 4 and y = 3
    true = np.array([1.62, 1.17, 0.3])                               # where the robot really is
    obs = np.array([_line_seen_from(true, w) for w in walls])
    rv = 0.03 ** 2
    out = particle_filter_step(np.tile(p0, (M, 1)), delta, noise, obs, walls, rv, 0.01, float(rng.random()))
    # grid: predicted position = p0 + R(θ0)(δ + ε), ε ~ N(0, σ² I) → N(p0 + R δ, σ² I)
    c, s = np.cos(p0[2]), np.sin(p0[2])
    mu = p0[:2] + np.array([c * delta[0] - s * delta[1], s * delta[0] + c * delta[1]])
    gx, gy = np.meshgrid(np.linspace(mu[0] - 5 * sig, mu[0] + 5 * sig, 401),
                         np.linspace(mu[1] - 5 * sig, mu[1] + 5 * sig, 401), indexing="ij")
    logp = -0.5 * ((gx - mu[0]) ** 2 + (gy - mu[1]) ** 2) / sig ** 2
    logp -= 0.5 * ((obs[0, 0] - (4.0 - gx)) ** 2 + (obs[1, 0] - (3.0 - gy)) ** 2) / rv
    post = np.exp(logp - logp.max())
    post /= post.sum()
    mean = np.array([np.sum(post * gx), np.sum(post * gy)])
    sd = np.sqrt(np.array([np.sum(post * (gx - mean[0]) ** 2), np.sum(post * (gy - mean[1]) ** 2)]))
    assert np.linalg.norm(mean - mu) > 0.05                           # the scan moves the estimate...
    assert np.allclose(out[:, :2].mean(axis=0), mean, atol=1.5e-3)    # ...to the Bayes posterior
    assert np.allclose(out[:, :2].std(axis=0), sd, rtol=0.05)
    assert np.allclose(out[:, 2], 0.3)


def test_pf_step_wrong_variants_fail():
    ex = EX["localization.pf_step"]

    def weigh(P, obs, mp, rv, av, use_alpha=True, flip=True):
        c, s = np.cos(mp[:, 1]), np.sin(mp[:, 1])
        rp = mp[None, :, 0] - (P[:, :1] * c + P[:, 1:2] * s)
        ap = mp[None, :, 1] - P[:, 2:3]
        if flip:
            ap = np.where(rp < 0, ap + np.pi, ap)
            rp = np.abs(rp)
        da = np.angle(np.exp(1j * (obs[None, :, 1] - ap)))
        logw = -0.5 * np.sum((obs[None, :, 0] - rp) ** 2, axis=1) / rv
        if use_alpha:
            logw = logw - 0.5 * np.sum(da ** 2, axis=1) / av
        w = np.exp(logw - logw.max())
        return w / w.sum()

    def variant(use_alpha=True, flip=True, predict=True):
        def pf_step(particles, delta, noise, lines_obs, map_lines, range_var, angle_var, u):
            P = np.asarray(particles, float)
            obs, mp = np.asarray(lines_obs, float).reshape(-1, 2), np.asarray(map_lines, float).reshape(-1, 2)
            if (len(P) == 0 or np.shape(noise) != P.shape or obs.shape != mp.shape or not range_var > 0
                    or not angle_var > 0 or not 0 <= u < 1):
                raise ValueError("bad input")
            if predict:
                d = np.asarray(delta, float) + np.asarray(noise, float)
                th = P[:, 2] + d[:, 2] / 2
                P = np.column_stack([P[:, 0] + np.cos(th) * d[:, 0] - np.sin(th) * d[:, 1],
                                     P[:, 1] + np.sin(th) * d[:, 0] + np.cos(th) * d[:, 1],
                                     np.angle(np.exp(1j * (P[:, 2] + d[:, 2])))])
            w = weigh(P, obs, mp, range_var, angle_var, use_alpha, flip)
            c = np.cumsum(w)
            c[-1] = 1.0
            idx = np.minimum(np.searchsorted(c, (np.arange(len(w)) + u) / len(w), side="right"), len(w) - 1)
            return P[idx]
        return pf_step

    assert run_checks(ex, variant()).status == "passed"                # the test's own version is right
    for kw, label in [(dict(use_alpha=False), "only α"), (dict(flip=False), "flips"),
                      (dict(predict=False), "prediction")]:
        res = run_checks(ex, variant(**kw))
        assert res.status == "failed" and any(label in f for f in res.failures), kw
        assert res.points < ex.points


# ----------------------------------------------------------------------------- resample_indices (simulator)

def _sim_metrics(func, seed=20261213):
    ex = EX["localization.resample_indices"]
    return [ex.simulation.run(func, *c.args) for c in ex.cases(seed)]


def _systematic(weights, u):
    w = np.asarray(weights, float)
    c = np.cumsum(w / w.sum())
    c[-1] = 1.0
    return np.minimum(np.searchsorted(c, (np.arange(len(w)) + u[0]) / len(w), side="right"), len(w) - 1)


def test_the_resampler_in_the_loop_meets_the_bounds_with_margin_and_fast():
    import time

    from course_pkg.localization.resampling import stratified_indices

    ex = EX["localization.resample_indices"]
    assert ex.simulation is not None and ex.reference is stratified_indices
    bounds = {b.metric: b.limit for b in ex.simulation.bounds}
    assert bounds == {"rms_error_m": 0.10, "final_error_m": 0.10}
    for seed in (20261213, 123):
        t = time.perf_counter()
        runs = _sim_metrics(stratified_indices, seed)
        assert time.perf_counter() - t < 8.0
        for m in runs:
            assert m["rms_error_m"] < 0.6 * bounds["rms_error_m"], m
            assert m["final_error_m"] < 0.6 * bounds["final_error_m"], m
            assert m["finished"] == 1.0
            assert m["trace"]["true"].shape == m["trace"]["estimate"].shape
    t = time.perf_counter()
    res = run_checks(ex, _systematic, watch=True)                   # a student's own systematic resampler
    assert res.status == "passed" and res.points == ex.points, res.message
    assert time.perf_counter() - t < 12.0


@pytest.mark.parametrize("broken", ["keeps particle 0", "ignores the weights", "draws uniformly", "inverted weights"])
def test_a_broken_resampler_loses_the_robot(broken):
    def resample_indices(weights, u):
        n = len(weights)
        if broken == "keeps particle 0":
            return np.zeros(n, dtype=int)
        if broken == "ignores the weights":
            return np.arange(n)
        if broken == "draws uniformly":
            return np.minimum((np.asarray(u) * n).astype(int), n - 1)
        return _systematic(np.max(weights) - np.asarray(weights) + 1e-12, u)

    ex = EX["localization.resample_indices"]
    res = run_checks(ex, resample_indices)
    assert res.status == "failed" and res.points == 0.0, res.message
    assert all("RMS position error" in f for f in res.failures)


def test_the_loop_rejects_what_it_cannot_use():
    ex = EX["localization.resample_indices"]
    args = ex.cases(1)[1].args
    for bad, why in [(lambda w, u: w, "non-integer"), (lambda w, u: np.zeros(3, int), "shape"),
                     (lambda w, u: np.full(len(w), len(w)), "outside"), (lambda w, u: None, "shape")]:
        with pytest.raises(ValueError, match=why):
            ex.simulation.run(bad, *args)

    def raises(w, u):
        raise ZeroDivisionError("the student's bug")
    with pytest.raises(ZeroDivisionError):                            # not caught by the loop
        ex.simulation.run(raises, *args)
