"""Section III and Fig. 7: the particle filter — prediction (eq. 2), weights (eq. 9), resampling.

One :meth:`ParticleFilter.update` is the paper's control cycle: move every particle by the
odometry increment plus noise (sampling p(s_t | u_t, s_{t−1}), eq. 2), extract lines from the scan
(ABD, IEPF, least squares), weigh each particle by how well the lines match the built-in map as that
particle would see it, resample, and estimate the pose as the particles' mean.

Documented fallback: when a scan yields no line (empty, every beam at max range, only clutter) the
correction step is skipped — weights and particles stay as predicted — and the cycle reports
``corrected=False``; the robot drives on dead reckoning until lines come back.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from course_pkg.geometry import circular_mean_pose, normalise_log_weights
from course_pkg.localization.features import (FeatureParams, LineFeatures, MatchParams, extract_lines,
                                              map_seen_from, match_log_likelihood, particle_weights_rho_alpha)
from course_pkg.localization.lidar import LaserScanner
from course_pkg.localization.resampling import get_resampler, systematic_indices
from course_pkg.localization.robot import compose, wrap_angle
from course_pkg.localization.world import World, load_params
from course_pkg.validation import as_float_array, non_negative, positive_int


@dataclass(frozen=True)
class MotionNoise:
    """Std of the prediction noise, growing with the odometry increment:
    σ_xy = trans_per_m·|δxy| + trans_floor (m), σ_θ = rot_per_rad·|δθ| + rot_per_m·|δxy| + rot_floor (rad)."""

    trans_per_m: float = 0.05
    rot_per_rad: float = 0.05
    rot_per_m: float = 0.02
    trans_floor: float = 0.002
    rot_floor: float = 0.002

    def __post_init__(self):
        for name in self.__dataclass_fields__:
            non_negative(name, getattr(self, name))


@dataclass
class UpdateInfo:
    """What one update did: ``corrected`` (False: fallback, no line), the lines, N_eff before resampling."""

    corrected: bool
    lines: LineFeatures | None = None
    n_eff: float = float("nan")


def sample_motion(particles, delta, noise: MotionNoise, rng: np.random.Generator) -> np.ndarray:
    """Eq. (2): each particle moved by the odometry increment ``delta`` [δx, δy, δθ] (body frame) plus
    Gaussian noise (:class:`MotionNoise`). ``particles`` (M, 3) → new array (M, 3)."""
    P = as_float_array("particles", particles, (None, 3))
    d = as_float_array("delta", delta, (3,))
    trans = np.hypot(d[0], d[1])
    s_xy = noise.trans_per_m * trans + noise.trans_floor
    s_th = noise.rot_per_rad * abs(d[2]) + noise.rot_per_m * trans + noise.rot_floor
    m = len(P)
    eps = rng.standard_normal((m, 3)) * np.array([s_xy, s_xy, s_th])
    return compose(P, d[None, :] + eps)


def pose_mean(particles, weights=None) -> np.ndarray:
    """Weighted mean pose [x, y, θ] of ``particles`` (M, 3); θ as a circular mean."""
    P = as_float_array("particles", particles, (None, 3))
    w = np.full(len(P), 1.0 / len(P)) if weights is None else np.asarray(weights, dtype=float)
    return circular_mean_pose(P, w)


@dataclass
class ParticleFilter:
    """Particle filter localization on a line map (Fig. 7).

    ``resample``: a method name (``multinomial``, ``stratified``, ``systematic``, ``residual``,
    ``rsr``) or a function ``f(weights, rng) -> indices``. ``use_alpha=False`` weighs with eq. (9)
    as printed (ρ only). Particles start around ``init_pose`` with std ``init_std`` (m, m, rad).
    """

    world: World
    scanner: LaserScanner
    n_particles: int
    resample: object
    rng: np.random.Generator
    init_pose: np.ndarray
    init_std: tuple = (0.05, 0.05, 0.02)
    motion: MotionNoise = field(default_factory=MotionNoise)
    features: FeatureParams = field(default_factory=FeatureParams)
    match: MatchParams = field(default_factory=MatchParams)
    use_alpha: bool = True

    def __post_init__(self):
        positive_int("n_particles", self.n_particles)
        self._resampler = get_resampler(self.resample)
        pose = as_float_array("init_pose", self.init_pose, (3,))
        std = as_float_array("init_std", self.init_std, (3,))
        if np.any(std < 0):
            raise ValueError(f"init_std must be non-negative, got {std}")
        self.particles = pose + self.rng.standard_normal((self.n_particles, 3)) * std
        self.particles[:, 2] = wrap_angle(self.particles[:, 2])
        self.weights = np.full(self.n_particles, 1.0 / self.n_particles)
        self._map_polar = self.world.map_polar()
        self._segments = self.world.walls
        self._angles = self.scanner.angles

    @classmethod
    def from_model(cls, world: World, scanner: LaserScanner, resample, rng, init_pose,
                   n_particles: int | None = None, name: str = "localization_robot.json", **kw) -> "ParticleFilter":
        """A filter with the parameters of ``models/<name>`` (key ``filter``)."""
        d = load_params(name)["filter"]
        return cls(world=world, scanner=scanner, n_particles=d["particles"] if n_particles is None else n_particles, resample=resample,
                   rng=rng, init_pose=init_pose, init_std=tuple(kw.pop("init_std", None) or d["init_std"]), motion=MotionNoise(**d["motion_noise"]),
                   features=FeatureParams.from_model(name),
                   match=MatchParams(range_var=d["range_var"], angle_var=d["angle_var"], gate_range=d["gate_range"],
                                     gate_angle=d["gate_angle"], overlap_margin=d["overlap_margin"]), **kw)

    def predict(self, delta) -> None:
        """Eq. (2): sample every particle's motion for the odometry increment ``delta`` (3,)."""
        self.particles = sample_motion(self.particles, delta, self.motion, self.rng)

    def _nearby_map(self) -> np.ndarray:
        """Indices of the map segments within scanner range (+1 m) of the cloud's mean position."""
        centre = self.particles[:, :2].mean(axis=0)
        a, b = self._segments[:, 0], self._segments[:, 1]
        ab = b - a
        t = np.clip(np.einsum("ij,ij->i", centre - a, ab) / np.einsum("ij,ij->i", ab, ab), 0, 1)
        dist = np.hypot(*(a + t[:, None] * ab - centre).T)
        return np.flatnonzero(dist < self.scanner.max_range + 1.0)

    def correct(self, ranges) -> UpdateInfo:
        """Weigh by the scan ``ranges`` (beams,) and resample; the fallback skips both if no line."""
        r = np.asarray(ranges, dtype=float)
        if r.size == 0:
            return UpdateInfo(corrected=False)
        if r.shape != self._angles.shape:
            raise ValueError(f"ranges must have shape ({self.scanner.beams},), got {r.shape}")
        lines = extract_lines(r, self._angles, self.scanner.range_noise_std, self.scanner.max_range, self.features)
        if len(lines) == 0:
            return UpdateInfo(corrected=False, lines=lines)
        near = self._nearby_map()
        logw = match_log_likelihood(lines, self.particles, self._segments[near], self._map_polar[near],
                                    self.match, self.use_alpha) + np.log(self.weights)
        w = normalise_log_weights(logw)
        n_eff = 1.0 / np.sum(w * w)
        idx = self._resampler(w, self.rng)
        self.particles = self.particles[idx]
        self.weights = np.full(self.n_particles, 1.0 / self.n_particles)
        return UpdateInfo(corrected=True, lines=lines, n_eff=float(n_eff))

    def update(self, delta, ranges=None) -> UpdateInfo:
        """One full cycle: predict with ``delta``, then correct with ``ranges`` (``None``: predict only)."""
        self.predict(delta)
        if ranges is None:
            return UpdateInfo(corrected=False)
        return self.correct(ranges)

    def estimate(self) -> np.ndarray:
        """The pose estimate [x, y, θ]: the weighted mean of the particles."""
        return pose_mean(self.particles, self.weights)


def particle_filter_step(particles, delta, noise, lines, map_lines, range_var, angle_var, u) -> np.ndarray:
    """One cycle of the filter with every random draw given: predict, weigh, resample (Fig. 7).

    * predict (eq. 2): s_m ← s_m ⊕ (``delta`` + ``noise``[m]) (:func:`~course_pkg.localization.robot.compose`,
      mid-cycle heading), ``particles`` (M, 3) [x, y, θ], ``delta`` (3,) the odometry increment
      [δx, δy, δθ] in the body frame, ``noise`` (M, 3) the sampled motion noise, same frame;
    * weigh (eq. 9 corrected): the observed line k, ``lines`` (K, 2) [ρ, α] in the robot frame,
      is matched to the map line k, ``map_lines`` (K, 2) [ρ, α] in the world frame; particle m sees
      it at (ρ_p, α_p) (:func:`~course_pkg.localization.features.map_seen_from`) and weighs
      Π_k N(Δρ; 0, ``range_var``) N(Δα; 0, ``angle_var``), Δα wrapped; K = 0: equal weights;
    * resample: systematic, offset ``u`` in [0, 1), points (k + u)/M on the cumulative weights.

    Returns the resampled particles (M, 3), each parent's copies in the order of the parents, θ
    wrapped to (−π, π].
    """
    P = as_float_array("particles", particles, (None, 3))
    if len(P) == 0:
        raise ValueError("particles must hold at least one particle, shape (M, 3)")
    d = as_float_array("delta", delta, (3,))
    eps = as_float_array("noise", noise, (len(P), 3))
    obs = as_float_array("lines", lines, (None, 2))
    mp = as_float_array("map_lines", map_lines, (len(obs), 2))
    pred = compose(P, d[None, :] + eps)
    rp, ap = map_seen_from(pred, mp)                                    # (M, K)
    w = particle_weights_rho_alpha(obs, np.stack([rp, ap], axis=-1), range_var, angle_var)
    return pred[systematic_indices(w, u)]
