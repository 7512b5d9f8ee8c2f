"""Paper 3, section III.A: memberships, Table II, zero-order Sugeno inference, and simpful as a check."""

import contextlib
import io

import numpy as np
import pytest

from course_pkg.fuzzy.sugeno import (TABLE_II, TERMS, SugenoController, control_surface, rule_index_table,
                                     simpful_system, triangle_memberships)


def test_memberships_are_a_partition_with_shoulders():
    c = np.array([-1.0, -0.5, 0.0, 0.5, 1.0])
    x = np.linspace(-2, 2, 81)
    mu = triangle_memberships(x, c)
    assert mu.shape == (81, 5)
    assert np.allclose(mu.sum(axis=1), 1.0)
    assert np.all(mu[x <= -1, 0] == 1.0) and np.all(mu[x >= 1, 4] == 1.0)
    assert np.allclose(triangle_memberships(0.25, c), [0, 0, 0.5, 0.5, 0])
    for k, ck in enumerate(c):
        assert triangle_memberships(ck, c)[k] == 1.0


@pytest.mark.parametrize("bad", [[0.0], [0.0, 0.0, 1.0], [1.0, 0.0]])
def test_memberships_reject_bad_centres(bad):
    with pytest.raises(ValueError, match="centres"):
        triangle_memberships(0.0, bad)


def test_table_ii_at_set_centres():
    """At the centre of (E_i, D_j) only rule (i, j) fires: the output is that rule's singleton."""
    ctl = SugenoController()
    ce, cd = ctl.centres
    idx = rule_index_table()
    for j in range(5):
        for i in range(5):
            assert ctl(ce[i], cd[j]) == pytest.approx(ctl.outputs[idx[j, i]])
    assert TABLE_II[0][0] == "PB" and TABLE_II[4][4] == "NB" and TABLE_II[2][2] == "ZE"   # rules 1, 25, centre


def test_odd_symmetry_saturation_and_shapes():
    ctl = SugenoController()
    rng = np.random.default_rng(0)
    e, de = rng.uniform(-0.2, 0.2, 50), rng.uniform(-0.5, 0.5, 50)
    assert np.allclose(ctl(-e, -de), -ctl(e, de))             # Table II is antisymmetric about ZE
    assert ctl(-5.0, -5.0) == 12.0 and ctl(5.0, 5.0) == -12.0  # beyond the ranges: NB and PB
    assert ctl(np.zeros((3, 4)), 0.0).shape == (3, 4)
    assert isinstance(ctl(0.01, 0.0), float)
    E, DE, V = control_surface(ctl, n=11)
    assert V.shape == (11, 11) and np.all(np.diff(V, axis=1) <= 1e-12)    # V falls as e grows


def test_product_is_bilinear_interpolation_and_min_differs():
    prod, mini = SugenoController(t_norm="product"), SugenoController(t_norm="min")
    ce, cd = prod.centres
    e, de = 0.3 * ce[3] + 0.7 * ce[2], 0.6 * cd[1] + 0.4 * cd[2]    # between ZE/PS and NS/ZE
    z = np.asarray(prod.outputs)[rule_index_table()]
    expect = (0.7 * 0.6 * z[1, 2] + 0.3 * 0.6 * z[1, 3] + 0.7 * 0.4 * z[2, 2] + 0.3 * 0.4 * z[2, 3])
    assert prod(e, de) == pytest.approx(expect)
    assert abs(mini(e, de) - expect) > 0.05


@pytest.mark.parametrize("t_norm", ["product", "min"])
def test_matches_simpful(t_norm):
    """Our vectorised inference and simpful's (the same 25 rules, sets and singletons) agree."""
    ctl = SugenoController(t_norm=t_norm)
    with contextlib.redirect_stdout(io.StringIO()):
        fs = simpful_system(ctl)
        rng = np.random.default_rng(1)
        e, de = rng.uniform(-1.3, 1.3, 200) * ctl.e_range, rng.uniform(-1.3, 1.3, 200) * ctl.de_range
        theirs = []
        for a, b in zip(e, de):
            fs.set_variable("e", a)
            fs.set_variable("de", b)
            theirs.append(fs.Sugeno_inference(["V"])["V"])
    assert np.max(np.abs(ctl(e, de) - np.array(theirs))) < 1e-9


@pytest.mark.parametrize("kwargs,name", [(dict(e_range=0.0), "e_range"), (dict(de_range=-1.0), "de_range"),
                                         (dict(outputs=(1, 0, 0, 0, 0)), "outputs"), (dict(outputs=(0, 1)), "outputs"),
                                         (dict(t_norm="max"), "t_norm"), (dict(table=(("PB",) * 5,) * 4), "table"),
                                         (dict(table=(("XX",) * 5,) * 5), "table")])
def test_bad_parameters(kwargs, name):
    with pytest.raises(ValueError, match=name):
        SugenoController(**kwargs)


def test_nan_input_raises():
    with pytest.raises(ValueError, match="e and de"):
        SugenoController()(np.nan, 0.0)
    assert TERMS == ("NB", "NS", "ZE", "PS", "PB")


def test_memberships_reject_nan_x():
    with pytest.raises(ValueError, match="x"):
        triangle_memberships(np.nan, [-1.0, 0.0, 1.0])


@pytest.mark.parametrize("t_norm", ["product", "min"])
def test_scalar_path_equals_batch_and_simpful(t_norm):
    """The scalar fast path (plain floats, only the 2 × 2 rules that fire) is the same inference
    as the vectorised batch path and as simpful's, inside, between and beyond the set centres."""
    ctl = SugenoController(e_range=0.2, de_range=0.4, t_norm=t_norm)
    rng = np.random.default_rng(2)
    ce, cd = ctl.centres
    pts = [(float(a), float(b)) for a, b in zip(rng.uniform(-1.3, 1.3, 150) * ctl.e_range,
                                                rng.uniform(-1.3, 1.3, 150) * ctl.de_range)]
    pts += [(float(a), float(b)) for a in ce for b in cd]            # exactly on the centres
    pts += [(-9.0, 9.0), (9.0, -9.0), (0.0, 0.0)]                     # far beyond the shoulders
    e, de = (np.array(x) for x in zip(*pts))
    scalar = np.array([ctl.scalar(a, b) for a, b in pts])
    assert all(isinstance(ctl(a, b), float) for a, b in pts[:5])
    assert np.allclose([ctl(a, b) for a, b in pts], scalar, rtol=0, atol=0)   # __call__ takes the fast path
    assert np.max(np.abs(scalar - ctl.batch(e, de))) < 1e-12
    with contextlib.redirect_stdout(io.StringIO()):
        fs = simpful_system(ctl)
        theirs = []
        for a, b in pts:
            fs.set_variable("e", a)
            fs.set_variable("de", b)
            theirs.append(fs.Sugeno_inference(["V"])["V"])
    assert np.max(np.abs(scalar - np.array(theirs))) < 1e-9


def test_scalar_path_rejects_nan():
    with pytest.raises(ValueError, match="e and de"):
        SugenoController().scalar(0.0, float("nan"))
