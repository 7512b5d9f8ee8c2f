"""Section III: global localization of one simulated Turtlebot3 with the KLD-sampling filter of
:mod:`~course_pkg.restaurant.kld` — the robot, its laser (:func:`lds_scan`), the loop it drives
(:data:`LOOP`) and the run (:func:`run_global_localization`). Units: m, rad, s.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from numbers import Integral

import numpy as np

from course_pkg.planar import ROBOT_GROUP, cast_rays, wrap_angle
from course_pkg.restaurant.kld import KLDParams, KLDSamplingMCL, _motion
from course_pkg.restaurant.world import load_restaurant
from course_pkg.validation import as_float_array, positive, positive_int


# --------------------------------------------------------------------------- the simulated robot

def lds_scan(space, pose, rng: np.random.Generator, beams: int = 360, max_range: float = 3.5,
             min_range: float = 0.12, group: int = ROBOT_GROUP) -> tuple[np.ndarray, np.ndarray]:
    """A Turtlebot3 LDS-01-like scan from ``pose`` (3,): ``beams`` ray casts over 360° against
    ``space`` (:func:`course_pkg.planar.cast_rays`), Gaussian range noise σ = 0.015 m + 1 % of the
    range (its data sheet: ±15 mm to 0.5 m, ±5 % to 3.5 m), clipped to [``min_range``, ``max_range``];
    a ray that hits nothing reads ``max_range``. Returns (ranges (beams,) m, angles (beams,) rad in the
    robot frame). ``group``: the scanning robot's own collision group (it does not see itself)."""
    x, y, th = as_float_array("pose", pose, (3,))
    n = positive_int("beams", beams)
    r_max = positive("max_range", max_range)
    r_min = positive("min_range", min_range)
    ang = np.arange(n) * (2 * np.pi / n)
    r = cast_rays(space, (x, y), th + ang, r_max, group)
    hit = r < r_max
    noisy = r + rng.standard_normal(n) * (0.015 + 0.01 * r)
    return np.where(hit, np.clip(noisy, r_min, r_max - 1e-9), r_max), ang


#: The loop the robot drives (m): lower corridor → doorway (5.6, 3.5) → dining room → doorway (2.8, 3.5) → back,
#: through the circle points of Fig. 8. Seen with a 3.5 m laser, the corridor (kitchen wall) and the
#: dining room (tables) break the floor's near-symmetries.
LOOP = np.array([[2.8, 1.75], [4.2, 2.66], [5.6, 2.66], [5.6, 4.34], [4.2, 4.34], [2.8, 4.34], [2.8, 2.66],
                 [2.8, 1.75]])


@dataclass(frozen=True)
class GlobalLocalizationRun:
    """One simulated global localization, T updates; row 0 is the initial uniform belief.

    ``time`` (T+1,) s; ``truth``, ``estimate`` (T+1, 3) poses; ``n_particles`` M (T+1,);
    ``n_bins`` k (T+1,); ``m_x`` (T+1,) the bound when sampling stopped (row 0: NaN);
    ``error`` (T+1,) m, |estimated − true position|; ``heading_error`` (T+1,) rad, |wrapped|;
    ``wall_time`` s of the whole run; ``params``; ``seed``."""

    time: np.ndarray
    truth: np.ndarray
    estimate: np.ndarray
    n_particles: np.ndarray
    n_bins: np.ndarray
    m_x: np.ndarray
    error: np.ndarray
    heading_error: np.ndarray
    wall_time: float
    params: KLDParams
    seed: int


def _drive(pose, goal, step, max_turn):
    """Odometry increment (rot1, trans) toward ``goal``: turn (at most ``max_turn``), then go ``step``."""
    dx, dy = goal[0] - pose[0], goal[1] - pose[1]
    err = float(wrap_angle(math.atan2(dy, dx) - pose[2]))
    rot = float(np.clip(err, -max_turn, max_turn))
    trans = min(step, math.hypot(dx, dy)) * max(math.cos(err - rot), 0.0)
    return rot, trans


def run_global_localization(seed: int = 0, steps: int = 90, params: KLDParams | None = None,
                            dt: float = 1.0, speed: float = 0.2, turn_rate: float = 0.35,
                            true_alpha=(0.02, 0.02, 0.02, 0.02), path=None) -> GlobalLocalizationRun:
    """Global localization of a simulated Turtlebot3 driving ``path`` (P, 2) m (default :data:`LOOP`,
    repeated) for ``steps`` updates of ``dt`` (s) at ``speed`` (m/s).

    Each step the robot turns toward its next waypoint (at most ``turn_rate · dt`` rad) and drives
    ``speed · dt``; its wheel odometry reports that commanded increment, while its true pose moves by
    :func:`sample_motion_model_odometry` with ``true_alpha`` (the same model, the robot's own slip).
    It steers on its true pose: the experiment is about the estimator, not about closing a loop on it.
    Then it scans (:func:`lds_scan`, 360 beams, 3.5 m) and the filter (:class:`KLDSamplingMCL` with
    ``params``, started with :meth:`~KLDSamplingMCL.initialize_global`) updates. ``seed`` seeds
    everything (``numpy.random.default_rng(seed)``).

    Measured with the defaults on the committed floor (90 steps, more than a loop): of seeds 0–49,
    49 runs end within 0.2 m; seed 14 converges on a wrong place and stays there (Table I has no
    recovery from a wrong convergence). On the floor as first drawn (12 m × 10 m, γ = 0.2): 198 of
    seeds 0–199; with independent instead of low-discrepancy initial particles, 3 of seeds 0–99
    failed instead of none.
    """
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, Integral) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    steps = positive_int("steps", steps)
    dt = positive("dt", dt)
    speed = positive("speed", speed)
    max_turn = positive("turn_rate", turn_rate) * dt
    ta = as_float_array("true_alpha", true_alpha, (4,))
    if np.any(ta < 0):
        raise ValueError(f"true_alpha must be non-negative, got {ta}")
    path = LOOP if path is None else as_float_array("path", path, (None, 2))
    if len(path) < 2:
        raise ValueError(f"path must have at least 2 waypoints, got {len(path)}")

    t0 = time.perf_counter()
    rng = np.random.default_rng(seed)
    world = load_restaurant()
    space = world.build_space()
    mcl = KLDSamplingMCL(params, rng=rng, restaurant=world)
    p = mcl.params
    d0 = path[1] - path[0]
    truth = np.array([path[0, 0], path[0, 1], math.atan2(d0[1], d0[0])])
    odom = truth.copy()  # odometry frame = world frame at the start (the filter does not know it)
    goal = 1

    T = steps + 1
    rec = {name: np.empty(T) for name in ("M", "k", "mx", "err", "herr")}
    tru, est = np.empty((T, 3)), np.empty((T, 3))

    def record(i, m, k, mx):
        e = mcl.estimate()
        tru[i], est[i] = truth, e
        rec["M"][i], rec["k"][i], rec["mx"][i] = m, k, mx
        rec["err"][i] = math.hypot(e[0] - truth[0], e[1] - truth[1])
        rec["herr"][i] = abs(float(wrap_angle(e[2] - truth[2])))

    record(0, len(mcl.particles), mcl.occupied_bins(), np.nan)
    for i in range(1, T):
        if math.hypot(*(path[goal] - truth[:2])) < 0.1:  # waypoint reached: next one, looping
            goal = goal + 1 if goal + 1 < len(path) else 1
        rot, trans = _drive(truth, path[goal], speed * dt, max_turn)
        odom_new = np.array([odom[0] + trans * math.cos(odom[2] + rot),
                             odom[1] + trans * math.sin(odom[2] + rot), float(wrap_angle(odom[2] + rot))])
        truth = _motion(truth[None], odom, odom_new, ta, rng)[0]
        ranges, angles = lds_scan(space, truth, rng, max_range=p.max_range)
        info = mcl.update(odom, odom_new, ranges, angles)
        odom = odom_new
        record(i, info.m, info.k, info.m_x)
    return GlobalLocalizationRun(time=np.arange(T) * dt, truth=tru, estimate=est,
                                 n_particles=rec["M"].astype(int), n_bins=rec["k"].astype(int), m_x=rec["mx"],
                                 error=rec["err"], heading_error=rec["herr"],
                                 wall_time=time.perf_counter() - t0, params=p, seed=int(seed))
