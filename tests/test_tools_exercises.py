"""The tools chapter's new exercises: each reference against an independent computation (the
closed form of Chipmunk's integrator, hand-derived second-order values and python-control's own
step response, meshcat's and scipy's rotations and DART's pose of the hand, the shift the images
were made with, DART's gravity forces), the simulator exercise's bounds against the reference and
wrong controllers, and the chapter's case-label convention."""

import time

import numpy as np
import pytest

from course_pkg.checker import get_exercise, run_checks
from course_pkg.tools import GRAVITY, L1, L2, M1, M2, two_link_forward_kinematics
from course_pkg.tools import exercises as tools
from course_pkg.tools.bodies import pymunk_constant_force_motion
from course_pkg.tools.features import orb_ratio_shift, shifted_scene_pair
from course_pkg.tools.frames import chain_transform
from course_pkg.tools.joint_control import (HAND_MASS, pd_gravity_torque, run_pd_reach,
                                            two_link_gravity_torque)
from course_pkg.tools.modes import mass_spring_damper_characteristics

NEW = ["tools.pymunk_step", "tools.transfer_function", "tools.homogeneous_transform", "tools.orb_match",
       "tools.pd_torque"]


# --- the label convention, and every reference passes its own check ---------------------------

@pytest.mark.parametrize("ex", tools.EXERCISES, ids=lambda e: e.id)
def test_cases_edges_first_then_random_and_bad_inputs_raise(ex):
    labels = [c.label for c in ex.cases(7)]
    assert labels[0].startswith("edge") and labels[-1].startswith("random")
    first_random = next(i for i, lbl in enumerate(labels) if lbl.startswith("random"))
    assert all(lbl.startswith("random") for lbl in labels[first_random:])
    if ex.simulation is None:
        for case in ex.cases(7):
            raised = ex.expected(case).error == "ValueError"
            assert raised == case.label.startswith("bad input"), case.label
    else:
        assert not any(lbl.startswith("bad input") for lbl in labels)
    assert repr([c.args for c in ex.cases(7)]) != repr([c.args for c in ex.cases(8)])


@pytest.mark.parametrize("exercise_id", NEW)
@pytest.mark.parametrize("seed", [123, 20261213])
def test_reference_passes_its_own_check(exercise_id, seed):
    ex = get_exercise(exercise_id)
    assert run_checks(ex, ex.reference, seed=seed).status == "passed"


def test_the_chapter_has_six_exercises_or_more_and_one_simulator():
    assert len(tools.EXERCISES) >= 6 and set(NEW) <= {e.id for e in tools.EXERCISES}
    assert [e.id for e in tools.EXERCISES if e.simulation is not None] == ["tools.pd_torque"]
    assert all(e.id.split(".")[1] == e.function for e in tools.EXERCISES)
    assert all(len(e.hints) == 2 for e in tools.EXERCISES)


# --- pymunk: the closed form of Chipmunk's integrator ----------------------------------------

def _chipmunk_closed_form(mass, x0, v0, force, gravity, dt, n):
    a = np.asarray(gravity) + np.asarray(force) / mass
    return x0 + n * dt * v0 + n * (n - 1) / 2 * a * dt**2, v0 + n * a * dt


def test_pymunk_body_follows_chipmunks_integrator():
    rng = np.random.default_rng(11)
    for _ in range(20):
        mass, x0, v0, f = rng.uniform(0.1, 5), rng.uniform(-5, 5, 2), rng.uniform(-3, 3, 2), rng.uniform(-10, 10, 2)
        g, dt, n = np.array([0.0, -9.81]), float(rng.choice([1 / 60, 0.01])), int(rng.integers(0, 300))
        x, v = pymunk_constant_force_motion(mass, x0, v0, f, g, dt, n)
        x_cf, v_cf = _chipmunk_closed_form(mass, x0, v0, f, g, dt, n)
        np.testing.assert_allclose(v, v_cf, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(x, x_cf, rtol=1e-9, atol=1e-9)


def test_pymunk_free_fall_is_not_the_textbook_forms():
    """1 s of free fall at 100 Hz: ½gt² is 4.905 m, the 'velocity first' semi-implicit form
    n(n+1)/2 g dt² is 4.954 m, Chipmunk's (position first) n(n-1)/2 g dt² is 4.856 m."""
    x, v = pymunk_constant_force_motion(1.0, np.zeros(2), np.zeros(2), np.zeros(2), np.array([0.0, -GRAVITY]), 0.01, 100)
    assert abs(x[1] - (-100 * 99 / 2 * GRAVITY * 1e-4)) < 1e-9
    assert abs(x[1] - (-0.5 * GRAVITY)) > 0.04 and abs(x[1] - (-100 * 101 / 2 * GRAVITY * 1e-4)) > 0.09
    assert abs(v[1] + GRAVITY) < 1e-9


def test_a_force_set_once_is_a_wrong_answer():
    """pymunk clears body.force after a step: setting it once gives the force for one step only."""
    import pymunk

    def force_once(mass, position, velocity, force, gravity, dt, n_steps):
        if mass <= 0 or dt <= 0 or not isinstance(n_steps, int) or n_steps < 0 or np.shape(position) != (2,):
            raise ValueError("bad input")
        space = pymunk.Space()
        space.gravity = tuple(gravity)
        body = pymunk.Body(mass, 1.0)
        body.position, body.velocity = tuple(position), tuple(velocity)
        space.add(body)
        body.force = tuple(force)
        for _ in range(n_steps):
            space.step(dt)
        return np.array(body.position), np.array(body.velocity)

    result = run_checks(get_exercise("tools.pymunk_step"), force_once)
    assert result.status == "failed" and result.points < 1.0, result.message
    assert any("constant force" in f for f in result.failures)


# --- python-control: hand-derived second-order values, and the step response -----------------

@pytest.mark.parametrize("m, c, k", [(1.0, 0.0, 4.0), (1.0, 2.0, 1.0), (1.0, 5.0, 1.0), (2.0, 0.4, 50.0),
                                     (0.3, 1.1, 200.0), (5.0, 30.0, 40.0)])
def test_mass_spring_damper_against_hand_derivation(m, c, k):
    out = dict(zip(["poles", "natural_frequency", "damping_ratio", "dc_gain", "overshoot_percent"],
                   mass_spring_damper_characteristics(m, c, k)))
    wn, zeta = np.sqrt(k / m), c / (2 * np.sqrt(k * m))
    disc = np.sqrt(complex(c * c - 4 * m * k))
    poles = np.sort(np.array([(-c - disc) / (2 * m), (-c + disc) / (2 * m)]))
    np.testing.assert_allclose(out["poles"], poles, atol=1e-7 * wn)
    assert out["natural_frequency"] == pytest.approx(wn, rel=1e-9)
    assert out["damping_ratio"] == pytest.approx(zeta, rel=1e-7, abs=1e-12)
    assert out["dc_gain"] == pytest.approx(1 / k, rel=1e-12)
    expected = 100 * np.exp(-np.pi * zeta / np.sqrt(1 - zeta**2)) if zeta < 1 else 0.0
    assert out["overshoot_percent"] == pytest.approx(expected, rel=1e-7, abs=1e-9)


@pytest.mark.parametrize("m, c, k", [(2.0, 0.4, 50.0), (1.0, 2.0, 4.0), (0.5, 3.0, 20.0), (1.0, 6.0, 4.0)])
def test_overshoot_agrees_with_python_controls_step_response(m, c, k):
    """ct.step_info measures the overshoot on a simulated step response: within 1 percentage point."""
    import control as ct

    G = ct.tf([1.0], [m, c, k])
    t = np.linspace(0, 40 * 2 * np.pi / np.sqrt(k / m), 40001)
    measured = ct.step_info(G, T=t)["Overshoot"]
    assert mass_spring_damper_characteristics(m, c, k)[4] == pytest.approx(measured, abs=1.0)


# --- meshcat / scipy / DART: the chain's pose --------------------------------------------------

def test_chain_transform_is_meshcats_translation_then_rotation():
    import meshcat.transformations as tf

    rng = np.random.default_rng(5)
    for n in range(1, 6):
        axes, angles, trans = rng.normal(size=(n, 3)), rng.uniform(-np.pi, np.pi, n), rng.uniform(-1, 1, (n, 3))
        expected = np.eye(4)
        for u, q, p in zip(axes, angles, trans):
            expected = expected @ tf.translation_matrix(p) @ tf.rotation_matrix(q, u)
        np.testing.assert_allclose(chain_transform(axes, angles, trans), expected, atol=1e-12)


def test_chain_rotation_is_scipys_rotation_vector():
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(6)
    for _ in range(10):
        u, q = rng.normal(size=3), rng.uniform(-np.pi, np.pi)
        T = chain_transform(u[None], np.array([q]), np.zeros((1, 3)))
        np.testing.assert_allclose(T[:3, :3], Rotation.from_rotvec(q * u / np.linalg.norm(u)).as_matrix(), atol=1e-12)
        np.testing.assert_allclose(T[3], [0, 0, 0, 1])


def test_arm_chain_is_darts_pose_of_the_hand():
    from course_pkg.dartsim import load_skeleton

    arm = load_skeleton("two_link_arm.urdf")
    z = np.array([[0.0, 0.0, 1.0]] * 3)
    for theta in np.random.default_rng(7).uniform(-np.pi, np.pi, (10, 2)):
        arm.setPositions(theta)
        T = chain_transform(z, np.array([theta[0], theta[1], 0.0]), np.array([[0, 0, 0], [L1, 0, 0], [L2, 0, 0]]))
        np.testing.assert_allclose(T, arm.getBodyNode("hand").getWorldTransform().matrix(), atol=1e-12)
        np.testing.assert_allclose(T[:2, 3], two_link_forward_kinematics(theta, L1, L2), atol=1e-12)


def test_rotating_before_translating_is_a_wrong_answer():
    import meshcat.transformations as tf

    def rotate_then_translate(axes, angles, translations):
        out = np.eye(4)
        for u, q, p in zip(np.asarray(axes, float), np.asarray(angles, float), np.asarray(translations, float)):
            if np.linalg.norm(u) == 0:
                raise ValueError("zero axis")
            out = out @ tf.rotation_matrix(q, u) @ tf.translation_matrix(p)
        if len(axes) != len(angles) or np.shape(axes)[1] != 3:
            raise ValueError("shapes")
        return out

    result = run_checks(get_exercise("tools.homogeneous_transform"), rotate_then_translate)
    assert result.status == "failed" and result.points < 1.0, result.message
    assert any("order matters" in f for f in result.failures)


# --- OpenCV: the shift the images were made with ---------------------------------------------

def test_orb_shift_recovers_the_known_shift():
    rng = np.random.default_rng(8)
    for _ in range(30):
        shift = rng.integers(-40, 41, 2)
        image, moved = shifted_scene_pair(rng, shift, noise=float(rng.choice([0.0, 5.0, 10.0])))
        found, n_kept = orb_ratio_shift(image, moved)
        assert np.abs(found - shift).max() <= 0.5 and n_kept >= 50


def test_the_ratio_test_is_what_the_count_checks():
    """Without the ratio test the median shift is still right (it is robust), but the count of
    matches is every descriptor's: the check's second item tells the two apart."""
    import cv2

    def no_ratio_test(image, moved_image):
        if np.ndim(image) != 2 or np.asarray(image).dtype != np.uint8 or np.shape(image) != np.shape(moved_image):
            raise ValueError("bad images")
        orb = cv2.ORB_create(nfeatures=500)
        (k1, d1), (k2, d2) = orb.detectAndCompute(image, None), orb.detectAndCompute(moved_image, None)
        if d1 is None or d2 is None:
            raise ValueError("no features")
        matches = cv2.BFMatcher(cv2.NORM_HAMMING).match(d1, d2)
        moves = [np.subtract(k2[m.trainIdx].pt, k1[m.queryIdx].pt) for m in matches]
        return np.median(moves, axis=0), len(matches)

    image, moved = shifted_scene_pair(np.random.default_rng(13), (9, -14), noise=5.0)
    (shift, n_plain), (ref_shift, n_kept) = no_ratio_test(image, moved), orb_ratio_shift(image, moved)
    assert np.abs(shift - ref_shift).max() <= 1.0 and n_plain > n_kept + 20
    result = run_checks(get_exercise("tools.orb_match"), no_ratio_test)
    assert result.status == "failed" and result.points == 0.0, result.message


def test_scene_pair_is_a_pure_shift():
    image, moved = shifted_scene_pair(np.random.default_rng(9), (7, -4))
    # moved[y, x] = image[y - dy, x - dx] with dx = 7, dy = -4
    np.testing.assert_array_equal(moved[:-4, 7:], image[4:, :-7])
    assert not np.array_equal(moved, image)


def test_orb_shift_rejects_bad_images():
    image, moved = shifted_scene_pair(np.random.default_rng(10), (5, 5))
    with pytest.raises(ValueError, match="same shape"):
        orb_ratio_shift(image, moved[:, :-10])
    with pytest.raises(ValueError, match="too few"):
        orb_ratio_shift(np.zeros_like(image), np.zeros_like(image))
    with pytest.raises(ValueError, match="grey-level uint8"):
        orb_ratio_shift(image.astype(float), moved)


# --- the simulator exercise: PD with gravity compensation in DART -----------------------------

def test_gravity_torque_is_darts_gravity_force_of_the_rods():
    from course_pkg.dartsim import load_skeleton, make_world

    arm = load_skeleton("two_link_arm.urdf")
    make_world(arm, gravity=(0.0, -GRAVITY, 0.0))
    hand = arm.getBodyNode("hand")
    hand.setMass(HAND_MASS)
    for theta in np.random.default_rng(12).uniform(-np.pi, np.pi, (10, 2)):
        arm.setPositions(theta)
        np.testing.assert_allclose(two_link_gravity_torque(theta), arm.getGravityForces(), atol=1e-6)
    assert (M1, M2) == (2.0, 1.0)


def _scenario_metrics(step):
    return [run_pd_reach(step, *c.args) for c in get_exercise("tools.pd_torque").cases(20261213)]


def test_reference_meets_every_bound_with_margin():
    for r in _scenario_metrics(pd_gravity_torque):
        assert r["final_error_rad"] <= 0.001 and r["overshoot_rad"] <= 0.02 and r["peak_torque_nm"] <= 160, r


def test_reference_meets_the_bounds_on_the_random_scenarios_of_many_seeds():
    """The grader draws its own seed: the random scenarios of 25 seeds, with margin."""
    ex = get_exercise("tools.pd_torque")
    runs = [run_pd_reach(pd_gravity_torque, *c.args) for seed in range(25) for c in ex.cases(seed)
            if c.label.startswith("random")]
    assert max(r["final_error_rad"] for r in runs) <= 0.001
    assert max(r["overshoot_rad"] for r in runs) <= 0.1
    assert max(r["peak_torque_nm"] for r in runs) <= 160


def test_the_overshoot_bound_catches_a_lightly_damped_law():
    """A quarter of the damping still ends near the target but swings well past it first."""
    def light(theta, theta_dot, target, kp, kd):
        return kp * (target - theta) - kd / 4 * theta_dot + two_link_gravity_torque(theta)

    runs = _scenario_metrics(light)
    assert all(r["overshoot_rad"] > 0.3 for r in runs)


def _pd_without_gravity(theta, theta_dot, target, kp, kd):
    return kp * (target - theta) - kd * theta_dot


def _wrong_sign(theta, theta_dot, target, kp, kd):
    return kp * (theta - target) - kd * theta_dot + two_link_gravity_torque(theta)


def _no_damping(theta, theta_dot, target, kp, kd):
    return kp * (target - theta) + two_link_gravity_torque(theta)


@pytest.mark.parametrize("step", [_pd_without_gravity, _wrong_sign, _no_damping, lambda *a: np.zeros(2)],
                         ids=["no gravity compensation", "wrong sign", "no damping", "zero torque"])
def test_wrong_controllers_fail_the_bounds(step):
    result = run_checks(get_exercise("tools.pd_torque"), step)
    assert result.status == "failed" and result.n_passed == 0, result.message


def test_pd_without_gravity_compensation_sags_by_g_over_kp():
    """The PD law alone stops where Kp e = G(θ): the first scenario's steady error is about
    G1(0) / Kp1 = 11.77 / 60 = 0.2 rad, twenty times the bound."""
    r = _scenario_metrics(_pd_without_gravity)[0]
    assert 0.1 < r["final_error_rad"] < 0.3


def test_check_of_the_simulator_exercise_is_quick():
    t = time.perf_counter()
    result = run_checks(get_exercise("tools.pd_torque"), pd_gravity_torque, watch=False)
    assert result.status == "passed" and time.perf_counter() - t < 8.0


def test_run_rejects_an_unusable_torque():
    with pytest.raises(ValueError, match="step returned"):
        run_pd_reach(lambda *a: np.zeros(3), np.zeros(2), np.zeros(2), np.ones(2), np.ones(2))
    with pytest.raises(ValueError, match="step returned"):
        run_pd_reach(lambda *a: np.array([np.nan, 0.0]), np.zeros(2), np.zeros(2), np.ones(2), np.ones(2))
    r = run_pd_reach(lambda *a: np.array([1e4, 0.0]), np.zeros(2), np.zeros(2), np.ones(2), np.ones(2))
    assert r["final_error_rad"] == np.inf
