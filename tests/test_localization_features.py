"""ABD, IEPF, least-squares lines and the map match (paper 2, eqs. 3-9), and the errata."""

import numpy as np
import pytest

from course_pkg.localization import features as F
from course_pkg.localization.lidar import LaserScanner
from course_pkg.localization.world import load_world, segments_to_polar


def _line_points(rho, alpha, t):
    n, d = np.array([np.cos(alpha), np.sin(alpha)]), np.array([-np.sin(alpha), np.cos(alpha)])
    return rho * n + np.outer(t, d)


def _same_line(a, b, tol=1e-9):
    da = np.arctan2(np.sin(a[1] - b[1]), np.cos(a[1] - b[1]))
    return abs(a[0] - b[0]) < tol and abs(da) < tol


def test_fit_line_recovers_known_lines():
    rng = np.random.default_rng(0)
    for _ in range(300):
        rho, alpha = rng.uniform(0.01, 9), rng.uniform(-np.pi, np.pi)
        pts = _line_points(rho, alpha, rng.uniform(-3, 3, size=int(rng.integers(2, 30))))
        assert _same_line(F.fit_line(pts), (rho, alpha), 1e-7)
        noisy = pts + rng.normal(0, 0.01, pts.shape)
        if len(pts) >= 10:
            fit = F.fit_line(noisy)
            assert abs(fit[0] - rho) < 0.05 and abs(np.sin(fit[1] - alpha)) < 0.05


def test_fit_line_is_total_least_squares():
    """The corrected eq. (5) is the minimiser of Σ normal distance²: compare with the SVD solution."""
    rng = np.random.default_rng(1)
    for _ in range(100):
        pts = rng.normal(size=(20, 2)) * [3.0, 0.3] @ np.array([[0.6, 0.8], [-0.8, 0.6]]) + rng.uniform(-5, 5, 2)
        rho, alpha = F.fit_line(pts)
        c = pts - pts.mean(axis=0)
        normal = np.linalg.svd(c)[2][-1]                     # direction of least spread
        assert abs(abs(normal @ [np.cos(alpha), np.sin(alpha)]) - 1) < 1e-9
        assert rho >= 0 and -np.pi < alpha <= np.pi


def test_erratum_eq5_atan_picks_the_wrong_direction():
    """Erratum (eq. 5): with atan instead of atan2 the fit is wrong whenever Σ(y_m−y_i)² < Σ(x_m−x_i)².

    The horizontal wall y = 2 (normal α = π/2) comes out with α = 0, i.e. the wall's own direction.
    """
    x = np.linspace(-1, 1, 15)
    pts = np.column_stack([x, np.full_like(x, 2.0)])
    printed = F.fit_line_as_printed(pts)
    assert abs(printed[1]) < 1e-12 and F.line_residual_rms(pts, printed) > 0.5
    fixed = F.fit_line(pts)
    assert _same_line(fixed, (2.0, np.pi / 2)) and F.line_residual_rms(pts, fixed) < 1e-12
    rng = np.random.default_rng(2)
    wrong = 0
    for _ in range(400):
        alpha = rng.uniform(-np.pi, np.pi)
        pts = _line_points(rng.uniform(0.5, 5), alpha, rng.uniform(-2, 2, 12))
        wrong += F.line_residual_rms(pts, F.fit_line_as_printed(pts)) > 1e-6
        assert F.line_residual_rms(pts, F.fit_line(pts)) < 1e-9
    assert 0.3 < wrong / 400 < 0.7              # about half the directions are fitted wrong


def test_erratum_eq9_rho_only_is_blind_to_heading():
    """Erratum (eq. 9): ρ of a map line seen from a particle does not depend on its heading, so the
    printed weight cannot prefer the right heading; the corrected one (with Δα) does."""
    world = load_world()
    scanner = LaserScanner.from_model()
    space = world.build_space()
    true = np.array([6.0, 1.3, 0.05])
    ranges = scanner.scan(space, true, None)
    lines = F.extract_lines(ranges, scanner.angles, scanner.range_noise_std, scanner.max_range)
    assert len(lines) >= 3
    particles = np.array([true, true + [0, 0, 0.08], true + [0, 0, -0.08]])
    rp, _ = F.map_seen_from(particles, world.map_polar())
    assert np.allclose(rp[0], rp[1]) and np.allclose(rp[0], rp[2])
    rho_only = F.match_log_likelihood(lines, particles, world.walls, world.map_polar(), use_alpha=False)
    full = F.match_log_likelihood(lines, particles, world.walls, world.map_polar(), use_alpha=True)
    assert np.allclose(rho_only, rho_only[0], atol=1e-9)
    assert full[0] > full[1] + 5 and full[0] > full[2] + 5


def test_abd_threshold_formula_and_errors():
    da, lam, s = np.radians(1), np.radians(10), 0.01
    assert F.abd_threshold(2.0, da, lam, s) == pytest.approx(2 * np.sin(da) / np.sin(lam - da) + 0.03)
    assert F.abd_threshold(0.0, da, lam, s) == pytest.approx(0.03)
    for args, name in [((2.0, da, da, s), "lam"), ((2.0, -da, lam, s), "delta_alpha"),
                       ((2.0, da, lam, -s), "sigma_r"), ((-1.0, da, lam, s), "r_n")]:
        with pytest.raises(ValueError, match=name):
            F.abd_threshold(*args)


def test_abd_distance_is_the_law_of_cosines():
    rng = np.random.default_rng(3)
    r1, r2, da = rng.uniform(0.1, 5, 50), rng.uniform(0.1, 5, 50), rng.uniform(0.001, 0.1, 50)
    p1 = np.column_stack([r1, np.zeros(50)])
    p2 = np.column_stack([r2 * np.cos(da), r2 * np.sin(da)])
    assert np.allclose(F.abd_distance(r1, r2, da), np.hypot(*(p2 - p1).T))


def test_abd_splits_near_and_far_walls_and_max_range():
    da = np.radians(1)
    a = np.arange(40) * da - 0.3
    r = np.where(np.arange(40) < 20, 2.0 / np.cos(a), 4.0 / np.cos(a))
    r[30:33] = 10.0                                             # three beams at max range
    clusters = F.abd_clusters(r, a, np.radians(10), 0.01, max_range=10.0)
    assert [c.tolist() for c in clusters] == [list(range(20)), list(range(20, 30)), list(range(33, 40))]
    labels = F.abd_labels(r[:30], da, np.radians(10), 0.01)
    assert labels.tolist() == [0] * 20 + [1] * 10
    assert F.abd_clusters(np.zeros(0), np.zeros(0), 0.2, 0.01) == []


def test_iepf_splits_an_L_at_its_corner():
    leg1 = np.column_stack([np.linspace(0, 2, 11), np.zeros(11)])
    leg2 = np.column_stack([np.full(10, 2.0), np.linspace(0.2, 2, 10)])
    segs = F.iepf_split(np.vstack([leg1, leg2]), 0.05)
    assert segs == [(0, 10), (10, 20)]
    assert F.iepf_split(leg1, 0.05) == [(0, 10)]
    with pytest.raises(ValueError, match="threshold"):
        F.iepf_split(leg1, 0.0)


def test_lines_from_a_simulated_scan_match_the_map():
    world = load_world()
    scanner = LaserScanner.from_model()
    space = world.build_space()
    rng = np.random.default_rng(4)
    for pose in ([6.0, 1.3, 0.1], [11.0, 4.0, 1.5], [22.8, 7.0, 1.6], [15.0, 12.8, np.pi]):
        pose = np.array(pose)
        ranges = scanner.scan(space, pose, rng)
        lines = F.extract_lines(ranges, scanner.angles, scanner.range_noise_std, scanner.max_range)
        assert len(lines) >= 2
        rp, ap = F.map_seen_from(pose[None], world.map_polar())
        matched = 0
        for rho, alpha in lines.polar:
            dr = np.abs(rp[0] - rho)
            da = np.abs(np.arctan2(np.sin(ap[0] - alpha), np.cos(ap[0] - alpha)))
            matched += np.any((dr < 0.03) & (da < np.radians(2)))
        assert matched >= len(lines) - 2                       # the cabinet (two faces) is not in the map


def test_extract_lines_fallback_and_errors():
    scanner = LaserScanner.from_model()
    a = scanner.angles
    assert len(F.extract_lines(np.full(len(a), scanner.max_range), a, 0.01, scanner.max_range)) == 0
    assert len(F.extract_lines(np.zeros(0), np.zeros(0), 0.01, scanner.max_range)) == 0
    with pytest.raises(ValueError, match="angles"):
        F.extract_lines(np.ones(5), a, 0.01, 10.0)
    with pytest.raises(ValueError, match="ranges"):
        F.extract_lines(np.full(len(a), np.nan), a, 0.01, 10.0)


def test_pruned_match_equals_brute_force():
    """The candidate pruning in match_log_likelihood loses no match (brute force over all lines)."""
    world = load_world()
    scanner = LaserScanner.from_model()
    space = world.build_space()
    rng = np.random.default_rng(5)
    true = np.array([11.0, 1.2, 0.3])
    lines = F.extract_lines(scanner.scan(space, true, rng), scanner.angles, 0.01, scanner.max_range)
    P = true + rng.normal(0, [0.2, 0.2, 0.1], size=(200, 3))
    p = F.MatchParams()
    got = F.match_log_likelihood(lines, P, world.walls, world.map_polar(), p)
    rp, ap = F.map_seen_from(P, world.map_polar())
    seg = world.walls
    d = seg[:, 1] - seg[:, 0]
    length = np.hypot(*d.T)
    u = d / length[:, None]
    want = np.zeros(len(P))
    gate = p.gate_range ** 2 / p.range_var + p.gate_angle ** 2 / p.angle_var
    for m in range(len(P)):
        c, s = np.cos(P[m, 2]), np.sin(P[m, 2])
        for k, (rho, alpha) in enumerate(lines.polar):
            mid = lines.midpoints[k]
            mw = P[m, :2] + [c * mid[0] - s * mid[1], s * mid[0] + c * mid[1]]
            best = gate
            for j in range(len(seg)):
                dr = rho - rp[m, j]
                da = np.arctan2(np.sin(alpha - ap[m, j]), np.cos(alpha - ap[m, j]))
                t = (mw - seg[j, 0]) @ u[j]
                if abs(dr) < p.gate_range and abs(da) < p.gate_angle and -p.overlap_margin < t < length[j] + p.overlap_margin:
                    best = min(best, dr * dr / p.range_var + da * da / p.angle_var)
            want[m] -= 0.5 * best
    assert np.allclose(got, want)


def test_particle_weights_eq9():
    w = F.particle_weights(np.array([2.0]), np.array([[2.0], [2.1]]), 0.01)
    ratio = F.gaussian_weight(0.1, 0.01) / F.gaussian_weight(0.0, 0.01)
    assert w.sum() == pytest.approx(1) and w[1] / w[0] == pytest.approx(ratio)
    assert F.gaussian_weight(0.0, 0.01) == pytest.approx(1 / np.sqrt(2 * np.pi * 0.01))
    with pytest.raises(ValueError, match="R"):
        F.particle_weights(np.array([2.0]), np.array([[2.0]]), 0.0)


def test_segments_to_polar():
    pol = segments_to_polar(np.array([[[0, 2], [5, 2]], [[-3, -1], [-3, 4]], [[1, -1], [3, 1]]]))
    assert _same_line(pol[0], (2, np.pi / 2)) and _same_line(pol[1], (3, np.pi))
    assert _same_line(pol[2], (np.sqrt(2), -np.pi / 4))


def test_erratum_table2_arithmetic():
    """Erratum (Table II): 7938 LEs are *used* out of the device's 15,408 (header and totals swapped).
    The rows ``table2.*`` sum the paper's printed parts; the header's reading fails their criteria."""
    from course_pkg.localization import reproduce as R
    used, pct = R.table2_usage()
    assert used == R.PAPER_TABLE2_TOTAL and round(pct, 1) == R.PAPER_TABLE2_PCT
    hardware = sum(R.PAPER_TABLE2_HARDWARE.values())
    assert round(100 * hardware / R.DEVICE_LES, 1) == 12.1 and round(100 * R.PAPER_TABLE2_SOFTWARE / R.DEVICE_LES, 1) == 39.4
    header_reading = 100 * used / R.PAPER_TABLE2_TOTAL            # the header's 7938 as the capacity
    assert not R.CRITERIA["table2.used_pct"](header_reading)
    rows = {r.id: r for r in R.table2_rows()}
    assert rows["table2.used_les"].ok and rows["table2.used_pct"].ok