"""KLD-sampling MCL (section III, Table I): the sample-size bound, the stopping rule, the models,
and global localization on the restaurant floor."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import chi2

from course_pkg.restaurant.global_localization import LOOP, GlobalLocalizationRun, lds_scan, run_global_localization
from course_pkg.restaurant.kld import (KLDParams, KLDSamplingMCL, LikelihoodField, bin_keys, kld_resample,
                                       kld_sample_size, sample_motion_model_odometry)
from course_pkg.restaurant.world import load_restaurant

BINS = (0.25, 0.25, math.radians(10.0))


def still(states, rng):
    """A motion model that does not move: the resampled set is the drawn particles."""
    return states.copy()


# --------------------------------------------------------------------------- kld_sample_size

def test_sample_size_by_hand():
    # k = 2, ε = 0.05, δ = 0.01: z_0.99 = 2.3263479, 2/(9·1) = 0.2222222, sqrt = 0.4714045
    # {1 − 0.2222222 + 0.4714045 · 2.3263479}³ = 1.8744334³ = 6.5857731; × 1/(2·0.05) = 65.857731
    assert kld_sample_size(2, 0.05, 0.01) == pytest.approx(65.857731, rel=1e-7)
    # k = 101: 100/0.1 · {1 − 2/900 + sqrt(2/900) · 2.3263479}³ = 1000 · 1.1074030³ = 1358.2008
    assert kld_sample_size(101, 0.05, 0.01) == pytest.approx(1358.2008, rel=1e-6)
    # ε = 0.2 divides the k = 2 value by 4
    assert kld_sample_size(2, 0.2, 0.01) == pytest.approx(65.857731 / 4, rel=1e-7)


@pytest.mark.parametrize("k", [0, 1])
def test_sample_size_convention_for_one_bin(k):
    assert kld_sample_size(k, 0.05, 0.01) == 1.0
    assert kld_sample_size(np.int64(k), 0.5, 0.3) == 1.0


@pytest.mark.parametrize("delta, ks", [(0.01, [2, 3, 5, 10, 30, 100, 1000, 5000]),
                                       (0.05, [4, 5, 10, 30, 100, 1000]),
                                       (0.1, [4, 10, 100, 1000])])
def test_sample_size_is_the_chi_square_quantile(delta, ks):
    # the formula is Wilson–Hilferty's approximation of χ²_{k−1, 1−δ} / (2ε): within 1 % (its worst
    # case is one degree of freedom, k = 2, at large δ: 2.5 % at δ = 0.05, hence k ≥ 4 there)
    for eps in (0.01, 0.05, 0.2):
        for k in ks:
            exact = chi2.ppf(1 - delta, k - 1) / (2 * eps)
            assert kld_sample_size(k, eps, delta) == pytest.approx(exact, rel=0.01), (k, eps, delta)


def _kl_below(k, n, eps, rng, trials=20000):
    """Fraction of multinomial samples of size n from a random k-bin p with KL(p̂ ‖ p) < eps."""
    p = rng.dirichlet(np.full(k, 5.0))
    c = rng.multinomial(n, p, size=trials)
    ph = c / n
    with np.errstate(divide="ignore", invalid="ignore"):
        kl = np.where(c > 0, ph * np.log(ph / p), 0.0).sum(axis=1)
    return float(np.mean(kl < eps))


@pytest.mark.parametrize("k, eps, delta", [(10, 0.05, 0.1), (10, 0.05, 0.01), (5, 0.02, 0.1)])
def test_sample_size_meets_its_definition(k, eps, delta):
    # the definition: with M_x samples, P(KL(sample-based ‖ true) < ε) = 1 − δ
    rng = np.random.default_rng(1)
    n = math.ceil(kld_sample_size(k, eps, delta))
    assert abs(_kl_below(k, n, eps, rng) - (1 - delta)) < 0.015
    # and it is not so by accident: half as many samples miss the bound much more often
    assert _kl_below(k, n // 2, eps, rng) < 1 - delta - 0.05


def test_sample_size_monotone():
    m = [kld_sample_size(k, 0.05, 0.01) for k in range(1, 400)]
    assert np.all(np.diff(m) > 0)
    slope = (m[-1] - m[-101]) / 100
    assert 10.0 < slope < 12.0  # nearly linear in k, slope a little above 1/(2ε) = 10
    e = [kld_sample_size(50, eps, 0.01) for eps in (0.2, 0.1, 0.05, 0.02, 0.01)]
    assert np.all(np.diff(e) > 0)  # grows with 1/ε
    assert e[-1] == pytest.approx(e[0] * 20)  # exactly ∝ 1/ε
    d = [kld_sample_size(50, 0.05, delta) for delta in (0.5, 0.2, 0.1, 0.01, 0.001)]
    assert np.all(np.diff(d) > 0)  # and with the confidence 1 − δ


@pytest.mark.parametrize("kwargs, name", [
    (dict(k=-1), "k"), (dict(k=2.5), "k"), (dict(k=True), "k"), (dict(k="3"), "k"), (dict(k=None), "k"),
    (dict(epsilon=0.0), "epsilon"), (dict(epsilon=-0.1), "epsilon"), (dict(epsilon=float("nan")), "epsilon"),
    (dict(epsilon="a"), "epsilon"),
    (dict(delta=0.0), "delta"), (dict(delta=1.0), "delta"), (dict(delta=1.5), "delta"), (dict(delta=-0.2), "delta"),
])
def test_sample_size_bad_arguments(kwargs, name):
    args = dict(k=10, epsilon=0.05, delta=0.01) | kwargs
    with pytest.raises(ValueError, match=f"^{name} "):
        kld_sample_size(**args)


# --------------------------------------------------------------------------- the stopping rule

def three_bins():
    """Three particles in three different bins, equally weighted."""
    return np.array([[0.1, 0.1, 0.0], [1.1, 0.1, 0.0], [0.1, 1.1, 0.0]]), np.ones(3)


@pytest.mark.parametrize("batch", [1, 7, 256, 10000])
def test_resampling_stops_at_the_bound(batch):
    p, w = three_bins()
    rng = np.random.default_rng(0)
    res = kld_resample(p, w, still, BINS, 0.05, 0.01, 10, 5000, rng, batch=batch)
    assert res.k == 3  # all three bins get drawn long before M_x(3) = 92.2
    assert res.m == math.ceil(kld_sample_size(3, 0.05, 0.01)) == 93
    assert res.m_x == pytest.approx(kld_sample_size(3, 0.05, 0.01))


def test_resampling_stops_at_max_of_bound_and_min():
    p, w = three_bins()
    rng = np.random.default_rng(0)
    assert kld_resample(p, w, still, BINS, 0.05, 0.01, 200, 5000, rng).m == 200  # M_min > M_x
    assert kld_resample(p, w, still, BINS, 0.05, 0.01, 10, 50, rng).m == 50  # capped at M_max
    one = np.tile([[3.0, 3.0, 1.0]], (5, 1))
    res = kld_resample(one, np.ones(5), still, BINS, 0.05, 0.01, 37, 5000, rng)
    assert (res.m, res.k) == (37, 1)  # one bin: M_x = 1, M_min decides


def test_resampling_draws_by_weight():
    p, _ = three_bins()
    res = kld_resample(p, [0.0, 1.0, 0.0], still, BINS, 0.05, 0.01, 20, 5000, np.random.default_rng(0))
    assert np.all(res.parents == 1) and np.allclose(res.particles, p[1])
    res = kld_resample(p, [1.0, 3.0, 0.0], still, BINS, 0.05, 0.01, 4000, 4000, np.random.default_rng(0))
    assert np.mean(res.parents == 1) == pytest.approx(0.75, abs=0.03)


@pytest.mark.parametrize("batch", [1, 64, 256])
def test_resampling_rule_holds_on_every_prefix(batch):
    # a spread-out cloud and a noisy motion model: replay the one-at-a-time loop on the returned
    # draws (in draw order) and check that it would have stopped exactly where kld_resample did
    rng = np.random.default_rng(3)
    p = np.column_stack([rng.normal(5, 0.2, 300), rng.normal(5, 0.2, 300), rng.uniform(-0.2, 0.2, 300)])

    def noisy(s, g):
        return s + g.normal(0, [0.05, 0.05, 0.02], s.shape)

    m_min, m_max = 50, 5000
    res = kld_resample(p, rng.random(300), noisy, BINS, 0.05, 0.01, m_min, m_max, rng, batch=batch)
    keys = bin_keys(res.particles, BINS)
    seen, k = set(), 0
    for m in range(1, res.m + 1):
        if keys[m - 1] not in seen:
            seen.add(keys[m - 1])
            k += 1
        done = (m >= kld_sample_size(k, 0.05, 0.01) and m >= m_min) or m >= m_max
        assert done == (m == res.m), m
    assert k == res.k
    assert 200 < res.m < m_max  # the case is not trivial


def test_resampling_bad_arguments():
    p, w = three_bins()
    rng = np.random.default_rng(0)
    ok = dict(particles=p, weights=w, propagate=still, bin_size=BINS, epsilon=0.05, delta=0.01,
              min_particles=10, max_particles=100, rng=rng)
    for bad, name in [(dict(weights=[1.0, -1.0, 1.0]), "weights"), (dict(weights=[0.0, 0.0, 0.0]), "weights"),
                      (dict(weights=[1.0, 1.0]), "weights"), (dict(particles=np.zeros((3, 2))), "particles"),
                      (dict(propagate=3), "propagate"), (dict(bin_size=(0.25, 0.0, 0.1)), "bin_size"),
                      (dict(epsilon=0), "epsilon"), (dict(delta=1), "delta"), (dict(min_particles=0), "min_particles"),
                      (dict(max_particles=5), "max_particles"), (dict(batch=0), "batch"),
                      (dict(propagate=lambda s, g: s[:, :2]), "propagate")]:
        with pytest.raises(ValueError, match=name):
            kld_resample(**(ok | bad))


# --------------------------------------------------------------------------- models

def test_motion_model_without_noise_applies_the_increment_in_the_particle_frame():
    rng = np.random.default_rng(0)
    poses = np.array([[1.0, 2.0, np.pi / 2], [0.0, 0.0, 0.0]])
    # odometry: from the origin facing +x, turn 90° left after moving 1 m
    out = sample_motion_model_odometry(poses, [0, 0, 0], [1, 0, np.pi / 2], [0, 0, 0, 0], rng)
    assert np.allclose(out, [[1.0, 3.0, np.pi], [1.0, 0.0, np.pi / 2]])


def test_motion_model_noise_scales_as_documented():
    rng = np.random.default_rng(0)
    a = (0.0, 0.0, 0.04, 0.0)  # only α3: σ_trans = 0.2 · δ_trans
    out = sample_motion_model_odometry(np.zeros((20000, 3)), [0, 0, 0], [2.0, 0, 0], a, rng)
    assert np.std(out[:, 0]) == pytest.approx(0.4, rel=0.03)
    assert np.allclose(out[:, 1:], 0.0)
    a = (0.01, 0.0, 0.0, 0.0)  # only α1: σ_rot1 = σ_rot2 = 0.1 · |δ_rot| for a pure turn
    out = sample_motion_model_odometry(np.zeros((20000, 3)), [0, 0, 0], [0, 0, 1.0], a, rng)
    assert np.std(out[:, 2]) == pytest.approx(0.1, rel=0.03)
    with pytest.raises(ValueError, match="alpha"):
        sample_motion_model_odometry(np.zeros((2, 3)), [0, 0, 0], [1, 0, 0], [-0.1, 0, 0, 0], rng)
    with pytest.raises(ValueError, match="poses"):
        sample_motion_model_odometry(np.zeros((2, 2)), [0, 0, 0], [1, 0, 0], [0, 0, 0, 0], rng)
    with pytest.raises(ValueError, match="odom_now"):
        sample_motion_model_odometry(np.zeros((2, 3)), [0, 0, 0], [1, 0], [0, 0, 0, 0], rng)


def test_likelihood_field_distances():
    walls = load_restaurant().walls
    f = LikelihoodField(walls, resolution=0.05, wall_radius=0.025)
    rng = np.random.default_rng(0)
    pts = rng.uniform([0, 0], [8.4, 7.0], (500, 2))
    a, b = walls[:, 0], walls[:, 1]
    t = np.clip(np.einsum("psk,sk->ps", pts[:, None] - a, b - a) / np.sum((b - a) ** 2, axis=1), 0, 1)
    exact = np.min(np.linalg.norm(pts[:, None] - (a + t[..., None] * (b - a)), axis=-1), axis=1) - 0.025
    exact = np.clip(exact, 0, 2.0)
    assert np.max(np.abs(f.distance(pts) - exact)) < 0.05 * math.sqrt(0.5) + 1e-9  # half a cell diagonal
    assert f.distance([[50.0, 50.0]])[0] == 2.0  # off the grid: max distance
    with pytest.raises(ValueError, match="points"):
        f.distance([1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="resolution"):
        LikelihoodField(walls, resolution=0)


def test_lds_scan_sees_the_walls():
    space = load_restaurant().build_space()
    rng = np.random.default_rng(0)
    r, a = lds_scan(space, [4.2, 1.75, 0.0], rng)
    assert r.shape == a.shape == (360,)
    assert r[0] == pytest.approx(0.7 - 0.025, abs=0.1)  # east: the kitchen wall at x = 4.9
    assert r[90] == pytest.approx(1.75 - 0.025, abs=0.15)  # north: the dining wall at y = 3.5
    assert r[270] == pytest.approx(1.75 - 0.025, abs=0.15)  # south wall
    assert r[180] == 3.5  # west: nothing within 3.5 m (the west wall is 4.2 m away)
    r2, _ = lds_scan(space, [4.2, 1.75, np.pi / 2], rng)
    assert r2[270] == pytest.approx(0.7 - 0.025, abs=0.1)  # turned left: the kitchen wall is now at −90°
    with pytest.raises(ValueError, match="pose"):
        lds_scan(space, [6.0, 2.5], rng)
    with pytest.raises(ValueError, match="beams"):
        lds_scan(space, [6.0, 2.5, 0.0], rng, beams=0)


def test_measurement_model_prefers_the_true_pose_and_uses_misses():
    world = load_restaurant()
    space = world.build_space()
    rng = np.random.default_rng(0)
    truth = np.array([4.2, 4.34, np.pi])  # dining room, table 2 ahead-right, facing west
    lookalike = truth + [2.45, 0.0, 0.0]  # the same view of table 3, one table spacing east
    r, a = lds_scan(space, truth, rng)
    with_misses = KLDSamplingMCL(KLDParams(max_particles=100), rng=rng, restaurant=world)
    hits_only = KLDSamplingMCL(KLDParams(max_particles=100, max_free_beams=0), rng=rng, restaurant=world)
    poses = np.array([truth, truth + [0.3, 0, 0], truth + [0, 0.3, 0], truth + [0, 0, 0.2], lookalike])
    ll = with_misses.log_likelihood(poses, r, a)
    assert np.all(ll[0] > ll[1:])
    ll0 = hits_only.log_likelihood(poses, r, a)
    assert ll0[0] - ll0[4] < 5.0  # from the hits alone the two places are nearly alike
    assert ll[0] - ll[4] > 20.0  # the beams that saw nothing tell them apart


# --------------------------------------------------------------------------- the filter

def test_params_validation():
    for bad, name in [(dict(epsilon=0), "epsilon"), (dict(delta=1.0), "delta"),
                      (dict(min_particles=0), "min_particles"), (dict(max_particles=2.5), "max_particles"),
                      (dict(min_particles=10, max_particles=5), "max_particles"),
                      (dict(max_free_beams=-1), "max_free_beams"), (dict(max_free_beams=1.5), "max_free_beams"),
                      (dict(bin_size=(0.25, 0.25)), "bin_size"), (dict(bin_size=(0.25, -1, 0.1)), "bin_size"),
                      (dict(alpha=(0.1, 0.1, 0.1, -0.1)), "alpha"), (dict(sigma_hit=0), "sigma_hit"),
                      (dict(z_hit=0.5, z_rand=0.3), "z_hit"), (dict(z_hit=1.0, z_rand=0.0), "z_rand"),
                      (dict(max_beams=0), "max_beams"), (dict(max_range=-1), "max_range"),
                      (dict(likelihood_exponent=0), "likelihood_exponent"),
                      (dict(likelihood_exponent=1.5), "likelihood_exponent"), (dict(z_miss=0), "z_miss")]:
        with pytest.raises(ValueError, match=name):
            KLDParams(**bad)


def test_filter_bad_arguments():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="rng"):
        KLDSamplingMCL(rng=None)
    with pytest.raises(ValueError, match="params"):
        KLDSamplingMCL({"epsilon": 0.1}, rng=rng)
    mcl = KLDSamplingMCL(KLDParams(max_particles=200), rng=rng)
    with pytest.raises(ValueError, match="odom_now"):
        mcl.update([0, 0, 0], [1, 0], np.ones(4), np.zeros(4))
    with pytest.raises(ValueError, match="angles"):
        mcl.update([0, 0, 0], [1, 0, 0], np.ones(4), np.zeros(3))
    with pytest.raises(ValueError, match="ranges"):
        mcl.update([0, 0, 0], [1, 0, 0], [np.nan, 1, 1], np.zeros(3))
    with pytest.raises(ValueError, match="std"):
        mcl.initialize_pose([1, 1, 0], [0.1, -0.1, 0.1])


def test_global_start_is_uniform_over_the_free_floor():
    mcl = KLDSamplingMCL(rng=np.random.default_rng(0))
    p = mcl.particles
    assert p.shape == (5000, 3) and np.allclose(mcl.weights, 1 / 5000)
    assert np.all(mcl.on_floor(p[:, :2]))
    assert np.all((p[:, :2] > 0) & (p[:, :2] < [8.4, 7.0]))
    # uniform: each half of the floor (dining room, the rest) gets its share, headings are flat
    assert np.mean(p[:, 1] > 3.5) == pytest.approx(0.5, abs=0.03)
    assert np.histogram(p[:, 2], bins=4, range=(-np.pi, np.pi))[0].min() > 1100
    assert mcl.occupied_bins() > 4000  # nearly every particle in its own bin


def test_pose_tracking_keeps_few_particles():
    # started at the right pose, the cloud stays small and on the robot
    world = load_restaurant()
    space = world.build_space()
    rng = np.random.default_rng(5)
    mcl = KLDSamplingMCL(rng=rng, restaurant=world)
    pose = np.array([4.2, 2.66, 0.0])           # the lower corridor, by circle point 2
    mcl.initialize_pose(pose, (0.05, 0.05, 0.03))
    for i in range(10):
        new = pose + [0.14, 0.0, 0.0]
        r, a = lds_scan(space, new, rng)
        info = mcl.update(pose, new, r, a)
        pose = new
    assert info.m < 1000
    assert np.hypot(*(mcl.estimate()[:2] - pose[:2])) < 0.1


# --------------------------------------------------------------------------- global localization

@pytest.fixture(scope="module")
def runs():
    return {s: run_global_localization(seed=s) for s in (0, 1, 2)}


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_global_localization_converges(runs, seed):
    r = runs[seed]
    m_max = r.params.max_particles
    assert isinstance(r, GlobalLocalizationRun)
    assert r.n_particles[0] == m_max and r.n_particles[1] >= 0.95 * m_max  # the cloud covers the map
    assert r.n_particles[-1] < 0.3 * m_max  # and shrinks once it has converged
    assert np.median(r.n_particles[-40:]) < 0.2 * m_max
    assert r.error[0] > 1.0  # it did start lost
    assert r.error[-1] < 0.2
    assert np.all(r.error[-30:] < 0.3) and r.heading_error[-1] < math.radians(10)
    # every step stopped where Table I says: M = clip(⌈M_x(k)⌉, M_min, M_max)
    want = [min(max(math.ceil(kld_sample_size(int(k), r.params.epsilon, r.params.delta)), r.params.min_particles),
                m_max) for k in r.n_bins[1:]]
    assert np.array_equal(r.n_particles[1:], want)


def test_global_localization_record_shapes(runs):
    r = runs[0]
    t = len(r.time)
    assert r.truth.shape == r.estimate.shape == (t, 3)
    for arr in (r.n_particles, r.n_bins, r.m_x, r.error, r.heading_error):
        assert arr.shape == (t,)
    assert np.allclose(r.error, np.hypot(*(r.estimate[:, :2] - r.truth[:, :2]).T))
    assert np.all(r.n_particles >= r.params.min_particles) and np.all(r.n_particles <= r.params.max_particles)
    # the robot drove the loop: it went through both doorways into the dining room and back
    assert r.truth[:, 1].max() > 4.2 and r.truth[:, 1].min() < 2.1
    assert np.hypot(*(r.truth[1:, :2] - LOOP[0]).T)[40:].min() < 0.3  # and came back to the start


def test_global_localization_is_seeded():
    a = run_global_localization(seed=3, steps=5)
    b = run_global_localization(seed=3, steps=5)
    assert np.array_equal(a.estimate, b.estimate) and np.array_equal(a.n_particles, b.n_particles)


@pytest.mark.parametrize("kwargs, name", [
    (dict(seed=-1), "seed"), (dict(seed=1.5), "seed"), (dict(seed=True), "seed"), (dict(steps=0), "steps"),
    (dict(params="fast"), "params"), (dict(dt=0), "dt"), (dict(speed=-0.2), "speed"),
    (dict(path=[[1.0, 1.0]]), "path"), (dict(path=[1.0, 2.0]), "path"), (dict(true_alpha=[0.1, 0.1]), "true_alpha"),
])
def test_global_localization_bad_arguments(kwargs, name):
    with pytest.raises(ValueError, match=name):
        run_global_localization(**kwargs)
