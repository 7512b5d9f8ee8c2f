"""The force-sensorless loop of §VI-C with a *given* force estimator in it (the simulator exercise).

The device (DART plant, friction of the real joints, quantised encoders, backward-difference
velocities) tracks a joint reference with the PD law (17) while a user pushes on the handle with a
stated force F(t). Every control period the estimator is called with the measured signals::

    F_hat, state = step(state, theta_m, dtheta_m, tau_m, dt)

state : what the estimator keeps between calls (starts as ``np.zeros(4)``, passed back unchanged);
theta_m (rad), dtheta_m (rad/s), tau_m (N m): arrays of shape (2,); dt (s). F_hat (N, shape (2,)) is
the estimated handle force at this sample; ``tau_m`` is the motor torque applied over the next
period (the PD law does not use F_hat, so the estimate can be scored against the true force
without it changing the motion). The package's estimator is the integration-by-parts observer
(eq. 8, 10-12) with the paper's φ and Ko = 30 1/s, followed by eq. (9): :func:`force_estimate`.

Metric: ``force_rmse_N`` = sqrt(mean |F̂ - F|²) over the samples after ``SETTLE`` s (the observer's
start-up transient; its time constant is 1/Ko = 33 ms).
"""

from __future__ import annotations

import math

import numpy as np

from course_pkg.impedance import _fast
from course_pkg.impedance.contact_force import SINGULAR_TOL, contact_force
from course_pkg.impedance.device import HANDLE, handle_offset, make_plant
from course_pkg.impedance.dynamics import DEVICE, L1, L2, PHI_PAPER, phi_from_parameters
from course_pkg.impedance.identification import KD_ID, KP_ID
from course_pkg.impedance.observer import KO_PAPER, ibp_observer_step
from course_pkg.impedance.sensing import EncoderDifferentiator, RESOLUTION
from course_pkg.validation import as_float_array, positive

#: Seconds at the start left out of the score (observer start-up).
SETTLE = 0.3

#: The scenarios: joint reference θr(t) = c + A sin(ω t) (rad), the user's force F(t) (N), dt (s),
#: duration T (s). The arm stays bent (θ2 in [0.7, 1.7] rad), away from the straight-arm branch.
SCENARIOS = {
    "table3": dict(label="Table III's user pushing on a slow swing (§VI-C), 1 ms",
                   centre=(0.6, 1.2), amplitude=(0.4, 0.4), omega=(0.5 * math.pi, 0.45 * math.pi),
                   force="profile", dt=1e-3, T=1.5),
    "steady": dict(label="a steady push of (15, -8) N on a fast swing, 1 ms",
                   centre=(0.9, 1.0), amplitude=(0.5, 0.3), omega=(math.pi, 0.9 * math.pi),
                   force="steady", dt=1e-3, T=1.2),
    "coarse": dict(label="the user pulls up and sideways, 4 ms control period",
                   centre=(0.4, 1.4), amplitude=(0.3, 0.3), omega=(0.6 * math.pi, 0.8 * math.pi),
                   force="pull", dt=4e-3, T=2.0),
}


def user_force(kind: str, t: float) -> tuple:
    """The user's handle force F(t) (N) of a scenario (x down, y horizontal)."""
    if kind == "profile":   # Table III's user (course_pkg.impedance.scenarios.ProfileUser)
        return (12.0 * math.sin(0.3 * math.pi * t) + 4.0 * math.sin(1.1 * math.pi * t),
                10.0 * math.sin(0.2 * math.pi * t + 1.0) + 3.0 * math.sin(1.3 * math.pi * t))
    if kind == "steady":
        r = min(1.0, t / 0.2)   # taken hold of within 0.2 s
        return 15.0 * r, -8.0 * r
    if kind == "pull":
        return -18.0 + 5.0 * math.sin(2.0 * t), 7.0 * math.cos(1.5 * t)
    raise ValueError(f"force must be 'profile', 'steady' or 'pull', got {kind!r}")


def force_estimate(state, theta, dtheta, tau_m, dt):
    """The package's estimator for :func:`run_force_estimate`: one sample of the
    integration-by-parts observer (paper's φ, Ko = 30 1/s), then eq. (9) with the device's l1, l2.
    Returns ``(F_hat, new_state)``: F̂ (N, shape (2,)) and the observer state (shape (4,))."""
    tau_hat, new_state = ibp_observer_step(state, theta, dtheta, tau_m, PHI_PAPER, KO_PAPER, dt)
    return contact_force(tau_hat, theta, L1, L2, singular_tol=SINGULAR_TOL), new_state


def _check_estimate(value, t):
    if not (isinstance(value, (tuple, list)) and len(value) == 2):
        raise ValueError(f"step returned {type(value).__name__} at t = {t:.3f} s: expected a pair (F_hat, state)")
    try:
        f = np.asarray(value[0], dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"step returned F_hat = {value[0]!r} at t = {t:.3f} s: expected a float array of shape (2,)") from None
    if f.shape != (2,) or not np.all(np.isfinite(f)):
        raise ValueError(f"step returned F_hat = {value[0]!r} at t = {t:.3f} s: expected a finite array of shape (2,)")
    return float(f[0]), float(f[1])


def run_force_estimate(step, scenario: str) -> dict:
    """The PD-tracking loop of §VI-C with the user's force at the handle and ``step`` estimating it.

    scenario : a key of :data:`SCENARIOS`. Returns ``{"force_rmse_N": float, "trace": {...}}`` with
    the trace arrays t (s), F, F_hat (N, shape (n, 2)) and theta (rad, shape (n, 2)). Raises
    ``ValueError`` when ``step`` returns something unusable; exceptions raised by ``step`` pass
    through. Deterministic.
    """
    if scenario not in SCENARIOS:
        raise ValueError(f"scenario must be one of {sorted(SCENARIOS)}, got {scenario!r}")
    sc = SCENARIOS[scenario]
    dt, T = positive("dt", sc["dt"]), positive("T", sc["T"])
    n = int(round(T / dt))
    c, A, w = sc["centre"], sc["amplitude"], sc["omega"]
    kp, kd = (float(KP_ID[0, 0]), float(KP_ID[1, 1])), (float(KD_ID[0, 0]), float(KD_ID[1, 1]))
    p_true = tuple(float(v) for v in phi_from_parameters(DEVICE))
    l1, l2 = DEVICE.l1, DEVICE.l2
    world, skel = make_plant(dt)
    body, offset = skel.getBodyNode(HANDLE), handle_offset()
    th0 = np.array([c[0], c[1]])
    skel.setPositions(th0)
    skel.setVelocities(np.array([A[0] * w[0], A[1] * w[1]]))   # already moving with the reference
    sensor = EncoderDifferentiator(dt, tuple(RESOLUTION))
    sensor.update(th0 - dt * np.array([A[0] * w[0], A[1] * w[1]]))
    state = np.zeros(4)
    ext = np.zeros(3)
    log_t, log_F, log_Fh, log_th = np.arange(n) * dt, np.zeros((n, 2)), np.zeros((n, 2)), np.zeros((n, 2))
    for k in range(n):
        t = k * dt
        q, v = skel.getPositions(), skel.getVelocities()
        t1, t2, w1, w2 = float(q[0]), float(q[1]), float(v[0]), float(v[1])
        if not all(math.isfinite(x) for x in (t1, t2, w1, w2)):
            raise ValueError(f"the simulation diverged at t = {t:.3f} s")
        thm, wm, _ = sensor.update((t1, t2))
        thr = (c[0] + A[0] * math.sin(w[0] * t), c[1] + A[1] * math.sin(w[1] * t))
        dthr = (A[0] * w[0] * math.cos(w[0] * t), A[1] * w[1] * math.cos(w[1] * t))
        tau_m = (kp[0] * (thr[0] - thm[0]) + kd[0] * (dthr[0] - wm[0]),
                 kp[1] * (thr[1] - thm[1]) + kd[1] * (dthr[1] - wm[1]))
        out = step(state, np.array(thm), np.array(wm), np.array(tau_m), dt)
        log_Fh[k] = _check_estimate(out, t)
        state = out[1]
        F = user_force(sc["force"], t)
        log_F[k], log_th[k] = F, (t1, t2)
        fr1 = p_true[5] * _fast.sgn(w1) + p_true[7] * w1
        fr2 = p_true[6] * _fast.sgn(w2) + p_true[8] * w2
        skel.setForces(np.array([tau_m[0] - fr1, tau_m[1] - fr2]))
        ext[0], ext[1] = F
        body.addExtForce(ext, offset, False, True)
        world.step()
    return {"force_rmse_N": force_rmse(log_F, log_Fh, dt),
            "trace": {"t": log_t, "F": log_F, "F_hat": log_Fh, "theta": log_th}}


def force_rmse(log_F, log_F_hat, dt: float) -> float:
    """sqrt(mean |F̂ - F|²) (N) after :data:`SETTLE` s, of logged forces (shape (n, 2))."""
    F = as_float_array("log_F", log_F, (None, 2))
    Fh = as_float_array("log_F_hat", log_F_hat, F.shape)
    k0 = int(round(SETTLE / positive("dt", dt)))
    return float(np.sqrt(np.mean(np.sum((Fh[k0:] - F[k0:]) ** 2, axis=1))))
