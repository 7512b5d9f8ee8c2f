"""The particle filter: fallback on useless scans, convergence, a short route, reproduce/bench ids,
and the exercises' references and checks."""

import numpy as np
import pytest

from course_pkg.checker import run_checks
from course_pkg.localization import bench, exercises, reproduce
from course_pkg.localization.features import fit_line_as_printed
from course_pkg.localization.lidar import LaserScanner
from course_pkg.localization.pf import ParticleFilter
from course_pkg.localization.resampling import METHODS
from course_pkg.localization.simulate import run_route
from course_pkg.localization.world import load_world


def _filter(method="systematic", n=300, pose=(6.0, 1.3, 0.1), seed=0):
    world = load_world()
    sc = LaserScanner.from_model()
    pf = ParticleFilter.from_model(world, sc, method, np.random.default_rng(seed), np.array(pose), n_particles=n)
    return world, sc, pf


@pytest.mark.parametrize("scan", ["empty", "all_max"])
def test_fallback_skips_the_correction(scan):
    world, sc, pf = _filter()
    ranges = np.zeros(0) if scan == "empty" else np.full(sc.beams, sc.max_range)
    pf.predict(np.array([0.02, 0.0, 0.0]))
    before = pf.particles.copy()
    info = pf.correct(ranges)
    assert not info.corrected
    assert np.array_equal(pf.particles, before)
    info = pf.update(np.array([0.02, 0.0, 0.0]), ranges)
    assert not info.corrected and np.all(np.isfinite(pf.estimate()))


def test_bad_scan_shape_raises():
    world, sc, pf = _filter()
    with pytest.raises(ValueError, match="ranges"):
        pf.correct(np.ones(10))
    with pytest.raises(ValueError, match="method"):
        _filter(method="roulette")
    with pytest.raises(ValueError, match="n_particles"):
        _filter(n=0)


@pytest.mark.parametrize("method", METHODS)
def test_filter_pulls_an_offset_cloud_back(method):
    # near the east end of the south corridor, where walls across the corridor pin x down
    world, sc, pf = _filter(method, pose=(22.2, 1.65, 0.32))     # believes 0.25 m and 1° off
    pf.particles[:, :2] += np.random.default_rng(1).normal(0, 0.15, (pf.n_particles, 2))
    space = world.build_space()
    true = np.array([22.0, 1.5, 0.3])
    rng = np.random.default_rng(2)
    err0 = np.hypot(*(pf.estimate() - true)[:2])
    for _ in range(8):
        info = pf.update(np.zeros(3), sc.scan(space, true, rng))
        assert info.corrected
    assert np.hypot(*(pf.estimate() - true)[:2]) < min(0.05, err0 / 3)


def test_rho_only_weights_lose_the_heading():
    """With eq. (9) as printed, a heading error is not corrected; with the Δα term it is."""
    errs = {}
    for use_alpha in (False, True):
        world, sc, pf = _filter(pose=(6.0, 1.3, 0.1 + 0.15))
        pf.particles[:, 2] += np.random.default_rng(1).normal(0, 0.08, pf.n_particles)
        pf.use_alpha = use_alpha
        space = world.build_space()
        rng = np.random.default_rng(2)
        for _ in range(10):
            pf.update(np.zeros(3), sc.scan(space, np.array([6.0, 1.3, 0.1]), rng))
        errs[use_alpha] = abs(pf.estimate()[2] - 0.1)
    assert errs[True] < 0.02 and errs[False] > 2 * errs[True]


def test_short_route_keeps_the_estimate_close():
    r = run_route("rsr", seed=0, max_time=25.0)
    e = r.estimate_error
    assert len(r.time) > 100 and r.corrections > 50
    assert np.max(np.hypot(e[:, 0], e[:, 1])) < 0.1
    assert np.max(np.abs(e[:, 2])) < np.radians(5)


def test_reproduce_rows_have_the_fixed_ids():
    rows = reproduce.reproduce(quick=True, seeds=1, processes=1, max_time=4.0)
    ids = [r.id for r in rows]
    want = [f"table1.{m}.{q}" for m in METHODS for q in ("x_error", "y_error", "theta_error_deg")]
    want += [f"montecarlo.{m}.position_error_p95" for m in METHODS] + ["odometry_only.position_error"]
    want += ["routes.unfinished", "table2.used_les", "table2.used_pct"]
    assert ids == want
    for r in rows:
        assert np.isfinite(r.ours) and isinstance(r.ok, bool)
    assert rows[0].paper == 0.09 and rows[-4].paper is None
    by = {r.id: r for r in rows}
    # 4 s of route: nobody is back home, and the rows say so
    assert by["routes.unfinished"].ours == 5 and not by["routes.unfinished"].ok
    assert not any(by[f"table1.{m}.x_error"].ok for m in METHODS)
    assert not any(by[f"montecarlo.{m}.position_error_p95"].ok for m in METHODS)
    assert by["table2.used_les"].ours == 7938 and by["table2.used_pct"].kind == "paper_arithmetic"


def test_bench_rows_have_the_fixed_ids(monkeypatch):
    monkeypatch.setattr(bench, "best_time", lambda f, repeat=1, number=1: (f(), 1e-3)[1])
    rows = bench.run(quick=True)
    ids = [r.id for r in rows]
    assert ids == [f"resample.{m}.n{n}" for n in (1000, 10000, 100000) for m in METHODS] + ["pf.update.m1000", "lidar.scan"]
    assert all(r.peer and r.peer.startswith("filterpy") for r in rows[:15])


@pytest.mark.parametrize("ex", exercises.EXERCISES, ids=lambda e: e.id)
def test_exercise_reference_passes_its_own_check(ex):
    assert ex.id.startswith("localization.")
    res = run_checks(ex, ex.reference, seed=123)
    assert res.status == "passed", res.message


def test_exercise_checks_catch_wrong_answers():
    ex = {e.id: e for e in exercises.EXERCISES}
    assert run_checks(ex["localization.fit_line"], fit_line_as_printed).status == "failed"
    from course_pkg.localization.resampling import systematic_counts
    assert run_checks(ex["localization.residual_counts"],
                      lambda w, u: systematic_counts(w, float(u[0]))).status == "failed"

    def no_validation(weights, u):
        w = np.asarray(weights, float)
        with np.errstate(all="ignore"):
            w = w / w.sum()
            return np.diff(np.clip(np.ceil(len(w) * np.concatenate([[0], np.cumsum(w)]) - u), 0, len(w))).astype(int)
    res = run_checks(ex["localization.systematic_counts"], no_validation)
    assert res.status == "failed" and "ValueError" in res.message
    assert exercises.NOTEBOOKS == {"localization": [e.id for e in exercises.EXERCISES]}


def test_route_survives_blind_scans(monkeypatch):
    """A scanner that never sees anything: every correction falls back, the drive goes on."""
    monkeypatch.setattr(LaserScanner, "scan", lambda self, space, pose, rng=None: np.full(self.beams, self.max_range))
    r = run_route("stratified", seed=0, max_time=5.0)
    assert r.corrections == 0 and r.fallbacks > 10 and len(r.time) == 100
    assert np.all(np.isfinite(r.estimate))


def test_particle_weights_exercise_teaches_the_corrected_weight():
    """The exercise's reference is eq. (9) corrected: the printed ρ-only weight fails its check."""
    from course_pkg.localization.features import particle_weights
    ex = {e.id: e for e in exercises.EXERCISES}["localization.particle_weights"]

    def rho_only(lines_obs, lines_pred, range_var, angle_var):
        obs, pred = np.asarray(lines_obs, float), np.asarray(lines_pred, float)
        if angle_var <= 0:
            raise ValueError("angle_var must be positive")
        return particle_weights(obs[:, 0], pred[:, :, 0].reshape(len(pred), len(obs)), range_var)
    res = run_checks(ex, rho_only, seed=123)
    assert res.status == "failed" and any("only α tells them apart" in f for f in res.failures)
