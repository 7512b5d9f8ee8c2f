"""§II-A: the dynamic model of the 2-DOF power assisting device, with the printed errata fixed.

The device is a planar two-link arm in a **vertical** plane. Angles are measured from the
direction of gravity: θ = 0 is the arm hanging straight down, and the paper's handle coordinates
use an x axis that points *down* (that is why G contains sin θ and why the biceps experiment has
g_z = [10 0]ᵀ). Forward kinematics of the handle at the forearm tip::

    x = l1 cos θ1 + l2 cos(θ1 + θ2)        (down)
    y = l1 sin θ1 + l2 sin(θ1 + θ2)        (horizontal)

Everything is written in terms of the barycentric parameters (eq. 3)::

    φ = [m1 k1² + m2 l1² + I1,  m2 k2² + I2,  m2 l1 k2,  g (m1 k1 + m2 l1),  g m2 k2,
         Kc1, Kc2, Kv1, Kv2]

so that M(θ) = [[φ1 + φ2 + 2 φ3 c2, φ2 + φ3 c2], [φ2 + φ3 c2, φ2]],
H(θ, θ̇) θ̇ = φ3 s2 [-(2 θ̇1 θ̇2 + θ̇2²), θ̇1²], G(θ) = [φ4 s1 + φ5 s12, φ5 s12] and
B(θ̇) = [φ6 sgn θ̇1 + φ8 θ̇1, φ7 sgn θ̇2 + φ9 θ̇2].

Errata fixed here (each checked against DART in ``tests/test_impedance_dynamics.py``):

* the line printed ``M11 = -2 m2 l1 k2 sin θ2 θ̇2`` is **H11**;
* H21 is printed twice; the right one is ``H21 = m2 l1 k2 sin θ2 θ̇1`` (it makes H θ̇ equal the
  Coriolis/centrifugal vector), and ``H22 = 0``;
* eq. (2): τd = [τd1 τd2]ᵀ (printed [τd1 τd1]).

Units: SI, radians. Arrays: θ, θ̇, θ̈ have shape (2,); φ has shape (9,).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from course_pkg.validation import as_float_array, positive

#: The barycentric parameters identified on the real device (§VI-B), SI units.
PHI_PAPER = np.array([0.4924, 0.1873, 0.1625, 13.6250, 4.4026, 2.9917, 0.9851, 1.5113, 0.5013])
#: Gravitational acceleration of the simulated device (m/s²). φ4 and φ5 contain g.
GRAVITY = 9.81

PHI_NAMES = ("m1 k1² + m2 l1² + I1", "m2 k2² + I2", "m2 l1 k2", "g (m1 k1 + m2 l1)", "g m2 k2",
             "Kc1", "Kc2", "Kv1", "Kv2")
PHI_UNITS = ("kg m²", "kg m²", "kg m²", "N m", "N m", "N m", "N m", "N m s", "N m s")


@dataclass(frozen=True)
class ArmParameters:
    """Physical parameters of the device (Table I), SI units.

    m1, m2 : link masses (kg); l1 : upper-arm length (m); l2 : elbow-to-handle distance (m);
    k1, k2 : joint-to-centre-of-mass distances (m); I1, I2 : inertias about the centres of mass
    (kg m²); g (m/s²); Kc1, Kc2 : Coulomb friction (N m); Kv1, Kv2 : viscous friction (N m s).
    """

    m1: float
    m2: float
    l1: float
    l2: float
    k1: float
    k2: float
    I1: float
    I2: float
    g: float
    Kc1: float
    Kc2: float
    Kv1: float
    Kv2: float

    def as_dict(self) -> dict:
        return asdict(self)


def check_phi(phi) -> np.ndarray:
    """``phi`` as a float array of shape (9,), checked to give a positive-definite M(θ) and
    non-negative friction; raises ``ValueError`` naming ``phi`` otherwise."""
    p = as_float_array("phi", phi, (9,))
    if p[1] <= 0 or p[0] * p[1] <= p[2] ** 2:
        raise ValueError(f"phi must give a positive-definite mass matrix (phi2 > 0, phi1 phi2 > phi3²), got {p}")
    if np.any(p[5:] < 0):
        raise ValueError(f"phi friction coefficients phi6..phi9 must be non-negative, got {p[5:]}")
    return p


def phi_from_parameters(params: ArmParameters) -> np.ndarray:
    """The barycentric vector φ (eq. 3) of the physical parameters ``params``, shape (9,)."""
    p = params
    return np.array([p.m1 * p.k1 ** 2 + p.m2 * p.l1 ** 2 + p.I1, p.m2 * p.k2 ** 2 + p.I2, p.m2 * p.l1 * p.k2,
                     p.g * (p.m1 * p.k1 + p.m2 * p.l1), p.g * p.m2 * p.k2, p.Kc1, p.Kc2, p.Kv1, p.Kv2])


def parameters_from_phi(phi, *, k1: float, k2: float, l2: float, g: float = GRAVITY) -> ArmParameters:
    """Physical parameters whose barycentric vector is exactly ``phi``.

    φ has 9 entries but the links have 8 unknowns (m1, m2, l1, k1, k2, I1, I2 and g), and l2 (the
    handle) does not enter φ at all. Given g and the two centre-of-mass distances k1, k2 (m), the
    rest follows in this order::

        m2 = φ5 / (g k2),   l1 = φ3 / (m2 k2),   I2 = φ2 - m2 k2²,
        m1 = (φ4 / g - m2 l1) / k1,   I1 = φ1 - m1 k1² - m2 l1².

    Raises ``ValueError`` when the choice gives a non-positive mass or inertia.
    """
    p = check_phi(phi)
    k1, k2, l2, g = positive("k1", k1), positive("k2", k2), positive("l2", l2), positive("g", g)
    m2 = p[4] / (g * k2)
    l1 = p[2] / (m2 * k2)
    I2 = p[1] - m2 * k2 ** 2
    m1 = (p[3] / g - m2 * l1) / k1
    I1 = p[0] - m1 * k1 ** 2 - m2 * l1 ** 2
    for name, value in (("m2", m2), ("l1", l1), ("I2", I2), ("m1", m1), ("I1", I1)):
        if not value > 0:
            raise ValueError(f"k1={k1}, k2={k2}: this choice gives {name} = {value:.4g} <= 0; pick other distances")
    return ArmParameters(m1=float(m1), m2=float(m2), l1=float(l1), l2=l2, k1=k1, k2=k2, I1=float(I1),
                         I2=float(I2), g=g, Kc1=float(p[5]), Kc2=float(p[6]), Kv1=float(p[7]), Kv2=float(p[8]))


#: The simulated device: exactly the paper's φ, with k1 = 0.25 m, k2 = 0.30 m, l2 = 0.45 m, g = 9.81.
DEVICE = parameters_from_phi(PHI_PAPER, k1=0.25, k2=0.30, l2=0.45, g=GRAVITY)
#: Upper-arm and forearm (elbow-to-handle) lengths of the simulated device (m).
L1, L2 = DEVICE.l1, DEVICE.l2


def _state(theta, dtheta=None):
    t = as_float_array("theta", theta, (2,))
    if dtheta is None:
        return t
    return t, as_float_array("dtheta", dtheta, (2,))


def mass_matrix(theta, phi=PHI_PAPER) -> np.ndarray:
    """M(θ) of eq. (1), shape (2, 2) (kg m²)::

        M11 = φ1 + φ2 + 2 φ3 cos θ2,  M12 = M21 = φ2 + φ3 cos θ2,  M22 = φ2
    """
    t = _state(theta)
    p = check_phi(phi)
    c2 = math.cos(t[1])
    m12 = p[1] + p[2] * c2
    return np.array([[p[0] + p[1] + 2 * p[2] * c2, m12], [m12, p[1]]])


def mass_matrix_derivative(theta, dtheta, phi=PHI_PAPER) -> np.ndarray:
    """Ṁ(θ) = ∂M/∂θ2 θ̇2 (∂M/∂θ1 = 0), used by the observer (eq. 8), shape (2, 2) (kg m²/s)::

        Ṁ = -φ3 sin θ2 θ̇2 [[2, 1], [1, 0]]
    """
    t, w = _state(theta, dtheta)
    p = check_phi(phi)
    a = -p[2] * math.sin(t[1]) * w[1]
    return np.array([[2 * a, a], [a, 0.0]])


def coriolis_matrix(theta, dtheta, phi=PHI_PAPER) -> np.ndarray:
    """H(θ, θ̇) of eq. (1), corrected, shape (2, 2) (kg m²/s). With h = φ3 sin θ2 = m2 l1 k2 sin θ2::

        H11 = -2 h θ̇2,  H12 = -h θ̇2,  H21 = h θ̇1,  H22 = 0

    (the paper prints H11 as "M11" and H21 twice; this is the pair that makes H θ̇ right).
    """
    t, w = _state(theta, dtheta)
    p = check_phi(phi)
    h = p[2] * math.sin(t[1])
    return np.array([[-2 * h * w[1], -h * w[1]], [h * w[0], 0.0]])


def gravity_vector(theta, phi=PHI_PAPER) -> np.ndarray:
    """G(θ), shape (2,) (N m): [φ4 sin θ1 + φ5 sin(θ1+θ2), φ5 sin(θ1+θ2)]. θ = 0 hangs down."""
    t = _state(theta)
    p = check_phi(phi)
    s12 = math.sin(t[0] + t[1])
    return np.array([p[3] * math.sin(t[0]) + p[4] * s12, p[4] * s12])


def friction_torque(dtheta, phi=PHI_PAPER) -> np.ndarray:
    """B(θ̇) of eq. (2), shape (2,) (N m): Coulomb + viscous, [φ6 sgn θ̇1 + φ8 θ̇1, φ7 sgn θ̇2 + φ9 θ̇2]."""
    w = as_float_array("dtheta", dtheta, (2,))
    p = check_phi(phi)
    return np.array([p[5] * np.sign(w[0]) + p[7] * w[0], p[6] * np.sign(w[1]) + p[8] * w[1]])


def inverse_dynamics(theta, dtheta, ddtheta, phi=PHI_PAPER, *, friction: bool = True) -> np.ndarray:
    """τ = M θ̈ + H θ̇ + G (+ B), eq. (2) with τd = 0, shape (2,) (N m)."""
    t, w = _state(theta, dtheta)
    a = as_float_array("ddtheta", ddtheta, (2,))
    tau = mass_matrix(t, phi) @ a + coriolis_matrix(t, w, phi) @ w + gravity_vector(t, phi)
    return tau + friction_torque(w, phi) if friction else tau


def forward_dynamics(theta, dtheta, tau, phi=PHI_PAPER) -> np.ndarray:
    """θ̈ = M⁻¹ [τ - H θ̇ - G - B], the model's forward dynamics (eq. 10 with τ = τm + τ̂d), shape (2,)."""
    t, w = _state(theta, dtheta)
    u = as_float_array("tau", tau, (2,))
    rhs = u - coriolis_matrix(t, w, phi) @ w - gravity_vector(t, phi) - friction_torque(w, phi)
    return np.linalg.solve(mass_matrix(t, phi), rhs)


# --- kinematics ------------------------------------------------------------------------------------

def _lengths(l1, l2):
    return positive("l1", l1), positive("l2", l2)


def forward_kinematics(theta, l1: float = L1, l2: float = L2) -> np.ndarray:
    """Handle position p = [x, y] (m), x pointing down, y horizontal, shape (2,)."""
    t = _state(theta)
    a, b = _lengths(l1, l2)
    return np.array([a * math.cos(t[0]) + b * math.cos(t[0] + t[1]), a * math.sin(t[0]) + b * math.sin(t[0] + t[1])])


def jacobian(theta, l1: float = L1, l2: float = L2) -> np.ndarray:
    """J(θ) = ∂p/∂θ of §IV, shape (2, 2) (m/rad)::

        J = [[-l1 s1 - l2 s12, -l2 s12], [l1 c1 + l2 c12, l2 c12]]

    det J = l1 l2 sin θ2: singular when the arm is straight (θ2 = 0) or folded (θ2 = π).
    """
    t = _state(theta)
    a, b = _lengths(l1, l2)
    s1, c1, s12, c12 = math.sin(t[0]), math.cos(t[0]), math.sin(t[0] + t[1]), math.cos(t[0] + t[1])
    return np.array([[-a * s1 - b * s12, -b * s12], [a * c1 + b * c12, b * c12]])


def jacobian_dot_times_dtheta(theta, dtheta, l1: float = L1, l2: float = L2) -> np.ndarray:
    """J̇(θ, θ̇) θ̇, the velocity-product term of p̈ = J θ̈ + J̇ θ̇, shape (2,) (m/s²)."""
    t, w = _state(theta, dtheta)
    a, b = _lengths(l1, l2)
    w12 = w[0] + w[1]
    return np.array([-a * math.cos(t[0]) * w[0] ** 2 - b * math.cos(t[0] + t[1]) * w12 ** 2,
                     -a * math.sin(t[0]) * w[0] ** 2 - b * math.sin(t[0] + t[1]) * w12 ** 2])


def inverse_kinematics(p, l1: float = L1, l2: float = L2, elbow: int = 1) -> np.ndarray:
    """Joint angles θ (rad, shape (2,)) that put the handle at ``p`` = [x, y] (m).

    ``elbow`` = +1 gives θ2 ∈ [0, π] (the device's working branch, as in the paper's reference
    θr2 ∈ [0, π/2]), -1 the mirror branch. Raises ``ValueError`` if ``p`` is outside the annulus
    |l1 - l2| <= |p| <= l1 + l2 that the handle can reach.
    """
    q = as_float_array("p", p, (2,))
    a, b = _lengths(l1, l2)
    if elbow not in (1, -1):
        raise ValueError(f"elbow must be +1 or -1, got {elbow!r}")
    r2 = float(q @ q)
    r = math.sqrt(r2)
    if r > a + b + 1e-12 or r < abs(a - b) - 1e-12:
        raise ValueError(f"p = {q} m is unreachable: |p| = {r:.4f} m must lie in [{abs(a - b):.4f}, {a + b:.4f}] m")
    c2 = min(1.0, max(-1.0, (r2 - a * a - b * b) / (2 * a * b)))
    t2 = elbow * math.acos(c2)
    t1 = math.atan2(q[1], q[0]) - math.atan2(b * math.sin(t2), a + b * math.cos(t2))
    return np.array([t1, t2])


def is_reachable(p, l1: float = L1, l2: float = L2) -> bool:
    """Whether the handle can reach ``p`` (m)."""
    q = as_float_array("p", p, (2,))
    a, b = _lengths(l1, l2)
    r = float(np.hypot(*q))
    return abs(a - b) <= r <= a + b


def potential_energy(theta, params: ArmParameters = DEVICE) -> float:
    """V(θ) = -g [m1 k1 cos θ1 + m2 (l1 cos θ1 + k2 cos(θ1+θ2))] (J): gravity along +x (down)."""
    t = _state(theta)
    p = params
    return -p.g * (p.m1 * p.k1 * math.cos(t[0]) + p.m2 * (p.l1 * math.cos(t[0]) + p.k2 * math.cos(t[0] + t[1])))
