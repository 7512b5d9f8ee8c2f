"""§IV: the disturbance observer, direct form (eq. 7) and integration by parts (eqs. 8, 10-12).

The forward model (eq. 10) predicts the acceleration from the model and the current estimate::

    θ̂̈ = M̂⁻¹(θ) [τm + τ̂d - Ĥ(θ, θ̇) θ̇ - Ĝ(θ) - B̂(θ̇)]

**Direct form** (eq. 7, erratum fixed: the printed ``(θ̈ - θ̈)`` is θ̈ - θ̂̈)::

    d τ̂d / dt = Ko M̂(θ) (θ̈ - θ̂̈)

needs the measured acceleration θ̈, i.e. encoder angles differentiated twice. Since
M̂ (θ̈ - θ̂̈) = (τd + model residual) - τ̂d, it is a first-order low-pass of the disturbance with
bandwidth Ko — and of every bit of acceleration noise.

**Integration by parts** (eq. 8) integrates the same law symbolically::

    τ̂d = Ko M̂(θ)(θ̇ - θ̂̇) - ∫ Ko Ṁ̂(θ)(θ̇ - θ̂̇) dt,      θ̂̇ = ∫ θ̂̈ dt  (eq. 11)

so only θ and θ̇ are used. In continuous time the two are the same observer. In discrete time,
with θ̈ from backward differences of θ̇ and forward-Euler integration, eq. (7) telescopes into
eq. (8): the direct estimate equals the integration-by-parts one a sample later, so the
acceleration noise the paper worries about never reaches it (``dob.direct_over_ibp_rmse`` ≈ 1,
``tests/test_impedance_control.py::test_direct_form_equals_ibp_in_discrete_time``).

Both are discretised with forward Euler at the control period dt. Ko = diag(Ko1, Ko2) (1/s).
"""

from __future__ import annotations

import math

import numpy as np

from course_pkg.impedance import _fast
from course_pkg.impedance.dynamics import PHI_PAPER, check_phi
from course_pkg.validation import as_float_array, positive

#: Observer gains of the experiments (§VI-B), 1/s.
KO_PAPER = (30.0, 30.0)


def _gains(Ko):
    k = as_float_array("Ko", Ko, (2,))
    if np.any(k <= 0):
        raise ValueError(f"Ko must be positive, got {k}")
    return float(k[0]), float(k[1])


class IBPObserver:
    """Integration-by-parts disturbance observer (eqs. 8, 10-12).

    State: the forward model's velocity θ̂̇ and the integral z = ∫ Ko Ṁ̂ (θ̇ - θ̂̇) dt.
    Call :meth:`estimate` for τ̂d at the current sample, then :meth:`advance` with the motor torque
    applied over the next period (or :meth:`update`, which does both).
    """

    def __init__(self, phi=PHI_PAPER, Ko=KO_PAPER, dt: float = 1e-3, dtheta0=(0.0, 0.0)):
        self.phi = tuple(float(v) for v in check_phi(phi))
        self.k1, self.k2 = _gains(Ko)
        self.dt = positive("dt", dt)
        v0 = as_float_array("dtheta0", dtheta0, (2,))
        self.v1, self.v2 = float(v0[0]), float(v0[1])
        self.z1 = self.z2 = 0.0
        self.tau1 = self.tau2 = 0.0

    @property
    def state(self) -> np.ndarray:
        """[θ̂̇1, θ̂̇2, z1, z2]."""
        return np.array([self.v1, self.v2, self.z1, self.z2])

    def estimate(self, theta, dtheta) -> tuple:
        """τ̂d (N m) at the measured θ, θ̇ (floats or arrays of 2): eq. (8)."""
        p = self.phi
        m11, m12, m22 = _fast.mass(theta[1], p)
        e1, e2 = dtheta[0] - self.v1, dtheta[1] - self.v2
        self.tau1 = self.k1 * (m11 * e1 + m12 * e2) - self.z1
        self.tau2 = self.k2 * (m12 * e1 + m22 * e2) - self.z2
        return self.tau1, self.tau2

    def advance(self, theta, dtheta, tau_m) -> None:
        """Integrate eqs. (10), (11) and the integral of (8) over one period with motor torque τm."""
        p, dt = self.phi, self.dt
        t1, t2, w1, w2 = theta[0], theta[1], dtheta[0], dtheta[1]
        m11, m12, m22 = _fast.mass(t2, p)
        n1, n2 = _fast.bias(t1, t2, w1, w2, p)
        a1, a2 = _fast.solve2(m11, m12, m22, tau_m[0] + self.tau1 - n1, tau_m[1] + self.tau2 - n2)
        e1, e2 = w1 - self.v1, w2 - self.v2
        d = -p[2] * math.sin(t2) * w2           # Ṁ = d [[2, 1], [1, 0]]
        self.z1 += dt * self.k1 * d * (2 * e1 + e2)
        self.z2 += dt * self.k2 * d * e1
        self.v1 += dt * a1
        self.v2 += dt * a2

    def update(self, theta, dtheta, tau_m) -> tuple:
        """τ̂d at this sample, then advance the state with τm. Returns τ̂d (N m)."""
        out = self.estimate(theta, dtheta)
        self.advance(theta, dtheta, tau_m)
        return out


class DirectObserver:
    """Direct-form disturbance observer (eq. 7), fed with a measured acceleration."""

    def __init__(self, phi=PHI_PAPER, Ko=KO_PAPER, dt: float = 1e-3):
        self.phi = tuple(float(v) for v in check_phi(phi))
        self.k1, self.k2 = _gains(Ko)
        self.dt = positive("dt", dt)
        self.tau1 = self.tau2 = 0.0

    def update(self, theta, dtheta, ddtheta, tau_m) -> tuple:
        """τ̂d at this sample (N m), then one Euler step of eq. (7) with the measured θ̈."""
        p, dt = self.phi, self.dt
        out = (self.tau1, self.tau2)
        t1, t2, w1, w2 = theta[0], theta[1], dtheta[0], dtheta[1]
        m11, m12, m22 = _fast.mass(t2, p)
        n1, n2 = _fast.bias(t1, t2, w1, w2, p)
        # M̂ (θ̈ - θ̂̈) = M̂ θ̈ - (τm + τ̂d - n̂)
        r1 = m11 * ddtheta[0] + m12 * ddtheta[1] - (tau_m[0] + self.tau1 - n1)
        r2 = m12 * ddtheta[0] + m22 * ddtheta[1] - (tau_m[1] + self.tau2 - n2)
        self.tau1 += dt * self.k1 * r1
        self.tau2 += dt * self.k2 * r2
        return out


def ibp_observer_step(state, theta, dtheta, tau_m, phi=PHI_PAPER, Ko=KO_PAPER, dt: float = 1e-3):
    """One sample of the integration-by-parts observer, as a pure function.

    state : [θ̂̇1, θ̂̇2, z1, z2] (rad/s, N m), shape (4,).
    theta, dtheta : measured θ (rad) and θ̇ (rad/s), shape (2,); tau_m : motor torque (N m), (2,).
    Returns ``(tau_d_hat, new_state)``: the estimate at this sample (eq. 8, shape (2,)) and the
    state after one forward-Euler step of eqs. (10)-(11) and of the integral in (8).
    """
    s = as_float_array("state", state, (4,))
    t = as_float_array("theta", theta, (2,))
    w = as_float_array("dtheta", dtheta, (2,))
    u = as_float_array("tau_m", tau_m, (2,))
    obs = IBPObserver(phi, Ko, dt)
    obs.v1, obs.v2, obs.z1, obs.z2 = (float(v) for v in s)
    tau = obs.update(t, w, u)
    return np.array(tau), obs.state


def replay_direct(theta, dtheta, ddtheta, tau_m, phi=PHI_PAPER, Ko=KO_PAPER, dt: float = 1e-3,
                  acc_cutoff_hz: float | None = None) -> np.ndarray:
    """Run the direct-form observer (eq. 7) over logged data, offline: shape (N, 2) estimates.

    theta, dtheta, ddtheta, tau_m : shape (N, 2). With ``acc_cutoff_hz`` the measured acceleration
    first goes through a causal first-order low-pass at that corner frequency (what one does before
    using a twice-differentiated signal anywhere else). Valid when the observer's output does not
    feed back into the control (the PD experiments of §VI-C).
    """
    t = as_float_array("theta", theta, (None, 2))
    w = as_float_array("dtheta", dtheta, t.shape)
    a = as_float_array("ddtheta", ddtheta, t.shape)
    u = as_float_array("tau_m", tau_m, t.shape)
    h = positive("dt", dt)
    if acc_cutoff_hz is not None:
        fc = positive("acc_cutoff_hz", acc_cutoff_hz)
        alpha = h * 2 * math.pi * fc / (1 + h * 2 * math.pi * fc)
        af = np.empty_like(a)
        state = a[0].copy()
        for k in range(a.shape[0]):
            state += alpha * (a[k] - state)
            af[k] = state
        a = af
    obs = DirectObserver(phi, Ko, h)
    return np.array([obs.update(t[k], w[k], a[k], u[k]) for k in range(t.shape[0])])
