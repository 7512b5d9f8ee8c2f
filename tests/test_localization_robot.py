"""The tri-omni robot (eq. 1, kinematics, dead reckoning), the scanner and the posture controller."""

import numpy as np
import pytest

from course_pkg.localization import robot as Rb
from course_pkg.localization.controller import PostureGains, WaypointFollower, posture_command
from course_pkg.localization.lidar import LaserScanner
from course_pkg.localization.world import load_world

P = Rb.TriOmniParams.from_model()


def test_kinematics_round_trip_and_structure():
    rng = np.random.default_rng(0)
    for _ in range(50):
        tw = rng.normal(size=3)
        assert np.allclose(Rb.wheel_speeds_to_twist(Rb.twist_to_wheel_speeds(tw, P), P), tw)
    # in-situ rotation: every wheel at L·ω; a translation: wheel speeds sum to zero (120° apart)
    assert np.allclose(Rb.twist_to_wheel_speeds([0, 0, 2.0], P), 2.0 * P.base_radius)
    assert Rb.twist_to_wheel_speeds([0.3, -0.2, 0], P).sum() == pytest.approx(0, abs=1e-12)
    with pytest.raises(ValueError, match="wheel_angles"):
        Rb.wheel_matrix([0.0, 0.0, 0.0], 0.2)


def test_eq1_pulses_round_trip():
    v = np.array([0.31, -0.2, 0.05])
    pulses = Rb.wheel_speed_to_pulses(v, P.wheel_radius, P.encoder_pulses_per_rev, P.gear_ratio, P.control_period)
    back = Rb.pulses_to_wheel_speed(pulses, P.wheel_radius, P.encoder_pulses_per_rev, P.gear_ratio, P.control_period)
    assert np.allclose(back, v)
    # one motor revolution's worth of pulses per cycle is 2πr/ι per cycle
    one = Rb.pulses_to_wheel_speed(P.encoder_pulses_per_rev, P.wheel_radius, P.encoder_pulses_per_rev, 1.0, 1.0)
    assert one == pytest.approx(2 * np.pi * P.wheel_radius)
    with pytest.raises(ValueError, match="dt"):
        Rb.pulses_to_wheel_speed(v, P.wheel_radius, 500, 19.0, 0.0)


def test_dead_reckoning_of_a_circle():
    """Constant twist (v_x, ω): dead reckoning from exact pulses closes the circle."""
    v, om = 0.4, 2 * np.pi / (250 * P.control_period)     # one turn in exactly 250 cycles
    odo = Rb.Odometry(P, [0.0, 0.0, 0.0])
    wheels = Rb.twist_to_wheel_speeds([v, 0, om], P)
    pulses = Rb.wheel_speed_to_pulses(wheels, P.wheel_radius, P.encoder_pulses_per_rev, P.gear_ratio, P.control_period)
    steps = int(round(2 * np.pi / om / P.control_period))
    for _ in range(steps):
        odo.update(pulses)
    assert np.hypot(*odo.pose[:2]) < 1e-3
    odo2 = Rb.Odometry(P, [0.0, 0.0, 0.0])
    q = steps // 4
    for _ in range(q):
        odo2.update(pulses)
    r, t = v / om, q * P.control_period
    assert np.allclose(odo2.pose[:2], [r * np.sin(om * t), r * (1 - np.cos(om * t))], atol=1e-4)   # midpoint-rule error


def test_pymunk_robot_follows_commands_and_odometry_drifts_with_slip():
    world = load_world()
    import dataclasses
    ideal = dataclasses.replace(P, wheel_radius_error_std=0.0, wheel_slip_std=0.0, motor_noise_std=0.0)
    space = world.build_space()
    robot = Rb.TriOmniRobot(space, ideal, np.array([5.0, 7.0, 0.3]), np.random.default_rng(0))  # inside the block
    odo = Rb.Odometry(ideal, [5.0, 7.0, 0.3])
    wheels = Rb.twist_to_wheel_speeds([0.3, 0.1, 0.2], ideal)
    for _ in range(40):
        odo.update(robot.step(wheels))
    assert np.allclose(robot.pose, odo.pose, atol=2e-3)          # only the encoder quantisation differs
    noisy_space = world.build_space()
    noisy = Rb.TriOmniRobot(noisy_space, P, np.array([5.0, 7.0, 0.3]), np.random.default_rng(1))
    odo = Rb.Odometry(P, [5.0, 7.0, 0.3])
    for _ in range(200):
        odo.update(noisy.step(Rb.twist_to_wheel_speeds([0.0, 0.0, 0.5], P)))
    assert abs(Rb.wrap_angle(noisy.pose[2] - odo.pose[2])) > 1e-3


def test_walls_stop_the_robot():
    world = load_world()
    space = world.build_space()
    robot = Rb.TriOmniRobot(space, P, np.array([1.2, 1.2, 0.0]), np.random.default_rng(0))
    for _ in range(100):                                         # drive 2.5 m toward the south wall
        robot.step(Rb.twist_to_wheel_speeds([0.0, -0.5, 0.0], P))
    assert robot.pose[1] > P.body_radius - 0.03                 # pymunk's contact slop, a few cm


def test_lidar_against_a_known_wall_and_its_own_body():
    world = load_world()
    space = world.build_space()
    sc = LaserScanner.from_model()
    robot = Rb.TriOmniRobot(space, P, np.array([2.0, 1.2, 0.0]), np.random.default_rng(0))
    pose = np.array([2.0, 1.2, -np.pi / 2])                       # facing the south wall, 1.2 m away
    r = sc.scan(space, pose, None)
    mid = len(r) // 2
    assert r[mid] == pytest.approx(1.2, abs=1e-9)                # straight ahead: the wall, not the body
    assert np.all(r > P.body_radius)
    # beam at angle a from the normal reads 1.2 / cos a while it still hits the south wall
    a = sc.angles[mid - 20:mid + 21]
    assert np.allclose(r[mid - 20:mid + 21], 1.2 / np.cos(a), atol=1e-9)
    space.remove(robot.shape, robot.body)
    assert np.array_equal(sc.scan(space, pose, None), r)         # the body was invisible anyway
    empty = load_world().build_space().__class__()                # a space with no walls
    assert np.all(sc.scan(empty, pose, np.random.default_rng(0)) == sc.max_range)
    noisy = np.array([sc.scan(space, pose, np.random.default_rng(i))[mid] for i in range(200)])
    assert noisy.std() == pytest.approx(sc.range_noise_std, rel=0.2)
    with pytest.raises(ValueError, match="pose"):
        sc.scan(space, [1.0, 2.0], None)
    with pytest.raises(ValueError, match="max_range"):
        LaserScanner(min_range=1.0, max_range=0.5)


def test_posture_controller():
    g = PostureGains.from_model()
    cmd = posture_command([10.0, 0.0, 0.0], [0.0, 0.0, np.pi / 2], g)
    assert np.hypot(*cmd[:2]) == pytest.approx(g.max_speed)       # saturated
    assert cmd[0] == pytest.approx(0.0, abs=1e-12) and cmd[1] < 0  # goal at +x world = −y body
    assert cmd[2] == pytest.approx(-g.max_turn_rate)
    small = posture_command([0.1, 0.0, 0.1], [0.0, 0.0, 0.0], g)
    assert np.allclose(small, [g.k_position * 0.1, 0.0, g.k_heading * 0.1])
    f = WaypointFollower([[1.0, 0.0, 0.0], [1.0, 1.0, 0.0]], g)
    f.command(np.array([0.9, 0.0, 0.0]))
    assert f.index == 1
    assert np.all(f.command(np.array([1.0, 1.0, 0.0])) == 0) and f.done
    with pytest.raises(ValueError, match="waypoints"):
        WaypointFollower(np.zeros((0, 3)), g)


def test_route_is_about_80_m_and_closed():
    world = load_world()
    assert 75 < world.route_length() < 85
    assert np.allclose(world.waypoints[-1], world.start)
