"""Paper 3, section II: kinematics (eqs. 1-5, erratum of eq. 3), motors, encoders, rangers, pymunk body."""

import numpy as np
import pytest

from course_pkg.fuzzy.robot import (I90Robot, Infrared, RobotParams, Ultrasonic, encoder_counts_to_speed,
                                    kinematics_step, motor_speed_target,
                                    wheel_contact_turn_rate)
from course_pkg.planar import static_space

IDEAL = dict(motor_dead_band=0.0, motor_gain_mismatch=0.0, wheel_speed_noise_std=0.0)


def _open_space():
    return static_space(np.array([[[50.0, 50.0], [51.0, 50.0]]]))     # one far-away wall


def test_kinematics_straight_and_spin():
    p = kinematics_step([0.0, 0.0, 0.0], 0.5, 0.5, 0.1, 0.36)
    assert np.allclose(p, [0.05, 0.0, 0.0])
    p = kinematics_step([1.0, 2.0, 0.3], 0.2, -0.2, 0.1, 0.4)          # spin in place: Δθ = Δt (V_R − V_L) / b
    assert np.allclose(p, [1.0, 2.0, 0.3 + 0.1 * 0.4 / 0.4])


def test_kinematics_vectorised_and_bad_input():
    poses = np.zeros((4, 3))
    out = kinematics_step(poses, np.array([0.1, 0.2, 0.3, 0.4]), 0.1, 0.1, 0.36)
    assert out.shape == (4, 3) and np.allclose(out[:, 0], 0.05 * np.array([0.2, 0.3, 0.4, 0.5]))
    with pytest.raises(ValueError, match="pose"):
        kinematics_step([0.0, 0.0], 0.1, 0.1, 0.1, 0.36)
    with pytest.raises(ValueError, match="wheel_base"):
        kinematics_step([0.0, 0.0, 0.0], 0.1, 0.1, 0.1, 0.0)
    with pytest.raises(ValueError, match="dt"):
        kinematics_step([0.0, 0.0, 0.0], 0.1, 0.1, -0.1, 0.36)


@pytest.mark.parametrize("v_right,v_left", [(0.5, 0.3), (0.2, -0.2), (0.1, 0.6)])
def test_eq3_divides_by_the_wheel_base(v_right, v_left):
    """Erratum of eq. (3): pymunk's rigid body, driven only through its two wheel contacts (b
    apart, the axle off the centre of mass), turns at Δt (V_R − V_L)/b per step — eq. (3) with
    b. The printed ``h``, read as the robot's 30 cm height, misses by 20 %."""
    p = RobotParams.from_model()
    measured = wheel_contact_turn_rate(v_right, v_left, p.wheel_base, p.mass, (p.length, p.width))
    with_b = kinematics_step([0.0, 0.0, 0.0], v_right, v_left, 1.0, p.wheel_base)[2]
    with_h = kinematics_step([0.0, 0.0, 0.0], v_right, v_left, 1.0, 0.30)[2]
    assert measured == pytest.approx(with_b, rel=0.01)
    assert abs(measured - with_h) > 0.1 * abs(measured)


def test_wheel_contacts_slip_when_grip_is_short():
    """The contacts are forces, not a formula: with almost no grip the body cannot follow the
    wheels, and the turn rate falls far short of eq. (3)."""
    p = RobotParams.from_model()
    slipping = wheel_contact_turn_rate(0.6, -0.6, p.wheel_base, grip=1e-3, duration=1.0)
    assert abs(slipping) < 0.5 * abs(kinematics_step([0, 0, 0], 0.6, -0.6, 1.0, p.wheel_base)[2])
    with pytest.raises(ValueError, match="wheel_base"):
        wheel_contact_turn_rate(0.1, 0.2, 0.0)


def test_i90_turns_as_eq3_says():
    """The chapter's robot (its drive sets the spin from the rims) agrees with eq. (3) too."""
    params = RobotParams.from_model(**IDEAL)
    robot = I90Robot(_open_space(), (0.0, 0.0, 0.0), params, np.random.default_rng(0))
    for _ in range(30):
        robot.step(9.0, 5.0)
    v = robot.wheel_speed.copy()
    th0 = robot.pose[2]
    for _ in range(20):
        robot.step(9.0, 5.0)
    dtheta = np.unwrap([th0, robot.pose[2]])[1] - th0
    assert dtheta == pytest.approx(2.0 * (v[0] - v[1]) / params.wheel_base, rel=0.01)


def test_motor_dead_band_saturation_and_mismatch():
    p = RobotParams.from_model()
    assert motor_speed_target(0.5 * p.motor_dead_band, p) == 0.0
    assert np.isclose(motor_speed_target(p.motor_voltage, p), p.top_speed)
    assert np.isclose(motor_speed_target(100.0, p), p.top_speed)                 # clipped to 12 V
    assert np.isclose(motor_speed_target(-p.motor_voltage, p), -p.top_speed)
    # an open-loop "straight" drive curves towards the weaker (left) wheel's side: right stronger → turns left
    robot = I90Robot(_open_space(), (0.0, 0.0, 0.0), p, np.random.default_rng(1))
    for _ in range(40):
        robot.step(6.0, 6.0)
    assert robot.pose[2] > 0.1 and robot.pose[1] > 0.05


def test_encoders_measure_the_travel():
    p = RobotParams.from_model(**IDEAL)
    robot = I90Robot(_open_space(), (0.0, 0.0, 0.0), p, np.random.default_rng(2))
    counts = np.zeros(2)
    for _ in range(30):
        counts += robot.step(8.0, 8.0)
    travelled = encoder_counts_to_speed(counts, 1.0, p.wheel_diameter, p.encoder_counts_per_rev)
    # within one count, and the few millimetres the body trails the wheels by (finite joint force)
    assert np.allclose(travelled, robot.pose[0], atol=np.pi * p.wheel_diameter / p.encoder_counts_per_rev + 0.006)
    assert np.allclose(robot.travel, travelled)


def test_walls_stop_the_robot():
    p = RobotParams.from_model()
    space = static_space(np.array([[[1.01, -3.0], [1.01, 3.0]]]), radius=0.01)
    robot = I90Robot(space, (0.0, 0.0, 0.0), p, np.random.default_rng(3))
    for _ in range(60):
        robot.step(12.0, 12.0)
    assert robot.collided
    assert robot.front_point[0] < 1.0 + 0.01


def test_ultrasonic_and_infrared_geometry():
    p = RobotParams.from_model()
    space = static_space(np.array([[[1.0, -2.0], [1.0, 2.0]], [[-2.0, 0.8], [2.0, 0.8]]]))
    robot = I90Robot(space, (0.0, 0.0, 0.0), p, np.random.default_rng(4))
    assert np.isclose(robot.ultrasonic("front", noise=False), 1.0 - p.length / 2)
    assert np.isclose(robot.ultrasonic("left", noise=False), 0.8 - p.width / 2)
    assert robot.ultrasonic("right", noise=False) == pytest.approx(Ultrasonic().max_range)
    with pytest.raises(ValueError, match="which"):
        robot.ultrasonic("back")
    ir = robot.ir
    d = ir.distance(robot.infrared(noise=False))
    assert np.isclose(d[3], 1.0 - p.length / 2 if 1.0 - p.length / 2 <= ir.max_range else ir.max_range)
    assert np.all(d >= ir.min_range) and np.all(d <= ir.max_range)


def test_infrared_curve_round_trip_and_edges():
    ir = Infrared.from_model()
    d = np.linspace(ir.min_range, ir.max_range, 15)
    assert np.allclose(ir.distance(ir.voltage(d)), d)
    assert np.isclose(ir.voltage(0.10), 2.6, atol=0.01) and np.isclose(ir.voltage(0.80), 0.4, atol=0.01)
    assert ir.distance(3.0) == ir.min_range                   # nearer than 10 cm reads 10 cm
    assert ir.distance(0.1) == ir.max_range                   # farther than 80 cm reads 80 cm
    assert ir.distance(0.0) == ir.max_range and ir.distance(-1.0) == ir.max_range
    with pytest.raises(ValueError, match="voltage"):
        ir.distance(np.nan)


@pytest.mark.parametrize("bad", [dict(mass=0.0), dict(wheel_base=-0.1), dict(motor_dead_band=20.0),
                                 dict(motor_gain_mismatch=1.5), dict(physics_substeps=0), dict(top_speed=np.nan)])
def test_params_validate(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        RobotParams.from_model(**bad)


def test_nan_inputs_name_the_argument():
    with pytest.raises(ValueError, match="pose"):
        kinematics_step([0.0, np.nan, 0.0], 0.1, 0.1, 0.1, 0.36)
    with pytest.raises(ValueError, match="v_left"):
        kinematics_step([0.0, 0.0, 0.0], 0.1, np.inf, 0.1, 0.36)
    with pytest.raises(ValueError, match="pose"):
        kinematics_step("abc", 0.1, 0.1, 0.1, 0.36)
