"""§VI: the experiments of the paper, as simulations of the device (each returns a :class:`Log`).

* :func:`identification_run` — §VI-B: PD law (17) tracking θr1 = π/4[sin(πt - π/2) + 1],
  θr2 = π/4[sin(0.9πt - π/2) + 1], no contact; φ̂ by least squares.
* :func:`table2_run` — §VI-C: the same PD law on the slower reference (0.5π, 0.45π rad/s) with the
  injected joint disturbances τd1 = -10 sin(0.25πt), τd2 = 5 sin(0.25πt) (eqs. 18-19).
* :func:`table3_run` — the same reference with a user pushing on the handle instead (stated force
  profile below), F̂ of eq. (9) against the "force sensor" (the force applied in DART).
* :func:`biceps`, :func:`shoulder`, :func:`rehabilitation`, :func:`aerobic` — §VI-D with the
  impedance controller (14)-(16) and computed torque (6), the simulated user of
  :mod:`~course_pkg.impedance.user`.

The controllers and observers use ``phi_model`` (default: the paper's φ, which is also the plant's;
pass the identified φ̂ to close the loop on an identified model, as the paper does).
"""

from __future__ import annotations

import math

import numpy as np

from course_pkg.impedance.dynamics import PHI_PAPER
from course_pkg.impedance.identification import identify
from course_pkg.impedance.impedance_control import ImpedanceController
from course_pkg.impedance.simulator import LoopConfig, Log, simulate
from course_pkg.impedance.user import AerobicUser, SimulatedUser, strokes
from course_pkg.validation import positive

W_ID = (math.pi, 0.9 * math.pi)
W_DOB = (0.5 * math.pi, 0.45 * math.pi)


def _reference(omega):
    w1, w2 = omega

    def ref(t):
        a1, a2 = w1 * t - math.pi / 2, w2 * t - math.pi / 2
        return ((math.pi / 4 * (math.sin(a1) + 1), math.pi / 4 * (math.sin(a2) + 1)),
                (math.pi / 4 * w1 * math.cos(a1), math.pi / 4 * w2 * math.cos(a2)))

    return ref


def joint_reference_dob(t: float) -> tuple:
    """θr, θ̇r, θ̈r (tuples, rad) of §VI-C: θri = π/4 [sin(ωi t - π/2) + 1], ω = (0.5π, 0.45π) rad/s."""
    out = []
    for w in W_DOB:
        a = w * t - math.pi / 2
        out.append((math.pi / 4 * (math.sin(a) + 1), math.pi / 4 * w * math.cos(a), -math.pi / 4 * w * w * math.sin(a)))
    return tuple(zip(*out))


def identification_run(T: float = 10.0, phi_model=PHI_PAPER) -> Log:
    """§VI-B excitation (PD law 17, no contact) for T seconds."""
    return simulate(LoopConfig(T=positive("T", T), mode="pd", reference=_reference(W_ID), phi_model=phi_model))


def identify_from_run(log: Log, dt: float = 1e-3) -> np.ndarray:
    """φ̂ (shape (9,)) from the quantised angles and motor torques of a run (eqs. 4-5)."""
    return identify(log.theta_m, log.tau_m, dt)


def table2_disturbance(t: float) -> tuple:
    """Eqs. (18)-(19): τd1 = -10 sin(0.25πt), τd2 = 5 sin(0.25πt) (N m)."""
    s = math.sin(0.25 * math.pi * t)
    return -10.0 * s, 5.0 * s


def table2_run(T: float = 16.0, phi_model=PHI_PAPER, direct: bool = True, resolution="encoder") -> Log:
    """§VI-C: PD law (17) on the slow reference with the disturbances (18)-(19), both observers."""
    cfg = LoopConfig(T=positive("T", T), mode="pd", reference=_reference(W_DOB), tau_dist=table2_disturbance,
                     phi_model=phi_model, direct=direct)
    if resolution is None:
        cfg.resolution = None
    return simulate(cfg)


class ProfileUser:
    """Table III's user: a smooth force the person applies while the arm moves (N)::

        Fx = 12 sin(0.3πt) + 4 sin(1.1πt),   Fy = 10 sin(0.2πt + 1) + 3 sin(1.3πt)
    """

    def force(self, t, p, dp):
        return (12.0 * math.sin(0.3 * math.pi * t) + 4.0 * math.sin(1.1 * math.pi * t),
                10.0 * math.sin(0.2 * math.pi * t + 1.0) + 3.0 * math.sin(1.3 * math.pi * t))


def table3_run(T: float = 16.0, phi_model=PHI_PAPER) -> Log:
    """§VI-C, second part: the slow reference with a user's force at the handle (:class:`ProfileUser`)."""
    return simulate(LoopConfig(T=positive("T", T), mode="pd", reference=_reference(W_DOB), user=ProfileUser(),
                               phi_model=phi_model))


# --- §VI-D: impedance control --------------------------------------------------------------------

BICEPS = dict(Mz=(4.0, 4.0), Bz=(50.0, 50.0), Kz=(0.0, 0.0), gz=(10.0, 0.0))
SHOULDER = dict(Mz=(4.0, 4.0), Bz=(50.0, 50.0), Kz=(80.0, 80.0), gz=(0.0, 0.0), x0=(0.2, 0.2))
REHAB = dict(Mz=(4.0, 4.0), Bz=(20.0, 20.0), Kz=(40.0, 40.0), gz=(0.0, 0.0))
HOLD = 0.5  # s: the user takes hold, the observer converges, before the exercise starts


def rehab_x0(t: float) -> tuple:
    """§VI-D-3: x0 = [0.2, 0.45 + 0.25 sin(0.25πt)] m, ẋ0 = [0, 0.25² π cos(0.25πt)] m/s
    (0.25² π = 0.25 × 0.25π: the printed ẋ0 is the derivative of x0)."""
    return (0.2, 0.45 + 0.25 * math.sin(0.25 * math.pi * t)), (0.0, 0.25 ** 2 * math.pi * math.cos(0.25 * math.pi * t))


def _load_feedforward(Mz, Bz, Kz, gz, x0=(0.0, 0.0)):
    """What a user who knows the load expects to push: the inverse of eq. (13) on the plan."""
    def ff(t, x, v, a):
        return tuple(Mz[i] * (a[i] - gz[i]) + Bz[i] * v[i] + Kz[i] * (x[i] - x0[i]) for i in range(2))
    return ff


def _out_and_back(params: dict, start, turn, stroke_time: float, T, phi_model, force_source: str) -> Log:
    """A weight-training exercise: the user moves the handle from ``start`` to ``turn`` and back
    (``stroke_time`` s each way) against the impedance ``params``, after the initial hold."""
    plan, total = strokes([start, turn, start], [stroke_time, stroke_time], [1.0, 1.0])
    plan = _delayed(plan, HOLD)
    user = SimulatedUser(plan, F0=70.0, b0=60.0, feedforward=_delayed_ff(_load_feedforward(**params), HOLD))
    imp = ImpedanceController(**params, p0=start)
    return simulate(LoopConfig(T=T or total + HOLD, mode="impedance", impedance=imp, user=user, phi_model=phi_model,
                               force_source=force_source, hold_time=HOLD))


def biceps(T: float | None = None, phi_model=PHI_PAPER, force_source: str = "observer", lift_time: float = 5.0,
           load: tuple | None = None) -> Log:
    """Biceps training: virtual mass M = 4 kg under g_z = [10 0]ᵀ, B = 50 N s/m, K = 0, lifted from
    (0.45, 0.4) m to (0.2, 0.4) m (x points down) and lowered again. x0 is not printed in the paper
    and does not matter (K = 0); ẋ0 = 0. ``load=(M, h)`` (kg, m) replaces the paper's mass and lift
    height (e.g. :func:`~course_pkg.impedance.load_design.weight_training_load_dynamic`)."""
    params, h = dict(BICEPS), 0.25
    if load is not None:
        M, h = positive("load[0] (M)", load[0]), positive("load[1] (h)", load[1])
        params["Mz"] = (M, M)
    return _out_and_back(params, (0.45, 0.4), (0.45 - h, 0.4), lift_time, T, phi_model, force_source)


def shoulder(T: float | None = None, phi_model=PHI_PAPER, force_source: str = "observer", stretch_time: float = 5.0,
             load: tuple | None = None) -> Log:
    """Shoulder training: spring K = 80 N/m around x0 = (0.2, 0.2) m, M = 4 kg, B = 50 N s/m,
    stretched from (0.2, 0.2) m to (0.2, 0.7) m and released back. ``load=(k, Δx)`` (N/m, m)
    replaces the paper's spring and stroke (e.g.
    :func:`~course_pkg.impedance.load_design.spring_load_dynamic`)."""
    params, dx = dict(SHOULDER), 0.5
    if load is not None:
        k, dx = positive("load[0] (k)", load[0]), positive("load[1] (dx)", load[1])
        params["Kz"] = (k, k)
    return _out_and_back(params, (0.2, 0.2), (0.2, 0.2 + dx), stretch_time, T, phi_model, force_source)


def rehabilitation(T: float = 16.0, phi_model=PHI_PAPER, force_source: str = "observer") -> Log:
    """Early rehabilitation: the spring K = 40 N/m, B = 20 N s/m, M = 4 kg pulls the handle along
    the therapist's x0(t) (:func:`rehab_x0`). The patient (stated model): a weak muscle (F0 = 8 N,
    b0 = 10 N s/m) that tries to follow x0 half a second late, and a passive arm (30 N/m, 5 N s/m
    around (0.2, 0.45) m) that the device has to move."""
    def plan(t):
        (x, y), (vx, vy) = rehab_x0(max(0.0, t - 0.5))
        return (x, y), (vx, vy), (0.0, 0.0)

    user = SimulatedUser(plan, F0=8.0, b0=10.0, Ku=200.0, Du=20.0, k_limb=30.0, b_limb=5.0, x_rest=(0.2, 0.45))
    imp = ImpedanceController(**REHAB, x0=rehab_x0, p0=rehab_x0(0.0)[0])
    return simulate(LoopConfig(T=positive("T", T), mode="impedance", impedance=imp, user=user, phi_model=phi_model,
                               force_source=force_source))


#: The aerobic user's Hill line (F0 in N, b0 in N s/m) and stroke (m).
AEROBIC_USER = dict(F0=40.0, b0=40.0, y_lo=0.2, y_hi=0.7, x_hold=0.15)
#: The aerobic impedance: a light mass (kg) so that the damper dominates (the paper gives no Mz here).
AEROBIC_MASS = 0.5


def aerobic(b: float, T: float = 6.0, phi_model=PHI_PAPER, force_source: str = "observer") -> Log:
    """Aerobic exercise: a pure damper Bz = b (N s/m) with Mz = 0.5 kg, Kz = 0, pushed back and forth
    along y by :class:`~course_pkg.impedance.user.AerobicUser` (F = F0 - b0 |ẏ|)."""
    bb = positive("b", b)
    user = AerobicUser(**AEROBIC_USER)
    p0 = (AEROBIC_USER["x_hold"], 0.5 * (AEROBIC_USER["y_lo"] + AEROBIC_USER["y_hi"]))
    imp = ImpedanceController(Mz=(AEROBIC_MASS,) * 2, Bz=(bb, bb), Kz=(0.0, 0.0), p0=p0)
    return simulate(LoopConfig(T=positive("T", T), mode="impedance", impedance=imp, user=user, phi_model=phi_model,
                               force_source=force_source, hold_time=0.2))


def aerobic_sweep(ratios, T: float = 6.0, phi_model=PHI_PAPER, progress: bool = False) -> tuple[np.ndarray, float]:
    """Mean power (W) for dampers b = ratio × b0, and the best ratio from a parabola through the
    three best points in log(b) (a grid alone would only return a grid value)."""
    r = np.asarray(ratios, dtype=float)
    if r.ndim != 1 or r.size < 3 or np.any(r <= 0) or np.any(np.diff(r) <= 0):
        raise ValueError(f"ratios must be >= 3 increasing positive numbers, got {ratios!r}")
    it = r
    if progress:
        from course_pkg.progress import progress
        it = progress(r, desc="damper sweep")
    power = np.array([mean_power(aerobic(AEROBIC_USER["b0"] * x, T, phi_model)) for x in it])
    i = int(np.clip(np.argmax(power), 1, r.size - 2))
    x, y = np.log(r[i - 1:i + 2]), power[i - 1:i + 2]
    c = np.polyfit(x, y, 2)
    best = float(np.exp(-c[1] / (2 * c[0]))) if c[0] < 0 else float(r[np.argmax(power)])
    return power, best


def mean_power(log: Log, skip: float = 1.0) -> float:
    """Mean power F·ẋ (W) the user puts into the handle after the first ``skip`` seconds."""
    k = log.t >= skip
    return float(np.mean(np.sum(log.F[k] * log.dp[k], axis=1)))


def energy(log: Log, axis: int) -> np.ndarray:
    """E(t) = ∫ F_axis ẋ_axis dt (J), eqs. (20)-(21), from the sensor force and the handle velocity."""
    dt = float(log.t[1] - log.t[0])
    return np.cumsum(log.F[:, axis] * log.dp[:, axis]) * dt


def _delayed(plan, delay):
    return lambda t: plan(max(0.0, t - delay))


def _delayed_ff(ff, delay):
    return lambda t, x, v, a: ff(max(0.0, t - delay), x, v, a)
