"""Sections IV-V: the vibration-suppression architecture of Fig. 5 on the simulated arm.

* the *estimation step*: excite the arm held by its motor-side PD, record the link-side
  accelerations (the paper's IMU), estimate FRFs and fit them by PolyMAX (section II.C);
* the *verification step*: plan a 9th-order rest-to-rest move, shape it (MMR-IS, or MMR-IS-ACE with
  the accelerator and the contour-error compensation), get its four derivatives by convolution
  (eq. 32), feed the feedforward (6) and PD (7), and simulate (eqs. 1-3).

The controller's feedforward uses the stiffness estimate ``stiffness_estimate`` (default ``inf``:
rigid joints, the "conventional" model-based controller; its PD reference is then exactly eq. (7)'s
``q_d``). With the true K the simulated feedforward would cancel the vibration on its own -- the
model would be perfect -- so the comparisons of shaped and unshaped commands use the rigid model,
which is what leaves the link vibrating (Fig. 6).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from course_pkg.shaping import ace as ace_mod
from course_pkg.shaping import modal
from course_pkg.shaping.control import elastic_inverse_dynamics
from course_pkg.shaping.model import ElasticArm, Gains, Response, default_gains, simulate
from course_pkg.shaping.shapers import multimode_shaper, shaped_derivatives, shaper_delay
from course_pkg.shaping.trajectory import RestToRest, time_grid

DT = 1e-3
#: The rest pose of the experiments (rad) and the move of the verification step.
Q_HOME = np.array([0.0, 0.5, 0.0, 1.0, 0.0, 0.5])
MOVE = np.array([1.0, 0.6, 0.8, 0.4, 0.4, 0.4])
MOVE_DURATION = 0.5
#: Motor-side PD: 50 Hz motor-loop bandwidth, damping 0.9 (see :func:`model.default_gains`).
BANDWIDTH_HZ = 50.0
SHAPED_JOINTS = (0, 1, 2)  # the paper shapes joints 1-3 only
BAND_HZ = (2.0, 45.0)


def gains() -> Gains:
    return default_gains(bandwidth_hz=BANDWIDTH_HZ, damping=0.9)


# --------------------------------------------------------------------------------------------
# estimation step
# --------------------------------------------------------------------------------------------
def hold_commands(arm: ElasticArm, q0, steps, dt=DT):
    """Feedforward and PD references that hold the arm at rest at ``q0`` (gravity compensated)."""
    Q = np.zeros((5, steps, arm.n))
    Q[0] = q0
    return elastic_inverse_dynamics(arm, Q, dt)


def multisine(rng: np.random.Generator, period_samples: int, dt: float, band, rms: float) -> np.ndarray:
    """One period of a random-phase multisine exciting every FFT line in ``band`` (Hz) with equal
    amplitude, scaled to ``rms``: shape (period_samples,)."""
    k = np.fft.rfftfreq(period_samples, dt)
    lines = (k >= band[0]) & (k <= band[1])
    spec = np.zeros(k.size, dtype=complex)
    spec[lines] = np.exp(2j * np.pi * rng.uniform(size=lines.sum()))
    x = np.fft.irfft(spec, n=period_samples)
    return rms * x / x.std()


def frf_experiment(arm: ElasticArm, rng: np.random.Generator, period: float = 4.096, periods: int = 1,
                   dt: float = DT, amplitude: float = 0.02, inputs=SHAPED_JOINTS, q0=Q_HOME,
                   noise: float = 0.01, band=(0.5, 60.0)):
    """The estimation step's experiment, one input at a time: a periodic multisine motor-torque
    excitation (``amplitude`` N m rms) of the arm held at ``q0`` by its PD, the link-side
    accelerations of the ``inputs`` joints recorded (with ``noise`` relative rms sensor noise). The
    first period lets the transient die out; the next ``periods`` are averaged. A periodic input
    read over whole periods gives FRFs free of leakage, which would otherwise widen the lightly
    damped peaks and bias the damping estimates upwards. Returns ``(freq_hz, H (Nf, No, Ni))``."""
    n_p = int(round(period / dt))
    steps = n_p * (periods + 1)
    ff = hold_commands(arm, q0, steps, dt)
    freqs = np.fft.rfftfreq(n_p, dt)
    lines = (freqs >= band[0]) & (freqs <= band[1])
    idx = list(inputs)
    H = np.zeros((lines.sum(), len(idx), len(idx)), dtype=complex)
    for i, joint in enumerate(idx):
        u = np.tile(multisine(rng, n_p, dt, band, amplitude), periods + 1)
        dist = np.zeros((steps, arm.n))
        dist[:, joint] = u
        r = simulate(arm, dt, ff.u_ff, ff.ref, ff.ref_d, gains(), q0, disturbance=dist)
        y = r.qdd[:, idx]
        y = y + noise * y.std(axis=0) * rng.standard_normal(y.shape)
        U = np.fft.rfft(u[n_p:].reshape(periods, n_p), axis=1).mean(axis=0)[lines]
        Y = np.fft.rfft(y[n_p:].reshape(periods, n_p, len(idx)), axis=1).mean(axis=0)[lines]
        H[:, :, i] = Y / U[:, None]
    return freqs[lines], H


def true_modes(arm: ElasticArm, q0=Q_HOME, inputs=SHAPED_JOINTS, band=BAND_HZ):
    """The linearised closed loop's modes at ``q0`` that the FRFs of ``inputs`` can show."""
    A, B, C, D = arm.linearize(q0, gains())
    idx = list(inputs)
    return modal.visible_modes(A, B[:, idx], C[idx, :], band)


@dataclass
class ModalResult:
    freq_hz: np.ndarray
    frf: np.ndarray
    diagram: modal.StabilisationDiagram
    est_f: np.ndarray
    est_z: np.ndarray
    true_f: np.ndarray
    true_z: np.ndarray
    err_f: np.ndarray
    err_z: np.ndarray


def estimation_step(rng: np.random.Generator, periods: int = 1, max_order: int = 30, arm=None) -> ModalResult:
    """Excite, estimate FRFs, build the stabilisation diagram, pick the modes, score them."""
    arm = ElasticArm() if arm is None else arm
    f, H = frf_experiment(arm, rng, periods=periods)
    band = (f >= BAND_HZ[0]) & (f <= BAND_HZ[1])
    Hflat = H[band].reshape(band.sum(), -1)
    diag = modal.stabilisation_diagram(f[band], Hflat, max_order=max_order, band=BAND_HZ)
    est_f, est_z = modal.select_modes(diag)
    tf_, tz_ = true_modes(arm)
    ef, ez = modal.score(est_f, est_z, tf_, tz_)
    return ModalResult(f, H, diag, est_f, est_z, tf_, tz_, ef, ez)


# --------------------------------------------------------------------------------------------
# verification step
# --------------------------------------------------------------------------------------------
@dataclass
class JointDesign:
    """MMR-IS(-ACE) parameters of one joint: its modes ``[(freq_hz, zeta), ...]``, robustness type,
    accelerator gain f_alpha (eq. 24) and compensation gain f_CE (eq. 30)."""

    modes: list
    r_t: int = 1
    f_alpha: float = 1.0
    f_ce: float = 0.3


@dataclass
class Run:
    kind: str
    t: np.ndarray
    Q_cmd: np.ndarray          # (5, n, 6) the command and its 4 derivatives
    Q_des: np.ndarray          # (5, n, 6) the unshaped command
    response: Response
    delays: dict = field(default_factory=dict)
    alphas: dict = field(default_factory=dict)
    command_end: np.ndarray = None


def plan(kind: str, designs: dict, arm: ElasticArm, t_end: float = 3.0, dt: float = DT,
         q0=Q_HOME, move=MOVE, duration=MOVE_DURATION, m_s: float = 1e-3, mu: float = 1.0):
    """Commands for ``kind`` in ``{"unshaped", "mmr_is", "mmr_is_ace"}``: ``(t, Q_cmd, Q_des, delays,
    alphas, command_end)``; ``designs`` maps a joint index (0-based) to its :class:`JointDesign`."""
    if kind not in ("unshaped", "mmr_is", "mmr_is_ace"):
        raise ValueError(f"kind must be 'unshaped', 'mmr_is' or 'mmr_is_ace', got {kind!r}")
    t = time_grid(t_end, dt)
    traj = RestToRest(q0, np.asarray(q0) + np.asarray(move), duration)
    Q_des = traj.derivatives(t)
    Q = Q_des.copy()
    delays, alphas = {}, {}
    end = np.full(arm.n, duration)
    if kind != "unshaped":
        for j, d in designs.items():
            shaper = multimode_shaper(d.modes, d.r_t, dt)
            t_n = shaper_delay(shaper)
            a = ace_mod.accelerator_alpha(duration, t_n, d.f_alpha) if kind == "mmr_is_ace" else 1.0
            Qj = traj.derivatives(t, alpha=a)[:, :, j]
            Q[:, :, j] = shaped_derivatives(Qj, shaper, dt)[:, : t.size]
            delays[j] = a * duration + t_n - duration
            alphas[j] = a
            end[j] = a * duration + t_n
    if kind == "mmr_is_ace":
        f_ce = max(d.f_ce for d in designs.values())
        stride = 10
        dq = ace_mod.contour_compensation(arm, Q[0, ::stride], Q_des[0, ::stride], f_ce, m_s=m_s, mu=mu)
        te = float(end.max())
        Qc = ace_mod.fit_compensation(t[::stride], dq, te)
        # the fit was made on the coarse grid; interpolate it (and its derivatives) onto the full one
        coarse_t = t[::stride]
        for order in range(5):
            for j in range(arm.n):
                Q[order, :, j] += np.interp(t, coarse_t, Qc[order, :, j])
    return t, Q, Q_des, delays, alphas, end


def run(kind: str, designs: dict, arm: ElasticArm | None = None, stiffness_estimate=np.inf, t_end: float = 3.0,
        dt: float = DT, **kw) -> Run:
    """Plan the commands of ``kind`` and simulate the arm following them (feedforward (6) with the
    controller's ``stiffness_estimate``, PD (7))."""
    arm = ElasticArm() if arm is None else arm
    t, Q, Q_des, delays, alphas, end = plan(kind, designs, arm, t_end=t_end, dt=dt, **kw)
    ff = elastic_inverse_dynamics(arm, Q, dt, stiffness=stiffness_estimate)
    r = simulate(arm, dt, ff.u_ff, ff.ref, ff.ref_d, gains(), Q[0, 0])
    return Run(kind, t, Q, Q_des, r, delays, alphas, end)


def residual_peak(run: Run, joints=SHAPED_JOINTS) -> np.ndarray:
    """Per joint: the largest ``|q(t) - q(t_end)|`` after that joint's command has ended (rad)."""
    out = []
    for j in joints:
        after = run.t >= run.command_end[j]
        out.append(np.abs(run.response.q[after, j] - run.response.q[-1, j]).max())
    return np.array(out)


def designs_from_modes(freqs, zetas, r_t=1, f_alpha=1.0, f_ce=0.3, joints=SHAPED_JOINTS) -> dict:
    """The same modes for every shaped joint (the estimation step sees the coupled arm's modes)."""
    modes = [(float(f), float(z)) for f, z in zip(freqs, zetas)]
    return {j: JointDesign(modes, r_t, f_alpha, f_ce) for j in joints}


def end_effector_path(arm: ElasticArm, q, stride: int = 1) -> np.ndarray:
    """End-effector positions (m), shape (n // stride, 3), for joint angles ``q`` (n, 6)."""
    return np.array([arm.end_effector(qk)[:3, 3] for qk in np.asarray(q)[::stride]])


def spectrum(x, dt: float = DT):
    """One-sided amplitude spectrum of ``x`` (n,) or (n, m), Hann window: ``(freq_hz, |X|)``."""
    x = np.asarray(x, dtype=float)
    w = np.hanning(x.shape[0])
    w = w / w.sum()
    X = np.abs(np.fft.rfft((x - x.mean(axis=0)) * (w if x.ndim == 1 else w[:, None]), axis=0)) * 2
    return np.fft.rfftfreq(x.shape[0], dt), X


def residual_peak_of(response: Response, Q, t_end_command: float, joints=SHAPED_JOINTS) -> float:
    """Largest ``|q(t) - q(final)|`` of ``joints`` after ``t_end_command`` (rad), for a bare response."""
    after = response.t >= t_end_command
    idx = list(joints)
    return float(np.abs(response.q[after][:, idx] - response.q[-1, idx]).max())
