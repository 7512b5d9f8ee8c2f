"""§II-B of paper 1: the regressor (errata fixed), least squares, identification from a DART run."""

import numpy as np
import pytest

from course_pkg.impedance import dynamics as D
from course_pkg.impedance import identification as I
from course_pkg.impedance import scenarios as S
from course_pkg.impedance import sensing


def test_regressor_times_phi_is_inverse_dynamics():
    """Errata: Λ2 = [θ̈1+θ̈2, θ̈1+θ̈2]ᵀ and Λ6 = [sgn θ̇1, 0]ᵀ make Λφ = Mθ̈ + Hθ̇ + G + B."""
    rng = np.random.default_rng(7)
    t, w, a = rng.uniform(-3, 3, (50, 2)), rng.uniform(-3, 3, (50, 2)), rng.uniform(-9, 9, (50, 2))
    L = I.regressor(t, w, a)
    for k in range(50):
        np.testing.assert_allclose(L[k] @ D.PHI_PAPER, D.inverse_dynamics(t[k], w[k], a[k]), atol=1e-12)


def test_printed_regressor_entries_are_wrong():
    t, w, a = np.array([0.3, 0.8]), np.array([-0.7, 0.4]), np.array([1.0, 2.0])
    L = I.regressor(t, w, a)
    printed = L.copy()
    printed[1, 1] = a[0] + a[0]           # "θ̈1 + θ̈1"
    printed[0, 5] = np.sin(w[0])          # "sin(θ̇1)"
    truth = D.inverse_dynamics(t, w, a)
    assert np.all(np.abs(printed @ D.PHI_PAPER - truth) > 0.1)


def test_least_squares_recovers_phi_from_exact_data_and_rejects_rank_deficiency():
    rng = np.random.default_rng(2)
    t, w, a = rng.uniform(-2, 2, (40, 2)), rng.uniform(-2, 2, (40, 2)), rng.uniform(-5, 5, (40, 2))
    A, b = I.stack(t, w, a, np.array([D.inverse_dynamics(*s) for s in zip(t, w, a)]))
    np.testing.assert_allclose(I.least_squares(A, b), D.PHI_PAPER, rtol=1e-9)
    A[:, 6] = 0
    with pytest.raises(ValueError, match="rank"):
        I.least_squares(A, b)


def test_identification_from_dart_run_with_quantised_encoders():
    log = S.identification_run(6.0)
    assert np.all(np.abs(log.theta_m - log.theta) <= sensing.RESOLUTION + 1e-12)
    phi = S.identify_from_run(log)
    assert np.max(np.abs(phi / D.PHI_PAPER - 1)) < 0.02
    # without the low-velocity exclusion the Coulomb terms come out visibly biased
    phi_all = I.identify(log.theta_m, log.tau_m, 1e-3, v_min=0.0)
    assert np.max(np.abs(phi_all / D.PHI_PAPER - 1)) > 2 * np.max(np.abs(phi / D.PHI_PAPER - 1))


def test_excitation_reference_derivatives():
    t = np.linspace(0, 3, 3001)
    r, dr, ddr = I.excitation_reference(t)
    np.testing.assert_allclose(np.gradient(r, t, axis=0)[5:-5], dr[5:-5], atol=1e-4)
    np.testing.assert_allclose(np.gradient(dr, t, axis=0)[5:-5], ddr[5:-5], atol=1e-3)
    assert r.min() >= 0 and r.max() <= np.pi / 2 + 1e-12


def test_encoder_resolution():
    assert sensing.RESOLUTION[0] == pytest.approx(2 * np.pi / 500000)
    assert sensing.RESOLUTION[1] == pytest.approx(2 * np.pi / (4096 * 113))
    q = sensing.quantize(np.array([[0.1, 0.2]]))
    assert np.all(q <= [[0.1, 0.2]]) and np.all(np.array([[0.1, 0.2]]) - q < sensing.RESOLUTION)


@pytest.mark.parametrize("call", [
    lambda: I.regressor(np.zeros(2), np.zeros(3), np.zeros(2)),
    lambda: I.regressor(np.zeros((4, 2)), np.zeros((3, 2)), np.zeros((4, 2))),
    lambda: I.least_squares(np.ones((10, 8)), np.ones(10)),
    lambda: I.smooth_derivatives(np.zeros((100, 2)), 1e-3, cutoff_hz=600),
    lambda: I.identify(np.zeros((100, 2)), np.zeros((100, 2)), 1e-3),
    lambda: sensing.quantize([0.1, 0.2], resolution=[0.0, 1e-3]),
    lambda: sensing.differentiate(np.zeros((1, 2)), 1e-3),
])
def test_bad_input_raises_value_error(call):
    with pytest.raises(ValueError):
        call()
