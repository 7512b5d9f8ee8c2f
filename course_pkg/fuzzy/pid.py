"""Section III.B: the PID controller the paper compares against, G_c(s) = K_P + K_D s + K_I / s (6).

Discretised at the control period T (backward differences, rectangle-rule integral):

    u_k = −(K_P e_k + K_I T Σ_{m≤k} e_m + K_D (e_k − e_{k−1}) / T),

(or K_D times a measured rate, when one is given),

with e the displacement error (position minus reference, as the fuzzy controller uses it, hence
the minus sign) and u the motor voltage, clipped to ±``limit``. ``anti_windup`` stops integrating
while the output is saturated in the direction the error pushes (conditional integration); the
paper's PID has none. The section's transfer-function view (a lead-lag compensator with a pole at
the origin) is :func:`pid_transfer_function`, in python-control.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from course_pkg.validation import as_float, non_negative, positive

#: The paper's "fine-tuned" gains (section IV), units not given.
PAPER_GAINS = {"kp": 5.0, "ki": 250.0, "kd": 5.0}


@dataclass
class PID:
    """Discrete PID on the displacement error; gains in V/m, V/(m s), V s/m; ``period`` T (s)."""

    kind = "pid"

    kp: float
    ki: float
    kd: float
    period: float = 0.1
    limit: float = 12.0
    anti_windup: bool = False

    def __post_init__(self):
        for name in ("kp", "ki", "kd"):
            non_negative(name, getattr(self, name))
        positive("period", self.period)
        positive("limit", self.limit)
        self.reset()

    def reset(self):
        self.integral = 0.0
        self.previous = None

    def __call__(self, e: float, de: float | None = None) -> float:
        """Voltage (V) for displacement error ``e`` (m) at this sample; ``de`` (m/s) its rate if
        measured (the chapter's runs take it from the encoders), else the backward difference."""
        e = as_float("e", e)
        if de is not None:
            de = as_float("de", de)
        elif self.previous is None:
            de = 0.0
        else:
            de = (e - self.previous) / self.period
        self.previous = e
        trial = self.integral + e * self.period
        u = -(self.kp * e + self.ki * trial + self.kd * de)
        # anti-windup: while saturated, hold the integral if this error would drive it further
        # into saturation (u gains −K_I e T from it); let it unwind otherwise
        winding = abs(u) > self.limit and np.sign(-e) == np.sign(u)
        if not (self.anti_windup and winding):
            self.integral = trial
        return float(np.clip(u, -self.limit, self.limit))


def pid_transfer_function(kp: float, ki: float, kd: float):
    """G_c(s) = K_P + K_D s + K_I / s = (K_D s² + K_P s + K_I) / s, a ``control.TransferFunction``
    (improper when K_D > 0: a PD part has no finite high-frequency gain)."""
    import control

    for name, v in (("kp", kp), ("ki", ki), ("kd", kd)):
        non_negative(name, v)
    return control.tf([kd, kp, ki], [1.0, 0.0])


# --- The paper's PID as the paper describes it: wheel-speed loops -------------------------------
#
# Section III.B: "two PID controllers are fine-tuned ... to control the velocity of the WMR", one
# per wheel. Each takes the wheel's speed error (m/s, from its encoder) and gives its motor's
# command. The paper's gains carry no units; read as V per (m/s) they make the sampled loop
# unstable (:func:`speed_loop_scale_limit`). Read with the command in percent of the 12 V supply
# (a PWM duty cycle, which is what a DSP motor channel takes), 1 % = 0.12 V, they give a well
# damped loop: that is the reading the chapter runs.

#: V per unit of the paper's command, if the command is a PWM duty in percent of 12 V.
DUTY_PERCENT_VOLTS = 12.0 / 100.0


def wheel_plant(motor_gain: float, time_constant: float):
    """The wheel's speed (m/s) per motor volt beyond the dead band, k / (τ s + 1), a
    ``control.TransferFunction`` (the motor model of :mod:`course_pkg.fuzzy.robot`)."""
    import control

    return control.tf([positive("motor_gain", motor_gain)], [positive("time_constant", time_constant), 1.0])


def discrete_pid(kp: float, ki: float, kd: float, period: float):
    """Eq. (6) sampled as :class:`PID` runs it: K_P + K_I T z/(z − 1) + K_D (z − 1)/(T z),
    a discrete ``control.TransferFunction`` with sample time ``period`` (s)."""
    import control

    for name, v in (("kp", kp), ("ki", ki), ("kd", kd)):
        non_negative(name, v)
    T = positive("period", period)
    z = control.tf([1.0, 0.0], [1.0], T)
    return kp + ki * T * z / (z - 1) + kd * (z - 1) / (T * z)


def speed_loop(scale: float, motor_gain: float, time_constant: float, period: float, gains=None):
    """Closed wheel-speed loop, v_ref → v (discrete, ZOH plant): the paper's gains (or ``gains``)
    times ``scale`` (V per unit of the paper's command) around :func:`wheel_plant`."""
    import control

    g = PAPER_GAINS if gains is None else gains
    c = positive("scale", scale)
    loop = control.minreal(c * discrete_pid(g["kp"], g["ki"], g["kd"], period)
                           * control.c2d(wheel_plant(motor_gain, time_constant), period, "zoh"), verbose=False)
    return control.feedback(loop, 1)


def speed_loop_scale_limit(motor_gain: float, time_constant: float, period: float, gains=None,
                           hi: float = 10.0) -> float:
    """The largest unit scale c (V per unit of command) for which the sampled speed loop with
    c × the paper's gains is stable (all closed-loop poles inside the unit circle), by bisection
    on the root locus over c; below it every c > 0 is stable."""
    def stable(c):
        return np.max(np.abs(speed_loop(c, motor_gain, time_constant, period, gains).poles())) < 1.0

    lo = 1e-6
    if not stable(lo):
        raise ValueError("gains: the speed loop is unstable even at a vanishing scale")
    if stable(hi):
        return float(hi)
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return float(lo)


def bandwidth_rad_s(system, n: int = 4000) -> float:
    """−3 dB bandwidth (rad/s) of a discrete closed loop with unit DC gain, from its frequency
    response up to the Nyquist frequency."""
    T = system.dt
    w = np.logspace(-3, np.log10(np.pi / T), n)
    mag = np.abs(system(np.exp(1j * w * T)))
    below = np.flatnonzero(mag < 1 / np.sqrt(2))
    return float(w[below[0]]) if below.size else float(np.pi / T)


class SpeedLoopPID:
    """Two wheel-speed PIDs of eq. (6) (right, left), the paper's PID as section III.B describes
    it: command_i = PID(v_i − v_ref,i) with the gains times ``scale`` (V per unit of the paper's
    command; default :data:`DUTY_PERCENT_VOLTS`), clipped to ±``limit`` V. An outer law (in
    :mod:`course_pkg.fuzzy.experiments`) sets the speed references."""

    kind = "pid"
    structure = "speed"

    def __init__(self, gains=None, scale: float = DUTY_PERCENT_VOLTS, period: float = 0.1, limit: float = 12.0):
        g = dict(PAPER_GAINS if gains is None else gains)
        self.scale = positive("scale", scale)
        self.gains = g
        self.wheels = [PID(g["kp"] * self.scale, g["ki"] * self.scale, g["kd"] * self.scale, period, limit)
                       for _ in range(2)]

    def reset(self):
        for w in self.wheels:
            w.reset()

    def voltages(self, v_ref, v_measured) -> np.ndarray:
        """Motor voltages (2,) [right, left] (V) for speed references ``v_ref`` (2,) and the
        encoders' speeds ``v_measured`` (2,) (m/s)."""
        r = np.broadcast_to(np.asarray(v_ref, dtype=float), (2,))
        m = np.broadcast_to(np.asarray(v_measured, dtype=float), (2,))
        return np.array([w(float(m[i] - r[i])) for i, w in enumerate(self.wheels)])
