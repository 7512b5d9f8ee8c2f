"""Section III and Table I: adaptive (KLD-sampling) Monte Carlo localization of one robot.

Table I is Fox's KLD-sampling MCL (D. Fox, "Adapting the sample size in particle filters through
KLD-sampling", IJRR 22(12), 2003; Thrun, Burgard & Fox, *Probabilistic Robotics*, Table 8.4). The
paper's OCR of it is garbled; rebuilt, one update reads::

    S_t = ∅, M = 0, M_x = 0, k = 0, every bin b of the histogram H empty
    do
        draw i with probability ∝ w_{t−1}^[i]
        x_t^[M] = sample_motion_model(u_t, x_{t−1}^[i])
        w_t^[M] = measurement_model(z_t, x_t^[M], m)
        S_t = S_t + ⟨x_t^[M], w_t^[M]⟩
        if x_t^[M] falls into an empty bin b:
            k = k + 1;  b = non-empty
            if k > 1:  M_x = (k−1)/(2ε) {1 − 2/(9(k−1)) + sqrt(2/(9(k−1))) z_{1−δ}}³
        M = M + 1
    while M < M_x or M < M_min          (and M < M_max: the cap every implementation adds)

The loop here draws particles in batches and applies the stopping rule to every prefix of a batch,
so the set it keeps is the one the one-at-a-time loop would have kept (the rule only looks at the
prefix); weights are computed for the kept particles only, since the rule does not depend on them.

Models (ROS ``amcl``'s, which the paper's robots run, with the additions said below):

* motion: the odometry model :func:`sample_motion_model_odometry` (Thrun et al., Table 5.6; amcl's
  ``diff`` model, noise parameters ``odom_alpha1..4``);
* measurement: the *likelihood field* (Thrun et al., Table 6.3; amcl's ``likelihood_field``), chosen
  over a beam model for speed. A beam model ray-casts every beam from every particle: 5000
  particles × 24 beams through :func:`course_pkg.planar.cast_rays` (pymunk's ``segment_query_first``
  in a Python loop) take ≈ 0.36 s per update. The likelihood field looks up, for each beam's end
  point, the distance to the nearest wall in a grid computed once from the wall segments: one
  vectorised gather, ≈ 5 ms at M = 5000 (≈ 65 ms with the free-ray check below, which samples
  16 points per ray; once converged, M ≈ 400 and an update costs a few ms). The simulated robot's
  own scan *is* ray-cast
  (:func:`~course_pkg.restaurant.global_localization.lds_scan`, :func:`course_pkg.planar.cast_rays`
  on ``load_restaurant().build_space()``).

The experiment that drives a robot and localises it from nothing is
:mod:`course_pkg.restaurant.global_localization`; this module is the filter alone.

Additions that make global localization on this floor succeed run after run (numbers: failed runs
of ``run_global_localization`` over seeds 0–99 with the defaults but for the one change, measured
on the floor as first drawn, 12 m × 10 m; on the committed floor, scaled by 0.7, see γ below):

* negative information: a plain likelihood field ignores beams that return nothing; here each says
  "free to 3.5 m", checked against the same distance grid. Without it the dining room looks the
  same from any two places 3.5 m apart along its row of tables (one table ahead, the dining wall
  behind): only the beams that reach nothing, or the east wall, tell x = 6 m from x = 9.5 m
  (without: 5 of seeds 0–19 fail);
* a tempered likelihood p(z | x)^γ, the usual correction for beams whose errors are not
  independent; untempered, the first scans put nearly all the weight on a few of the 5000 uniform
  particles, sometimes of the wrong place (12 m floor: γ = 1: 12 fail, γ = 0.5: 6, γ = 0.2: none;
  the committed 8.4 m × 7 m floor, where the laser's 3.5 m sees more of it at once: γ = 0.2: 9 of
  seeds 0–29 fail, γ = 0.1, the default: 1 of seeds 0–49, seed 14);
* low-discrepancy initial particles (:meth:`KLDSamplingMCL.initialize_global`; iid: 3 fail);
* particles off the floor (outside the outer walls, or inside a wall) get weight 0: the robot is on
  the floor, and the motion model alone lets a wrong cloud drift out of the building.

Units: m, rad, s. Poses are rows [x, y, θ] with θ in (−π, π].
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from numbers import Integral

import numpy as np
from scipy.stats import norm, qmc

from course_pkg.geometry import circular_mean_pose, normalise_log_weights, squared_distance_to_segments
from course_pkg.planar import wrap_angle
from course_pkg.restaurant.world import Restaurant, load_restaurant
from course_pkg.validation import (as_float, as_float_array, in_open_interval, non_negative, positive,
                                   positive_int)


# --------------------------------------------------------------------------- sample size (Table I, line 16)

def _check_count(name: str, value) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, Integral):
        raise ValueError(f"{name} must be an integer, got {type(value).__name__}")
    if value < 0:
        raise ValueError(f"{name} must be non-negative, got {value}")
    return int(value)


def _kld_bound(k, epsilon: float, z: float) -> np.ndarray:
    """Table I line 16 for an integer array ``k`` (any shape); 1.0 where k ≤ 1. No checks."""
    k = np.asarray(k, dtype=float)
    df = np.maximum(k - 1.0, 1.0)  # k ≤ 1 is overwritten below; avoids 0/0
    a = 2.0 / (9.0 * df)
    mx = df / (2.0 * epsilon) * (1.0 - a + np.sqrt(a) * z) ** 3
    return np.where(k > 1, mx, 1.0)


def kld_sample_size(k, epsilon, delta) -> float:
    """The KLD sample size M_x (Table I, line 16; Fox 2003):

        M_x = (k−1)/(2ε) · {1 − 2/(9(k−1)) + sqrt(2/(9(k−1))) · z_{1−δ}}³

    the Wilson–Hilferty approximation of χ²_{k−1, 1−δ} / (2ε). If the true posterior is a
    discrete distribution over ``k`` (≥ 2) histogram bins and M_x samples are drawn from it, then with
    probability 1 − ``delta`` the Kullback–Leibler divergence between the sample-based (histogram)
    estimate and the true distribution is below ``epsilon`` (2 M · KL is asymptotically χ²_{k−1}).

    ``k``: number of occupied bins (non-negative int). ``epsilon`` > 0: the K-L bound, in nats
    (dimensionless). ``delta`` in (0, 1): the allowed probability of exceeding it; z_{1−δ} is the
    upper 1−δ quantile of the standard normal (``scipy.stats.norm.ppf(1 − δ)``, 2.326 for δ = 0.01).
    Returns M_x (particles, a float: the stopping rule M ≥ M_x with integer M means M ≥ ⌈M_x⌉).

    Convention: M_x = 1 for k ≤ 1 — Table I only updates M_x when k > 1, so with all particles in
    one bin the loop stops at M_min. (ROS amcl's ``pf_resample_limit`` returns M_max there instead.)
    Note: amcl passes its parameter ``kld_z`` (default 0.99) to this formula *as* z, not as 1 − δ,
    i.e. its default δ is 1 − Φ(0.99) ≈ 0.16, not 0.01.
    """
    k = _check_count("k", k)
    eps = positive("epsilon", epsilon)
    d = in_open_interval("delta", delta, 0.0, 1.0)
    return float(_kld_bound(k, eps, float(norm.ppf(1.0 - d))))


# --------------------------------------------------------------------------- KLD-sampling loop (Table I)

@lru_cache(maxsize=16)
def _z_quantile(delta: float) -> float:
    """z_{1−δ}, the upper 1−δ quantile of the standard normal (cached: ``norm.ppf`` costs ~1 ms)."""
    return float(norm.ppf(1.0 - delta))


def bin_keys(poses, bin_size) -> np.ndarray:
    """One int64 key per pose of ``poses`` (N, 3): the histogram bin (⌊x/b_x⌋, ⌊y/b_y⌋, ⌊θ/b_θ⌋) of
    ``bin_size`` (3,) = (m, m, rad), packed 21 bits per axis (|index| < 2²⁰). Shape (N,)."""
    p = as_float_array("poses", poses, (None, 3))
    b = as_float_array("bin_size", bin_size, (3,))
    if np.any(b <= 0):
        raise ValueError(f"bin_size must be positive, got {b}")
    return _bin_keys(p, b)


def _bin_keys(p: np.ndarray, b: np.ndarray) -> np.ndarray:
    idx = np.floor(p / b).astype(np.int64) + (1 << 20)  # offset: non-negative for packing
    return (idx[:, 0] << 42) | (idx[:, 1] << 21) | idx[:, 2]


@dataclass(frozen=True)
class KLDResample:
    """Result of one KLD-sampling loop: ``particles`` (M, 3) in draw order, ``parents`` (M,) the index
    of the drawn particle of the previous set, ``k`` occupied bins, ``m_x`` the last M_x (particles)."""

    particles: np.ndarray
    parents: np.ndarray
    k: int
    m_x: float

    @property
    def m(self) -> int:
        return len(self.particles)


def kld_resample(particles, weights, propagate, bin_size, epsilon, delta, min_particles, max_particles,
                 rng: np.random.Generator, batch: int = 256) -> KLDResample:
    """Table I lines 2–19 without the measurement: draw particles from ``particles`` (N, 3) with
    probability ∝ ``weights`` (N,), move each with ``propagate(states (B, 3), rng) -> (B, 3)`` (the
    motion model), count the occupied bins of ``bin_size`` (m, m, rad), and stop at the first M with

        M ≥ M_x(k)  and  M ≥ M_min,     or  M = M_max,

    M_x (:func:`kld_sample_size`) being recomputed whenever a particle lands in an empty bin.

    Draws come in batches (at least ``batch``, or as many as the current M_x still asks for); the rule is
    evaluated on every prefix of a batch, so the kept set is what the sequential loop keeps.
    """
    p = as_float_array("particles", particles, (None, 3))
    w = as_float_array("weights", weights, (len(p),))
    if len(p) == 0:
        raise ValueError("particles must not be empty")
    if np.any(w < 0) or not w.sum() > 0:
        raise ValueError("weights must be non-negative with a positive sum")
    if not callable(propagate):
        raise ValueError(f"propagate must be callable, got {type(propagate).__name__}")
    b = as_float_array("bin_size", bin_size, (3,))
    if np.any(b <= 0):
        raise ValueError(f"bin_size must be positive, got {b}")
    eps = positive("epsilon", epsilon)
    z = _z_quantile(in_open_interval("delta", delta, 0.0, 1.0))
    m_min = positive_int("min_particles", min_particles)
    m_max = positive_int("max_particles", max_particles)
    if m_max < m_min:
        raise ValueError(f"max_particles must be >= min_particles, got {m_max} < {m_min}")
    batch = positive_int("batch", batch)

    cdf = np.cumsum(w)
    cdf /= cdf[-1]
    occupied = np.empty(0, dtype=np.int64)  # sorted keys of the non-empty bins
    kept, parents = [], []
    m, k, m_x = 0, 0, 1.0
    while True:
        # as many as the bound still asks for, but never past M_max
        n = min(max(batch, m_min - m, math.ceil(m_x) - m), m_max - m)
        idx = np.minimum(np.searchsorted(cdf, rng.random(n), side="right"), len(p) - 1)
        new = np.asarray(propagate(p[idx], rng), dtype=float)
        if new.shape != (n, 3):
            raise ValueError(f"propagate must return shape ({n}, 3), got {new.shape}")
        keys = _bin_keys(new, b)
        # a draw opens a bin if its key is not occupied yet and it is the key's first draw in the batch
        uniq, first = np.unique(keys, return_index=True)
        pos = np.searchsorted(occupied, uniq)
        fresh = (pos == len(occupied)) | (occupied[np.minimum(pos, len(occupied) - 1)] != uniq) \
            if len(occupied) else np.ones(len(uniq), bool)
        opens = np.zeros(n, bool)
        opens[first[fresh]] = True
        k_pre = k + np.cumsum(opens)  # k after each draw of the batch
        m_pre = m + np.arange(1, n + 1)  # M after each draw
        mx_pre = _kld_bound(k_pre, eps, z)
        stop = ((m_pre >= mx_pre) & (m_pre >= m_min)) | (m_pre >= m_max)
        if stop.any():
            j = int(np.argmax(stop))
            kept.append(new[: j + 1])
            parents.append(idx[: j + 1])
            return KLDResample(np.concatenate(kept), np.concatenate(parents), int(k_pre[j]), float(mx_pre[j]))
        kept.append(new)
        parents.append(idx)
        occupied = np.union1d(occupied, uniq[fresh])
        m, k, m_x = m + n, int(k_pre[-1]), float(mx_pre[-1])


# --------------------------------------------------------------------------- motion model

def sample_motion_model_odometry(poses, odom_prev, odom_now, alpha, rng: np.random.Generator) -> np.ndarray:
    """Thrun et al. Table 5.6 (amcl's ``diff`` model): move every pose of ``poses`` (N, 3) by the
    odometry increment from ``odom_prev`` (3,) to ``odom_now`` (3,), decomposed as a turn δ_rot1,
    a straight line δ_trans (m) and a turn δ_rot2 (rad), each perturbed by zero-mean Gaussian noise:

        σ_rot1  = sqrt(α1 δ̃_rot1² + α2 δ_trans²)
        σ_trans = sqrt(α3 δ_trans² + α4 (δ̃_rot1² + δ̃_rot2²))
        σ_rot2  = sqrt(α1 δ̃_rot2² + α2 δ_trans²)

    with δ̃ = min(|δ|, π − |δ|) (amcl: driving backwards is not a half turn). ``alpha`` (4,) ≥ 0
    (rad²/rad², rad²/m², m²/m², m²/rad²). Returns new poses (N, 3), θ wrapped to (−π, π].
    """
    p = as_float_array("poses", poses, (None, 3))
    o0 = as_float_array("odom_prev", odom_prev, (3,))
    o1 = as_float_array("odom_now", odom_now, (3,))
    a = as_float_array("alpha", alpha, (4,))
    if np.any(a < 0):
        raise ValueError(f"alpha must be non-negative, got {a}")
    return _motion(p, o0, o1, a, rng)


def _motion(p, o0, o1, a, rng):
    dx, dy = o1[0] - o0[0], o1[1] - o0[1]
    trans = math.hypot(dx, dy)
    rot1 = float(wrap_angle(math.atan2(dy, dx) - o0[2])) if trans > 1e-6 else 0.0  # no heading from a spin
    rot2 = float(wrap_angle(o1[2] - o0[2] - rot1))
    r1, r2 = min(abs(rot1), math.pi - abs(rot1)), min(abs(rot2), math.pi - abs(rot2))
    s = np.sqrt([a[0] * r1 ** 2 + a[1] * trans ** 2,
                 a[2] * trans ** 2 + a[3] * (r1 ** 2 + r2 ** 2),
                 a[0] * r2 ** 2 + a[1] * trans ** 2])
    e = rng.standard_normal((len(p), 3)) * s
    h1 = rot1 - e[:, 0]
    tr = trans - e[:, 1]
    out = np.empty_like(p)
    out[:, 0] = p[:, 0] + tr * np.cos(p[:, 2] + h1)
    out[:, 1] = p[:, 1] + tr * np.sin(p[:, 2] + h1)
    out[:, 2] = wrap_angle(p[:, 2] + h1 + rot2 - e[:, 2])
    return out


# --------------------------------------------------------------------------- measurement model

class LikelihoodField:
    """Distance to the nearest wall surface on a grid (Thrun et al. §6.4; amcl's likelihood field).

    ``walls`` (W, 2, 2) m, centre lines of walls ``wall_radius`` (m) thick on each side; the grid of
    cell size ``resolution`` (m) covers the walls' bounding box plus ``margin`` (m). A point outside
    the grid is ``max_distance`` (m) from everything, as amcl's ``laser_likelihood_max_dist``.
    ``grid`` (nx, ny) m, cell (i, j) centred at ``origin`` + (i + ½, j + ½) · ``resolution``; ``flat``
    the same with a one-cell border of ``max_distance``, raveled (what :meth:`index` points into).
    """

    def __init__(self, walls, resolution: float = 0.05, wall_radius: float = 0.025, margin: float = 0.5,
                 max_distance: float = 2.0):
        w = as_float_array("walls", walls, (None, 2, 2))
        if len(w) == 0:
            raise ValueError("walls must not be empty")
        self.resolution = positive("resolution", resolution)
        self.max_distance = positive("max_distance", max_distance)
        r = non_negative("wall_radius", wall_radius)
        margin = non_negative("margin", margin)
        self.origin = w.reshape(-1, 2).min(axis=0) - margin
        top = w.reshape(-1, 2).max(axis=0) + margin
        self.shape = tuple(int(n) for n in np.ceil((top - self.origin) / self.resolution).astype(int))
        ix, iy = np.meshgrid(np.arange(self.shape[0]), np.arange(self.shape[1]), indexing="ij")
        centres = self.origin + (np.column_stack([ix.ravel(), iy.ravel()]) + 0.5) * self.resolution
        d = np.maximum(np.sqrt(squared_distance_to_segments(centres, w)) - r, 0.0)
        self.grid = np.minimum(d, self.max_distance).reshape(self.shape)  # (nx, ny), m
        # a border of max_distance cells: clipping an index into it is the off-grid case, no mask
        self.flat = np.pad(self.grid, 1, constant_values=self.max_distance).ravel()

    @classmethod
    def from_map(cls, occupancy_map, max_distance: float = 2.0) -> "LikelihoodField":
        """The field of a map_server map (:class:`~course_pkg.restaurant.map_server.OccupancyMap`):
        the distance of every cell to the nearest occupied cell by ``scipy.ndimage.
        distance_transform_edt`` (:func:`~course_pkg.restaurant.map_server.obstacle_distance`),
        capped at ``max_distance`` (m) — what ROS's amcl precomputes from the map it is given."""
        from course_pkg.restaurant.map_server import obstacle_distance

        self = cls.__new__(cls)
        self.resolution = float(occupancy_map.resolution)
        self.max_distance = positive("max_distance", max_distance)
        self.origin = np.array(occupancy_map.origin[:2], dtype=float)
        d = obstacle_distance(occupancy_map).T               # (nx, ny): this class indexes [x, y]
        self.shape = d.shape
        self.grid = np.minimum(d, self.max_distance)
        self.flat = np.pad(self.grid, 1, constant_values=self.max_distance).ravel()
        return self

    def distance(self, points) -> np.ndarray:
        """Distance (m) from ``points`` (..., 2) to the nearest wall surface (grid cell lookup): (...)."""
        pts = as_float_array("points", points)
        if pts.ndim < 1 or pts.shape[-1] != 2:
            raise ValueError(f"points must have shape (..., 2), got {pts.shape}")
        return self._lookup(pts)

    def _lookup(self, pts):
        return self.flat[self.index(pts[..., 0], pts[..., 1])]

    def index(self, x, y) -> np.ndarray:
        """Flat index into :attr:`flat` (the grid with its border, raveled) of the cells holding the
        points (``x``, ``y``) (arrays of one shape, m); off-grid points get a border cell. No checks."""
        inv = 1.0 / self.resolution
        # measured from the border's corner, so that everything left of / below the grid truncates
        # to a border index (≤ 0) and needs no mask
        ix = ((x - (self.origin[0] - self.resolution)) * inv).astype(np.intp)
        iy = ((y - (self.origin[1] - self.resolution)) * inv).astype(np.intp)
        np.clip(ix, 0, self.shape[0] + 1, out=ix)
        np.clip(iy, 0, self.shape[1] + 1, out=iy)
        ix *= self.shape[1] + 2
        ix += iy
        return ix


# --------------------------------------------------------------------------- the filter

@dataclass(frozen=True)
class KLDParams:
    """Parameters of :class:`KLDSamplingMCL`; names after ROS amcl's where it has one.

    * ``epsilon`` (amcl ``kld_err``, default 0.01 there; 0.05 here) K-L bound, nats; ``delta`` the
      probability of exceeding it (amcl's ``kld_z`` = 0.99 read as a quantile: δ = 0.01 here);
    * ``min_particles`` / ``max_particles`` (amcl's defaults: 100 / 5000);
    * ``bin_size`` histogram bins (m, m, rad), amcl's 0.5 m × 0.5 m × 10° halved in x, y;
    * ``alpha`` odometry noise (amcl ``odom_alpha1..4``; 0.2 there, 0.1 in Turtlebot3's launch file);
    * ``sigma_hit`` (m), ``z_hit``, ``z_rand`` likelihood-field mixture (amcl: 0.2 m, 0.95, 0.05);
      ``max_beams`` hit beams used per scan (amcl ``laser_max_beams``: 30); ``max_range`` (m) the
      laser's (LDS-01: 3.5 m);
    * ``max_free_beams`` max-range beams used per scan (0: ignore them, like amcl); a particle whose
      map puts a wall on such a beam's ray before ``max_range − free_margin`` (rays sampled every
      ``free_spacing`` m) gets a factor ``z_miss`` (the chance the laser misses a wall) per beam;
    * ``likelihood_exponent`` γ in (0, 1]: weights ∝ p(z | x)^γ, the usual correction for beams that
      are not independent (their errors share the pose's error), which otherwise makes p(z | x) so
      peaked that the global cloud collapses on the first few lucky particles. A wide σ_hit = 0.3 m
      with γ punishes a wall seen where the map has none more than a narrow σ_hit with a smaller
      γ of the same curvature, which is what tells the look-alike places apart; γ = 0.1 on the
      committed floor (the module docstring gives the failure counts);
    * ``resolution`` (m) of the likelihood-field grid; ``clearance`` (m) how far from every wall the
      uniform initial particles are (the robot's radius: 0.105 m for a Turtlebot3 Burger).
    """

    epsilon: float = 0.05
    delta: float = 0.01
    min_particles: int = 100
    max_particles: int = 5000
    bin_size: tuple = (0.25, 0.25, math.radians(10.0))
    alpha: tuple = (0.1, 0.1, 0.1, 0.1)
    sigma_hit: float = 0.3
    z_hit: float = 0.9
    z_rand: float = 0.1
    max_beams: int = 24
    max_free_beams: int = 24
    z_miss: float = 0.02
    free_spacing: float = 0.2
    free_margin: float = 0.2
    max_range: float = 3.5
    likelihood_exponent: float = 0.1
    resolution: float = 0.05
    clearance: float = 0.105

    def __post_init__(self):
        positive("epsilon", self.epsilon)
        in_open_interval("delta", self.delta, 0.0, 1.0)
        m_min = positive_int("min_particles", self.min_particles)
        if positive_int("max_particles", self.max_particles) < m_min:
            raise ValueError(f"max_particles must be >= min_particles, got {self.max_particles} < {m_min}")
        b = as_float_array("bin_size", self.bin_size, (3,))
        if np.any(b <= 0):
            raise ValueError(f"bin_size must be positive, got {b}")
        a = as_float_array("alpha", self.alpha, (4,))
        if np.any(a < 0):
            raise ValueError(f"alpha must be non-negative, got {a}")
        positive("sigma_hit", self.sigma_hit)
        zh, zr = non_negative("z_hit", self.z_hit), non_negative("z_rand", self.z_rand)
        if not zr > 0:
            raise ValueError(f"z_rand must be positive (it keeps every weight > 0), got {zr}")
        if abs(zh + zr - 1.0) > 1e-9:
            raise ValueError(f"z_hit + z_rand must be 1, got {zh} + {zr}")
        positive_int("max_beams", self.max_beams)
        if isinstance(self.max_free_beams, (bool, np.bool_)) or not isinstance(self.max_free_beams, Integral) \
                or self.max_free_beams < 0:
            raise ValueError(f"max_free_beams must be a non-negative integer, got {self.max_free_beams!r}")
        zm = as_float("z_miss", self.z_miss)
        if not 0 < zm <= 1:
            raise ValueError(f"z_miss must be in (0, 1], got {zm}")
        positive("free_spacing", self.free_spacing)
        non_negative("free_margin", self.free_margin)
        positive("max_range", self.max_range)
        g = as_float("likelihood_exponent", self.likelihood_exponent)
        if not 0 < g <= 1:
            raise ValueError(f"likelihood_exponent must be in (0, 1], got {g}")
        positive("resolution", self.resolution)
        non_negative("clearance", self.clearance)


@dataclass(frozen=True)
class KLDUpdate:
    """What one :meth:`KLDSamplingMCL.update` did: ``m`` particles drawn, ``k`` occupied bins, ``m_x``
    the final bound (particles), ``beams`` / ``free_beams`` the numbers of hit / max-range beams used."""

    m: int
    k: int
    m_x: float
    beams: int
    free_beams: int


class KLDSamplingMCL:
    """KLD-sampling Monte Carlo localization (Table I) of one robot on the restaurant floor.

    ``particles`` (M, 3) and normalised ``weights`` (M,) are the belief S_t; M varies per update.
    ``restaurant`` defaults to :func:`~course_pkg.restaurant.world.load_restaurant`; the likelihood
    field is computed from ``occupancy_map`` (default: the committed map_server map
    ``models/restaurant_map.yaml``, or the restaurant's walls rasterized at ``params.resolution``).
    """

    def __init__(self, params: KLDParams | None = None, *, rng: np.random.Generator,
                 restaurant: Restaurant | None = None, occupancy_map=None):
        self.params = KLDParams() if params is None else params
        if not isinstance(self.params, KLDParams):
            raise ValueError(f"params must be a KLDParams, got {type(self.params).__name__}")
        if not isinstance(rng, np.random.Generator):
            raise ValueError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
        self.rng = rng
        self.restaurant = load_restaurant() if restaurant is None else restaurant
        p = self.params
        if occupancy_map is None:
            from course_pkg.restaurant.map_server import RESOLUTION, rasterize, restaurant_map

            default = restaurant is None and p.resolution == RESOLUTION
            occupancy_map = restaurant_map() if default else rasterize(self.restaurant, p.resolution)
        self.map = occupancy_map
        self.field = LikelihoodField.from_map(occupancy_map)
        self._near_wall = self.field.flat < 0.5 * p.free_spacing  # cells where a ray counts as blocked
        # log(z_hit N(d; 0, σ_hit²) + z_rand / z_max) of every cell, once: a hit beam is one gather
        hit = p.z_hit * np.exp(-0.5 * (self.field.flat / p.sigma_hit) ** 2) / (math.sqrt(2 * math.pi) * p.sigma_hit)
        self._log_hit = np.log(hit + p.z_rand / p.max_range)
        self._alpha = np.asarray(p.alpha, dtype=float)
        self._bins = np.asarray(p.bin_size, dtype=float)
        self._lo = self.restaurant.walls.reshape(-1, 2).min(axis=0)
        self._hi = self.restaurant.walls.reshape(-1, 2).max(axis=0)
        self.initialize_global()

    # -- belief ---------------------------------------------------------------------------------
    def initialize_global(self, low_discrepancy: bool = True) -> None:
        """Global localization: M_max particles uniform over the free floor (inside the outer walls,
        at least ``clearance`` from every wall) × every heading; equal weights.

        ``low_discrepancy``: the poses are a scrambled Halton sequence in (x, y, θ) (uniform, but
        without the holes of independent draws, so the true pose always has particles near it —
        with 5000 particles on 110 m² × 2π a hole is what loses a global localization); ``False``:
        independent uniform draws."""
        p = self.params
        lo = np.append(self._lo, -np.pi)
        span = np.append(self._hi - self._lo, 2 * np.pi)
        if low_discrepancy:
            seq = qmc.Halton(d=3, scramble=True, seed=self.rng)
        got, need = [], p.max_particles
        while need > 0:  # rejection; the floor is most of the box, so one or two rounds
            u = seq.random(need + need // 4 + 16) if low_discrepancy else self.rng.random((need + need // 4 + 16, 3))
            x = lo + span * u
            x = x[self.field._lookup(x[:, :2]) >= p.clearance + 0.5 * p.resolution][:need]
            got.append(x)
            need -= len(x)
        self.particles = np.concatenate(got)
        self.particles[:, 2] = wrap_angle(self.particles[:, 2])
        self.weights = np.full(len(self.particles), 1.0 / len(self.particles))

    def initialize_pose(self, pose, std) -> None:
        """Pose tracking: M_max particles ~ N(``pose`` (3,), diag(``std`` (3,))²) (m, m, rad)."""
        mu = as_float_array("pose", pose, (3,))
        s = as_float_array("std", std, (3,))
        if np.any(s < 0):
            raise ValueError(f"std must be non-negative, got {s}")
        n = self.params.max_particles
        self.particles = mu + self.rng.standard_normal((n, 3)) * s
        self.particles[:, 2] = wrap_angle(self.particles[:, 2])
        self.weights = np.full(n, 1.0 / n)

    def on_floor(self, xy) -> np.ndarray:
        """True where a position of ``xy`` (N, 2) (m) is inside the outer walls and more than
        ``clearance``/2 from every wall (the robot's centre can be there): (N,) bool."""
        pts = as_float_array("xy", xy, (None, 2))
        inside = np.all((pts > self._lo) & (pts < self._hi), axis=1)
        return inside & (self.field._lookup(pts) > 0.5 * self.params.clearance)

    def occupied_bins(self) -> int:
        """k of the current set: the number of distinct histogram bins its particles occupy."""
        return int(len(np.unique(_bin_keys(self.particles, self._bins))))

    def estimate(self) -> np.ndarray:
        """The weighted mean pose [x, y, θ] (m, m, rad) of the belief, θ a circular mean. Shape (3,)."""
        return circular_mean_pose(self.particles, self.weights)

    # -- models ---------------------------------------------------------------------------------
    def log_likelihood(self, poses, ranges, angles) -> np.ndarray:
        """log p(z | x) for poses (N, 3) and a scan ``ranges`` (K,) (m) at ``angles`` (K,) (rad, robot
        frame): the likelihood field (Thrun et al. Table 6.3) for the beams that hit something, plus
        the negative information of the beams that did not. Returns (N,) (nats).

        Hits (0 < z_k < z_max; at most ``max_beams``, evenly spaced):

            log p_k = log( z_hit · N(d_k; 0, σ_hit²) + z_rand / z_max ),

        d_k the distance (m) from the end point x + z_k (cos(θ + φ_k), sin(θ + φ_k)) to the nearest wall.

        Misses (z_k ≥ z_max; at most ``max_free_beams``): the ray was free to z_max. Where the map puts
        a wall on it before z_max − ``free_margin`` (a point of the ray, sampled every
        ``free_spacing``, within ``free_spacing``/2 of a wall), log p_k = log ``z_miss`` (the chance the
        sensor misses a wall), else 0. Plain likelihood fields skip these beams; here they are what
        tells apart places of the dining room 3.5 m apart along its row of tables, which look alike
        within a 3.5 m range except that one sees the east wall where the other sees nothing.
        """
        P = as_float_array("poses", poses, (None, 3))
        r = as_float_array("ranges", ranges, (None,))
        a = as_float_array("angles", angles, (len(r),))
        return self._log_likelihood(P, *self._beams(r, a))

    def _beams(self, r, a):
        """(hit ranges, hit angles, miss angles), each subsampled evenly like amcl's beam step."""
        p = self.params

        def pick(idx, n):
            return idx if len(idx) <= n else idx[np.linspace(0, len(idx) - 1, n).round().astype(int)]

        hit = pick(np.flatnonzero((r < p.max_range) & (r > 0)), p.max_beams)
        miss = pick(np.flatnonzero(r >= p.max_range), p.max_free_beams)
        return r[hit], a[hit], a[miss]

    def _log_likelihood(self, P, r, a, a_miss):
        p = self.params
        out = np.zeros(len(P))
        if len(r):
            # end points x + z_k (cos(θ + φ_k), sin(θ + φ_k)) by the angle-sum rule: (N, K) products
            # instead of (N, K) sines and cosines
            c, s_ = np.cos(P[:, 2:3]), np.sin(P[:, 2:3])
            bx, by = r * np.cos(a), r * np.sin(a)                # the beams in the robot frame, (K,)
            x = P[:, 0:1] + (c * bx - s_ * by)
            y = P[:, 1:2] + (s_ * bx + c * by)
            # log p_k looked up in the field's precomputed table (amcl precomputes its field too)
            out += self._log_hit[self.field.index(x, y)].sum(axis=1)
        if len(a_miss) and p.max_range - p.free_margin > p.free_spacing:
            s = np.arange(p.free_spacing, p.max_range - p.free_margin, p.free_spacing)  # (S,) along the ray
            ang = P[:, 2:3] + a_miss[None, :]  # (N, F)
            x = P[:, 0, None, None] + np.cos(ang)[..., None] * s  # (N, F, S)
            y = P[:, 1, None, None] + np.sin(ang)[..., None] * s
            blocked = self._near_wall[self.field.index(x, y)].any(axis=-1)  # (N, F)
            out += math.log(p.z_miss) * blocked.sum(axis=1)
        return out

    # -- Table I --------------------------------------------------------------------------------
    def update(self, odom_prev, odom_now, ranges, angles) -> KLDUpdate:
        """One step of Table I: KLD-sample S_t from S_{t−1} moved by the odometry increment
        ``odom_prev`` (3,) → ``odom_now`` (3,) (odometry-frame poses, m, m, rad), then weigh by the scan
        ``ranges`` (K,) (m) at ``angles`` (K,) (rad, robot frame) with :meth:`log_likelihood`, tempered
        (γ = ``likelihood_exponent``), 0 off the floor (:meth:`on_floor`). Documented fallback: if every
        particle is off the floor the weights stay uniform (the filter is lost; Table I has no
        recovery — amcl's ``recovery_alpha_*`` random particles would be one)."""
        o0 = as_float_array("odom_prev", odom_prev, (3,))
        o1 = as_float_array("odom_now", odom_now, (3,))
        r = as_float_array("ranges", ranges, (None,))
        a = as_float_array("angles", angles, (len(r),))
        p = self.params
        res = kld_resample(self.particles, self.weights, lambda s, g: _motion(s, o0, o1, self._alpha, g),
                           self._bins, p.epsilon, p.delta, p.min_particles, p.max_particles, self.rng)
        rb, ab, am = self._beams(r, a)
        logw = p.likelihood_exponent * self._log_likelihood(res.particles, rb, ab, am)
        # the robot is on the floor: a particle outside it, or inside a wall, has weight 0
        logw = np.where(self.on_floor(res.particles[:, :2]), logw, -np.inf)
        if not np.isfinite(logw.max()):  # every particle off the floor: keep the prediction's weights
            logw = np.zeros(len(logw))
        self.particles, self.weights = res.particles, normalise_log_weights(logw)
        return KLDUpdate(res.m, res.k, res.m_x, len(rb), len(am))
