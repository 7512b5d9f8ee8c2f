"""Paper 3, section III.B: the discrete PID of eq. (6) and its transfer function."""

import control as ct
import numpy as np
import pytest

from course_pkg.fuzzy.pid import PAPER_GAINS, PID, pid_transfer_function


def test_hand_computed_sequence():
    pid = PID(kp=2.0, ki=10.0, kd=0.5, period=0.1, limit=100.0)
    e = [0.1, 0.2, -0.1]
    integral = np.cumsum(e) * 0.1
    de = np.array([0.0, 1.0, -3.0])
    expect = -(2.0 * np.array(e) + 10.0 * integral + 0.5 * de)
    assert np.allclose([pid(x) for x in e], expect)
    pid.reset()
    assert pid(0.1) == pytest.approx(expect[0])


def test_saturation_and_anti_windup():
    plain = PID(kp=5.0, ki=250.0, kd=0.0, period=0.1, limit=12.0)
    guarded = PID(kp=5.0, ki=250.0, kd=0.0, period=0.1, limit=12.0, anti_windup=True)
    errs = [-1.0] * 20 + [0.05] * 5
    a = [plain(x) for x in errs]
    b = [guarded(x) for x in errs]
    assert max(map(abs, a)) == 12.0 and max(map(abs, b)) == 12.0
    # after the long push, the wound-up integral keeps the plain PID at full drive past the target
    assert a[20] == 12.0 and b[20] < 0
    assert abs(plain.integral) > 10 * abs(guarded.integral)


def test_transfer_function():
    g = pid_transfer_function(**PAPER_GAINS)
    num, den = np.ravel(g.num[0][0]), np.ravel(g.den[0][0])
    assert np.allclose(num, [5.0, 5.0, 250.0]) and np.allclose(den, [1.0, 0.0])
    assert abs(g(1j * 10.0)) == pytest.approx(abs(5 + 5 * 10j + 250 / (10j)))


@pytest.mark.parametrize("kwargs,name", [(dict(kp=-1.0), "kp"), (dict(period=0.0), "period"), (dict(limit=-1), "limit")])
def test_bad_parameters(kwargs, name):
    base = dict(kp=1.0, ki=1.0, kd=1.0)
    base.update(kwargs)
    with pytest.raises(ValueError, match=name):
        PID(**base)
    with pytest.raises(ValueError, match="e"):
        PID(1.0, 1.0, 1.0)(np.nan)


def test_anti_windup_lets_the_integral_unwind():
    """Held only while the error drives it further into saturation: an opposite error unwinds it."""
    pid = PID(kp=0.0, ki=100.0, kd=0.0, period=0.1, limit=1.0, anti_windup=True)
    pid.integral = 0.5                       # u = −50: saturated low
    pid(0.2)                                 # pushes further low: held
    assert pid.integral == 0.5
    pid(-0.2)                                # pulls back: integrates although still saturated
    assert pid.integral == pytest.approx(0.48)


def _plant():
    from course_pkg.fuzzy.robot import RobotParams

    p = RobotParams.from_model()
    return p.motor_gain, p.motor_time_constant, p.control_period


def test_paper_gains_as_volts_per_speed_are_unstable_and_as_duty_stable():
    """Root locus over the unit of the paper's command: c = 1 V per (m/s) puts a closed-loop pole
    outside the unit circle; c = 0.12 V (1 % of 12 V) is stable and well damped."""
    from course_pkg.fuzzy.pid import DUTY_PERCENT_VOLTS, speed_loop, speed_loop_scale_limit

    k, tau, T = _plant()
    c_max = speed_loop_scale_limit(k, tau, T)
    assert DUTY_PERCENT_VOLTS < c_max < 1.0
    assert np.max(np.abs(speed_loop(1.0, k, tau, T).poles())) > 1
    duty = speed_loop(DUTY_PERCENT_VOLTS, k, tau, T)
    assert np.max(np.abs(duty.poles())) < 0.9
    info = ct.step_info(duty)
    assert info["Overshoot"] < 5 and ct.dcgain(duty) == pytest.approx(1.0)   # the integrator: no offset
    assert np.max(np.abs(speed_loop(1.01 * c_max, k, tau, T).poles())) > 1


def test_discrete_pid_matches_the_running_controller():
    """discrete_pid is what PID computes: its response to one error sample is the PID's output
    (after a first zero sample: PID has no previous error to difference at its first call)."""
    from course_pkg.fuzzy.pid import discrete_pid

    g = discrete_pid(2.0, 10.0, 0.5, 0.1)
    e = np.array([0.0, 1.0, 0, 0, 0, 0, 0])
    resp = ct.forced_response(g, T=np.arange(len(e)) * 0.1, U=e)
    pid = PID(kp=2.0, ki=10.0, kd=0.5, period=0.1, limit=1e9)
    ours = [-pid(x) for x in e]
    assert np.allclose(np.ravel(resp.outputs), ours)
    assert ours[1] == pytest.approx(2.0 + 10.0 * 0.1 + 0.5 / 0.1)


def test_speed_loop_pid_tracks_a_wheel_speed():
    from course_pkg.fuzzy.pid import SpeedLoopPID
    from course_pkg.fuzzy.robot import I90Robot, RobotParams
    from course_pkg.planar import static_space

    p = RobotParams.from_model()
    robot = I90Robot(static_space(np.array([[[50.0, 50.0], [51.0, 50.0]]])), (0, 0, 0), p,
                     np.random.default_rng(0))
    law = SpeedLoopPID()
    for _ in range(40):
        robot.step(*law.voltages([0.30, 0.20], robot.encoder_speed))
    assert np.allclose(robot.wheel_speed, [0.30, 0.20], atol=0.01)   # despite the 4 % mismatch
    with pytest.raises(ValueError, match="scale"):
        SpeedLoopPID(scale=0.0)
