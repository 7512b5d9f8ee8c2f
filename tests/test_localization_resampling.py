"""Resampling (paper 2, section 3.3): API, offspring-count properties, variance against theory."""

import numpy as np
import pytest

import course_pkg.localization as loc
from course_pkg.localization import resampling as R

NAMES = ["multinomial_resample", "stratified_resample", "systematic_resample", "residual_resample", "rsr_resample"]


@pytest.mark.parametrize("name", NAMES)
def test_api_shape_dtype_range(name):
    f = getattr(loc, name)                       # importable from course_pkg.localization
    rng = np.random.default_rng(0)
    for n in (1, 2, 7, 100):
        w = rng.random(n)
        idx = f(w, rng)
        assert isinstance(idx, np.ndarray) and idx.shape == (n,) and idx.dtype.kind == "i"
        assert idx.min() >= 0 and idx.max() < n


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("bad", [np.zeros(5), np.array([0.2, -0.1, 0.9]), np.array([0.5, np.nan]),
                                 np.zeros(0), np.ones((2, 2)), np.array([1.0, np.inf])])
def test_bad_weights_raise_naming_weights(name, bad):
    with pytest.raises(ValueError, match="weights"):
        getattr(loc, name)(bad, np.random.default_rng(0))


@pytest.mark.parametrize("name", NAMES)
def test_rng_must_be_generator(name):
    with pytest.raises(ValueError, match="rng"):
        getattr(loc, name)(np.ones(3), 42)


@pytest.mark.parametrize("name", NAMES)
def test_dominant_and_uniform(name):
    f = getattr(loc, name)
    rng = np.random.default_rng(1)
    assert np.all(f(np.array([0.0, 0.0, 1.0, 0.0]), rng) == 2)
    if name != "multinomial_resample":          # the low-variance schemes keep every particle once
        counts = R.offspring_counts(f(np.full(50, 0.02), rng), 50)
        assert np.all(counts == 1)


def _counts(name, w, rng):
    return R.offspring_counts(getattr(loc, name)(w, rng), len(w))


def test_offspring_count_bounds():
    rng = np.random.default_rng(2)
    for _ in range(200):
        n = int(rng.integers(2, 80))
        w = rng.random(n) ** 3
        w /= w.sum()
        nw = n * w
        for name in ("systematic_resample", "rsr_resample"):
            c = _counts(name, w, rng)
            assert np.all(c >= np.floor(nw) - 1e-9) and np.all(c <= np.ceil(nw) + 1e-9), name
        c = _counts("residual_resample", w, rng)
        assert np.all(c >= np.floor(nw)) and c.sum() == n
        c = _counts("stratified_resample", w, rng)
        assert np.all(np.abs(c - nw) < 2) and c.sum() == n
        assert _counts("multinomial_resample", w, rng).sum() == n


def test_rsr_loop_equals_closed_form_equals_systematic():
    rng = np.random.default_rng(3)
    for _ in range(300):
        n = int(rng.integers(1, 60))
        w = rng.random(n) ** 2 + (rng.random(n) < 0.2) * 5
        u = float(rng.random())
        loop = R.rsr_counts(w, u)
        assert np.array_equal(loop, R.rsr_counts_vectorised(w, u))
        assert np.array_equal(loop, R.systematic_counts(w, u))
    # with the same generator state, RSR and systematic choose the same parents
    w = rng.random(500)
    a = np.sort(loc.rsr_resample(w, np.random.default_rng(9)))
    b = np.sort(loc.systematic_resample(w, np.random.default_rng(9)))
    assert np.array_equal(a, b)


def test_fast_counting_forms_equal_the_searching_forms():
    """The O(N) counting forms of stratified and systematic give the searched forms' counts."""
    rng = np.random.default_rng(7)
    for _ in range(300):
        n = int(rng.integers(1, 80))
        w = rng.random(n) ** 3 + (rng.random(n) < 0.1) * 3
        u = rng.random(n)
        assert np.array_equal(R.stratified_counts_fast(w, u), R.offspring_counts(R.stratified_indices(w, u), n))
        assert np.array_equal(R.systematic_counts_fast(w, u[0]), R.systematic_counts(w, u[0]))
    for w in (np.array([0.0, 0.0, 1.0, 0.0]), np.full(8, 0.125), np.array([1.0])):
        u = np.full(len(w), 0.5)
        assert np.array_equal(R.stratified_counts_fast(w, u), R.offspring_counts(R.stratified_indices(w, u), len(w)))
        assert np.array_equal(R.systematic_counts_fast(w, 0.5), R.systematic_counts(w, 0.5))


def test_residual_counts_exercise_reference_matches_definition():
    w = np.array([0.05, 0.45, 0.3, 0.2])                          # N w = [0.2, 1.8, 1.2, 0.8]
    c = R.residual_counts(w, np.array([0.1, 0.99, 0.5, 0.5]))
    # floors [0, 1, 1, 0], R = 2; residuals [0.2, 0.8, 0.2, 0.8]/2 -> cum [0.1, 0.5, 0.6, 1.0]
    # u = 0.1 falls at C_1 = 0.1 -> parent 1 (C_{i-1} <= u < C_i); u = 0.99 -> parent 3
    assert c.tolist() == [0, 2, 1, 1]


WEIGHTS = np.array([0.02, 0.13, 0.31, 0.07, 0.005, 0.195, 0.09, 0.18])


@pytest.mark.parametrize("method", R.METHODS)
def test_offspring_mean_and_variance_match_theory(method):
    """Seeded Monte Carlo: E n_i = N w_i (unbiased) and Var n_i = theory, to a few standard errors."""
    rng = np.random.default_rng(4)
    f = R.RESAMPLERS[method]
    n, T = len(WEIGHTS), 6000
    counts = np.array([R.offspring_counts(f(WEIGHTS, rng), n) for _ in range(T)])
    var_th = R.offspring_variance_theory(WEIGHTS, method)
    mean_se = np.sqrt(var_th / T) + 1e-12
    assert np.all(np.abs(counts.mean(axis=0) - n * WEIGHTS) <= 4 * mean_se + 1e-9)
    var_emp = counts.var(axis=0, ddof=1)
    # standard error of a sample variance: sqrt((m4 - var^2) / T), from the empirical fourth moment
    m4 = np.mean((counts - counts.mean(axis=0)) ** 4, axis=0)
    var_se = np.sqrt(np.maximum(m4 - var_emp ** 2, 0) / T) + 1e-3
    assert np.all(np.abs(var_emp - var_th) <= 4 * var_se), (var_emp, var_th)
    assert abs(var_emp.sum() - var_th.sum()) <= 0.1 * var_th.sum()


def test_theory_ordering_of_variances():
    """Systematic has the smallest possible variance for integer counts; multinomial the largest."""
    rng = np.random.default_rng(5)
    for _ in range(50):
        w = rng.random(30) ** 2
        v = {m: R.offspring_variance_theory(w, m) for m in R.METHODS}
        assert np.all(v["systematic"] <= v["stratified"] + 1e-12)
        assert np.all(v["stratified"] <= v["multinomial"] + 1e-12)
        assert np.all(v["residual"] <= v["multinomial"] + 1e-12)
        assert np.array_equal(v["systematic"], v["rsr"])


def test_variance_theory_detects_a_wrong_scheme():
    """The variance test can fail: multinomial counts do not have systematic's variance."""
    rng = np.random.default_rng(6)
    counts = np.array([R.offspring_counts(loc.multinomial_resample(WEIGHTS, rng), 8) for _ in range(2000)])
    assert counts.var(axis=0).sum() > 3 * R.offspring_variance_theory(WEIGHTS, "systematic").sum()


def test_filterpy_residual_defect_is_what_course_md_says():
    """filterpy's residual uses w - floor(N w): with N w_i > 1 the 'residual' goes negative."""
    fp = pytest.importorskip("filterpy.monte_carlo")
    w = np.array([0.6, 0.3, 0.1])                                  # N w = [1.8, 0.9, 0.3]
    np.random.seed(0)
    counts = np.array([np.bincount(fp.residual_resample(w.copy()), minlength=3) for _ in range(3000)])
    ours = np.array([R.offspring_counts(loc.residual_resample(w, np.random.default_rng(i)), 3) for i in range(3000)])
    assert np.allclose(ours.mean(axis=0), 3 * w, atol=0.05)        # ours is unbiased
    assert not np.allclose(counts.mean(axis=0), 3 * w, atol=0.05)  # filterpy's is not


def test_guide_table_inversion_equals_binary_search():
    """Guide-table inversion returns searchsorted's parent for every point, crowded buckets included."""
    rng = np.random.default_rng(11)
    for trial in range(300):
        n = int(rng.integers(1, 200))
        w = rng.random(n) ** 4 * (rng.random(n) < 0.7)          # zero-width intervals too
        if trial % 3 == 0:
            w[int(rng.integers(n))] += 50.0 * n                  # one huge interval: crowded buckets
        if not w.sum() > 0:
            continue
        c = np.cumsum(w)
        v = rng.random(int(rng.integers(1, 300))) * c[-1]
        v[0] = np.nextafter(c[-1], 0)                           # the top of the range
        assert np.array_equal(R.guide_table_inversion(c, v), np.searchsorted(c, v, side="right"))


def test_guide_table_inversion_bad_input():
    with pytest.raises(ValueError, match="c must"):
        R.guide_table_inversion([1.0, 0.5], [0.1])
    with pytest.raises(ValueError, match="c must"):
        R.guide_table_inversion([0.0, 0.0], [0.0])
    with pytest.raises(ValueError, match="v must"):
        R.guide_table_inversion([1.0, 2.0], [2.0])


@pytest.mark.parametrize("block", [1, 3, 5])
def test_residual_in_small_blocks_matches_theory(monkeypatch, block):
    """The blocked two-stage draw (blocks, then particles within a block) has residual
    resampling's mean and variance whatever the block size."""
    monkeypatch.setattr(R, "BLOCK", block)
    rng = np.random.default_rng(12)
    n, T = len(WEIGHTS), 6000
    counts = np.array([R.offspring_counts(loc.residual_resample(WEIGHTS, rng), n) for _ in range(T)])
    var_th = R.offspring_variance_theory(WEIGHTS, "residual")
    assert np.all(counts >= np.floor(n * WEIGHTS)) and np.all(counts.sum(axis=1) == n)
    assert np.all(np.abs(counts.mean(axis=0) - n * WEIGHTS) <= 4 * np.sqrt(var_th / T) + 1e-9)
    var_emp = counts.var(axis=0, ddof=1)
    m4 = np.mean((counts - counts.mean(axis=0)) ** 4, axis=0)
    var_se = np.sqrt(np.maximum(m4 - var_emp ** 2, 0) / T) + 1e-3
    assert np.all(np.abs(var_emp - var_th) <= 4 * var_se), (var_emp, var_th)


def test_residual_many_blocks_unbiased():
    """N = 3 blocks + a tail: every particle's mean offspring count is N w_i (z-scores of 400 runs)."""
    rng = np.random.default_rng(13)
    n = 3 * R.BLOCK + 1234
    w = rng.random(n) ** 2
    w /= w.sum()
    T = 400
    mean = np.mean([R.offspring_counts(loc.residual_resample(w, rng), n) for _ in range(T)], axis=0)
    var_th = R.offspring_variance_theory(w, "residual")
    z = (mean - n * w) / np.sqrt(var_th / T + 1e-300)
    assert abs(np.mean(z ** 2) - 1) < 0.05                       # chi-square per degree of freedom
    common = var_th > 0.1                                        # z is near-normal where draws are common
    assert np.all(np.abs(z[common]) < 5.5)
    # stage one: each block's share of the left-over draws
    blocks = np.arange(n) // R.BLOCK
    share = np.bincount(blocks, mean - np.floor(n * w))
    left = n - np.floor(n * w).sum()
    q = np.bincount(blocks, n * w - np.floor(n * w)) / left
    assert np.all(np.abs(share - left * q) <= 4 * np.sqrt(left * q * (1 - q) / T))


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("w", [[1e-320, 3e-320], [1e308, 1e308, 1e307], [0.0, 5e-324]])
def test_extreme_but_valid_weights(name, w):
    """Subnormal weights and weights whose sum overflows are rescaled, not turned into NaN."""
    w = np.array(w)
    idx = getattr(loc, name)(w, np.random.default_rng(0))
    assert idx.shape == (len(w),) and idx.min() >= 0 and idx.max() < len(w)
    assert np.all(w[idx] > 0)


@pytest.mark.parametrize("block", [1, 3, 7, 8192])
def test_blocked_resamplers_equal_the_searching_forms(monkeypatch, block):
    """Block by block or in one piece, the counting resamplers choose the parents that searching
    every point in the cumulative sums chooses, with the same random numbers."""
    monkeypatch.setattr(R, "BLOCK", block)
    rng = np.random.default_rng(14)
    for _ in range(150):
        n = int(rng.integers(1, 80))
        w = rng.random(n) ** 3 + (rng.random(n) < 0.1) * 3
        seed = int(rng.integers(1 << 30))
        u = np.random.default_rng(seed).random(n)
        assert np.array_equal(loc.stratified_resample(w, np.random.default_rng(seed)), R.stratified_indices(w, u))
        assert np.array_equal(loc.systematic_resample(w, np.random.default_rng(seed)), R.systematic_indices(w, u[0]))
        assert np.array_equal(loc.rsr_resample(w, np.random.default_rng(seed)), R.systematic_indices(w, u[0]))
        assert np.array_equal(R.stratified_counts_fast(w, u), R.offspring_counts(R.stratified_indices(w, u), n))
        counts = rng.integers(0, 3, n)
        assert np.array_equal(R.counts_to_indices(counts), np.repeat(np.arange(n), counts))
