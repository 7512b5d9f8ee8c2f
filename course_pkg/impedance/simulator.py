"""The closed loop of Fig. 3 at 1 kHz, with the DART model of the device as the plant.

Each period dt (1 ms):

1. DART's state θ, θ̇ → encoders (quantised angles, :mod:`~course_pkg.impedance.sensing`) →
   θm and θ̇m by backward differences (θ̈m too, for the direct observer);
2. the observer (eq. 8) gives τ̂d, and eq. (9) gives the contact force F̂;
3. the controller gives τm: either the PD law (17) on a joint reference, or the impedance
   controller (14)-(16) → inverse kinematics → computed torque (6);
4. the plant receives τm + τdist - B(θ̇) at the joints (friction of the real device, from the true
   velocity) and the simulated user's force F at the handle (an external force on DART's forearm
   body: DART, not our formulas, turns it into joint torques); DART integrates one step.

The model inside the controller and observer (``phi_model``) may differ from the plant's φ (e.g.
the identified φ̂). Every logged quantity is a numpy array with one row per sample.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from course_pkg.impedance import _fast
from course_pkg.impedance.computed_torque import KD_CT, KP_CT, computed_torque_fast
from course_pkg.impedance.contact_force import SINGULAR_TOL, contact_force
from course_pkg.impedance.device import handle_offset, make_plant, HANDLE
from course_pkg.impedance.dynamics import DEVICE, PHI_PAPER, check_phi, phi_from_parameters
from course_pkg.impedance.identification import KD_ID, KP_ID
from course_pkg.impedance.impedance_control import ImpedanceController, ik_fast, joint_reference_fast
from course_pkg.impedance.observer import KO_PAPER, DirectObserver, IBPObserver
from course_pkg.impedance.sensing import RESOLUTION, EncoderDifferentiator
from course_pkg.validation import as_float_array, positive

LOG_FIELDS = ("t", "theta", "dtheta", "theta_m", "dtheta_m", "tau_m", "tau_d", "tau_hat", "tau_hat_direct",
              "F", "F_hat", "p", "dp", "p_r", "dp_r")


@dataclass
class LoopConfig:
    """What to simulate.

    T : duration (s); dt : control and simulation period (s).
    mode : ``"pd"`` (eq. 17 on ``reference(t) -> (θr, θ̇r)``), ``"ct"`` (computed torque, eq. 6, on
    ``reference(t) -> (θr, θ̇r, θ̈r)``) or ``"impedance"`` (``impedance`` controller + computed torque
    with gains Kp_ct, Kd_ct).
    theta0 : initial joint angles (rad); with ``mode="impedance"`` the default is IK of p0.
    tau_dist : ``t -> (τ1, τ2)`` joint disturbance (N m) or None; user : object with
    ``force(t, p, dp)`` (N) or None. resolution : encoder quanta (rad) or None for exact angles.
    direct : also run the direct-form observer (eq. 7) on twice-differentiated angles (logged only).
    force_source : ``"observer"`` (F̂ from eq. 9) or ``"sensor"`` (the true force) for the impedance.
    hold_time : seconds at the start during which the impedance reference is frozen at p0 (the
    observer converges while the user takes hold). compensate : subtract τ̂d in eq. (6).
    """

    T: float
    mode: str = "pd"
    dt: float = 1e-3
    phi_model: np.ndarray = field(default_factory=lambda: PHI_PAPER.copy())
    theta0: tuple | None = None
    reference: Callable | None = None
    Kp: tuple = (float(KP_ID[0, 0]), float(KP_ID[1, 1]))
    Kd: tuple = (float(KD_ID[0, 0]), float(KD_ID[1, 1]))
    impedance: ImpedanceController | None = None
    Kp_ct: tuple = KP_CT
    Kd_ct: tuple = KD_CT
    Ko: tuple = KO_PAPER
    tau_dist: Callable | None = None
    user: object | None = None
    resolution: tuple | None = tuple(RESOLUTION)
    direct: bool = False
    force_source: str = "observer"
    hold_time: float = 0.0
    compensate: bool = True
    singular_tol: float = SINGULAR_TOL


class Log(dict):
    """The logged signals (attribute access: ``log.t``, ``log.F_hat`` …)."""

    __getattr__ = dict.__getitem__


def simulate(cfg: LoopConfig, progress: bool = False) -> Log:
    """Run ``cfg`` and return the :class:`Log`. Raises ``ValueError`` for a bad configuration, and
    if the state ever becomes non-finite (never a silent NaN trajectory)."""
    T, dt = positive("T", cfg.T), positive("dt", cfg.dt)
    if cfg.mode not in ("pd", "ct", "impedance"):
        raise ValueError(f"mode must be 'pd', 'ct' or 'impedance', got {cfg.mode!r}")
    if cfg.mode in ("pd", "ct") and cfg.reference is None:
        raise ValueError(f"reference must be given for mode={cfg.mode!r}")
    if cfg.mode == "impedance" and cfg.impedance is None:
        raise ValueError("impedance must be given for mode='impedance'")
    if cfg.force_source not in ("observer", "sensor"):
        raise ValueError(f"force_source must be 'observer' or 'sensor', got {cfg.force_source!r}")
    p_model = tuple(float(v) for v in check_phi(cfg.phi_model))
    p_true = tuple(float(v) for v in phi_from_parameters(DEVICE))
    l1, l2 = DEVICE.l1, DEVICE.l2
    n = int(round(T / dt))
    world, skel = make_plant(dt)
    body = skel.getBodyNode(HANDLE)
    offset = handle_offset()
    imp = cfg.impedance
    if cfg.theta0 is not None:
        th0 = as_float_array("theta0", cfg.theta0, (2,))
    elif imp is not None:
        th0 = np.array(ik_fast(imp.p[0], imp.p[1], l1, l2))
    else:
        th0 = np.zeros(2)
    skel.setPositions(th0)
    skel.setVelocities(np.zeros(2))
    sensor = EncoderDifferentiator(dt, cfg.resolution)
    sensor.update(th0)  # the encoder has been reading before t = 0: no start-up velocity spike
    sensor.prev_v = (0.0, 0.0)
    ibp = IBPObserver(p_model, cfg.Ko, dt)
    direct = DirectObserver(p_model, cfg.Ko, dt) if cfg.direct else None
    kp, kd = cfg.Kp, cfg.Kd
    kpc, kdc = cfg.Kp_ct, cfg.Kd_ct
    tol = positive("singular_tol", cfg.singular_tol)
    rows = []
    tau_dir = (0.0, 0.0)
    F = (0.0, 0.0)
    ext = np.zeros(3)
    user = cfg.user
    iterator = range(n)
    if progress:
        from course_pkg.progress import progress
        iterator = progress(iterator, desc="closed loop", leave=False)
    for k in iterator:
        t = k * dt
        q = skel.getPositions()
        w = skel.getVelocities()
        t1, t2, w1, w2 = float(q[0]), float(q[1]), float(w[0]), float(w[1])
        if not (math.isfinite(t1) and math.isfinite(t2) and math.isfinite(w1) and math.isfinite(w2)):
            raise ValueError(f"the simulation diverged at t = {t:.3f} s (state {q}, {w})")
        thm, wm, am = sensor.update((t1, t2))
        tau_hat = ibp.estimate(thm, wm)
        if direct is not None:
            tau_dir = (direct.tau1, direct.tau2)
        # contact force, eq. (9) (inlined regular branch; singular branch via the public function)
        s2 = math.sin(thm[1])
        if abs(s2) >= tol:
            s12, c12 = math.sin(thm[0] + thm[1]), math.cos(thm[0] + thm[1])
            det = l1 * l2 * s2
            F_hat = ((l2 * c12 * tau_hat[0] - (l1 * math.cos(thm[0]) + l2 * c12) * tau_hat[1]) / det,
                     (l2 * s12 * tau_hat[0] - (l1 * math.sin(thm[0]) + l2 * s12) * tau_hat[1]) / det)
        else:
            F_hat = tuple(contact_force(tau_hat, thm, l1, l2, tol))
        # handle position / velocity (true, from the plant's state)
        s1, c1, s12, c12 = math.sin(t1), math.cos(t1), math.sin(t1 + t2), math.cos(t1 + t2)
        px, py = l1 * c1 + l2 * c12, l1 * s1 + l2 * s12
        dpx = (-l1 * s1 - l2 * s12) * w1 - l2 * s12 * w2
        dpy = (l1 * c1 + l2 * c12) * w1 + l2 * c12 * w2
        if cfg.mode == "pd":
            thr, dthr = cfg.reference(t)
            tau_m = (kp[0] * (thr[0] - thm[0]) + kd[0] * (dthr[0] - wm[0]),
                     kp[1] * (thr[1] - thm[1]) + kd[1] * (dthr[1] - wm[1]))
            pr = dpr = (math.nan, math.nan)
        elif cfg.mode == "ct":
            thr, dthr, ddthr = cfg.reference(t)
            tau_m = computed_torque_fast(thr, dthr, ddthr, thm, wm, p_model, kpc, kdc,
                                         tau_hat if cfg.compensate else (0.0, 0.0))
            pr = dpr = (math.nan, math.nan)
        else:
            f_in = F_hat if cfg.force_source == "observer" else F
            if t < cfg.hold_time:
                pr, dpr, ddpr = (imp.p[0], imp.p[1]), (0.0, 0.0), (0.0, 0.0)
            else:
                pr, dpr, ddpr = imp.step(f_in, t)
            thr = ik_fast(pr[0], pr[1], l1, l2)
            dthr, ddthr = joint_reference_fast(thr, dpr, ddpr, l1, l2)
            tau_m = computed_torque_fast(thr, dthr, ddthr, thm, wm, p_model, kpc, kdc,
                                         tau_hat if cfg.compensate else (0.0, 0.0))
        ibp.advance(thm, wm, tau_m)
        if direct is not None:
            direct.update(thm, wm, am, tau_m)
        # the plant: motor torque + injected disturbance - friction of the real joints
        d1, d2 = cfg.tau_dist(t) if cfg.tau_dist is not None else (0.0, 0.0)
        fr1 = p_true[5] * _fast.sgn(w1) + p_true[7] * w1
        fr2 = p_true[6] * _fast.sgn(w2) + p_true[8] * w2
        skel.setForces(np.array([tau_m[0] + d1 - fr1, tau_m[1] + d2 - fr2]))
        if user is not None:
            F = user.force(t, (px, py), (dpx, dpy))
            if not (math.isfinite(F[0]) and math.isfinite(F[1])):
                raise ValueError(f"user.force returned a non-finite force {F!r} at t = {t:.3f} s")
            ext[0], ext[1] = F[0], F[1]
            body.addExtForce(ext, offset, False, True)
        # Jᵀ F: the joint torque the user's force causes (for the logs; DART applies F itself)
        jt1 = (-l1 * s1 - l2 * s12) * F[0] + (l1 * c1 + l2 * c12) * F[1]
        jt2 = -l2 * s12 * F[0] + l2 * c12 * F[1]
        rows.append((t1, t2, w1, w2, thm[0], thm[1], wm[0], wm[1], tau_m[0], tau_m[1], d1 + jt1, d2 + jt2,
                     tau_hat[0], tau_hat[1], tau_dir[0], tau_dir[1], F[0], F[1], F_hat[0], F_hat[1],
                     px, py, dpx, dpy, pr[0], pr[1], dpr[0], dpr[1]))
        world.step()
    data = np.array(rows, dtype=float).reshape(n, len(LOG_FIELDS) - 1, 2)
    out = Log({name: data[:, i] for i, name in enumerate(LOG_FIELDS[1:])})
    out["t"] = np.arange(n) * dt
    out["saturated"] = imp.saturated if imp is not None else 0
    return out


def rmse(e) -> np.ndarray:
    """Root-mean-square of ``e`` along axis 0 (the paper's RMSE)."""
    a = as_float_array("e", e)
    return np.sqrt(np.mean(a ** 2, axis=0))


def mae(e) -> np.ndarray:
    """Mean absolute value of ``e`` along axis 0 (the paper's MAE)."""
    a = as_float_array("e", e)
    return np.mean(np.abs(a), axis=0)
