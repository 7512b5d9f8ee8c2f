"""Section V: the robot drives the closed ~80 m route with the particle filter (or odometry alone)
in the loop, as in the paper's experiment; Table I is the error of the return pose.

Every control cycle (ΔT = 50 ms): the controller (Fig. 2) steers toward the next waypoint using the
*estimated* pose; the simulated robot (pymunk) moves with slip; its encoders (eq. 1) give an
odometry increment; the filter predicts (eq. 2). Every scan period (10 Hz) the scanner casts its
rays and the filter corrects and resamples. At the end the robot believes it is back at the start
pose; the error of the *true* pose against the start is what the paper measured (Table I).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from course_pkg.localization.controller import PostureGains, WaypointFollower
from course_pkg.localization.lidar import LaserScanner
from course_pkg.localization.pf import ParticleFilter
from course_pkg.localization.robot import Odometry, TriOmniParams, TriOmniRobot, twist_to_wheel_speeds, wrap_angle
from course_pkg.localization.world import World, load_world
from course_pkg.validation import positive


@dataclass
class RouteResult:
    """One drive of the route. Trajectories (T, 3) sampled every control cycle: ``true``, ``estimate``
    (what the controller used), ``odometry`` (dead reckoning alone). ``clouds`` (S, M, 3) particle
    snapshots with their times ``cloud_times`` (s). ``return_error`` [x, y, θ] = true final pose −
    start pose (m, m, rad). ``corrections``: scans that corrected; ``fallbacks``: scans without lines."""

    method: str
    seed: int
    time: np.ndarray
    true: np.ndarray
    estimate: np.ndarray
    odometry: np.ndarray
    return_error: np.ndarray
    finished: bool
    distance: float
    corrections: int = 0
    fallbacks: int = 0
    clouds: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 3)))
    cloud_times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    last_scan: np.ndarray | None = None

    @property
    def position_error(self) -> float:
        """|return error| in the plane (m)."""
        return float(np.hypot(self.return_error[0], self.return_error[1]))

    @property
    def estimate_error(self) -> np.ndarray:
        """Estimate − truth along the route (T, 3), heading wrapped."""
        e = self.estimate - self.true
        e[:, 2] = wrap_angle(e[:, 2])
        return e


def run_route(method="rsr", seed: int = 0, n_particles: int | None = None, world: World | None = None,
              max_time: float = 400.0, cloud_every: float = 0.0, use_alpha: bool = True,
              init_std=None, progress: bool = False, init_offset=None) -> RouteResult:
    """Drive the route of ``world`` once.

    ``method``: a resampling scheme (the filter is in the loop): a name of
    :data:`~course_pkg.localization.resampling.METHODS` or a function ``f(weights, rng) -> indices``;
    or ``"odometry"`` (dead reckoning alone steers the robot). ``seed`` fixes everything random (wheel radius errors, slip, scanner
    noise, the filter's draws): the robot's own randomness comes from a stream that does not depend
    on ``method``. ``cloud_every`` (s) > 0 stores particle snapshots for an animation.
    ``max_time`` (s) bounds the run; a run that times out reports ``finished=False``.
    ``init_std`` (m, m, rad) overrides the spread of the initial cloud around the start pose.
    ``use_alpha=False`` weighs with eq. (9) as printed (ρ only). ``init_offset`` [x, y, θ] (m, m, rad)
    puts the centre of the initial cloud (and the first estimate) that far from the true start: the
    filter must find the robot.
    """
    positive("max_time", max_time)
    name = method if isinstance(method, str) else getattr(method, "__name__", "resampler")
    world = world or load_world()
    params = TriOmniParams.from_model()
    scanner = LaserScanner.from_model()
    gains = PostureGains.from_model()
    rng_world = np.random.default_rng([seed, 0])
    rng_sensor = np.random.default_rng([seed, 1])
    rng_pf = np.random.default_rng([seed, 2])
    space = world.build_space()
    start = world.start.copy()
    believed = start.copy()
    if init_offset is not None:
        believed = start + np.asarray(init_offset, dtype=float).reshape(3)
        believed[2] = wrap_angle(believed[2])
    robot = TriOmniRobot(space, params, start, rng_world)
    odo = Odometry(params, believed)
    pf = None
    if not (isinstance(method, str) and method == "odometry"):
        pf = ParticleFilter.from_model(world, scanner, method, rng_pf, believed, n_particles=n_particles,
                                       use_alpha=use_alpha, init_std=init_std)
    follower = WaypointFollower(world.waypoints, gains)
    dt = params.control_period
    scan_every = max(1, int(round(1.0 / (scanner.scan_rate_hz * dt))))
    cloud_steps = int(round(cloud_every / dt)) if cloud_every > 0 else 0
    n_steps = int(max_time / dt)
    T, X, E, O, clouds, ctimes = [], [], [], [], [], []
    estimate = believed.copy()
    corrections = fallbacks = 0
    last_scan = None
    bar = None
    if progress:
        from course_pkg.progress import progress
        bar = progress(total=n_steps, desc=f"route, {name}", leave=False)
    distance = 0.0
    prev = start[:2].copy()
    for step in range(n_steps):
        twist = follower.command(estimate)
        if follower.done:
            break
        pulses = robot.step(twist_to_wheel_speeds(twist, params))
        delta = odo.update(pulses)
        true = robot.pose
        distance += float(np.hypot(*(true[:2] - prev)))
        prev = true[:2].copy()
        if pf is None:
            estimate = odo.pose.copy()
        else:
            pf.predict(delta)
            if (step + 1) % scan_every == 0:
                ranges = scanner.scan(space, true, rng_sensor)
                last_scan = ranges
                info = pf.correct(ranges)
                corrections += info.corrected
                fallbacks += not info.corrected
            estimate = pf.estimate()
            if cloud_steps and step % cloud_steps == 0:
                clouds.append(pf.particles.copy())
                ctimes.append(step * dt)
        T.append((step + 1) * dt)
        X.append(true)
        E.append(estimate.copy())
        O.append(odo.pose.copy())
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    final = robot.pose
    err = final - start
    err[2] = wrap_angle(err[2])
    return RouteResult(method=name, seed=seed, time=np.array(T), true=np.array(X), estimate=np.array(E),
                       odometry=np.array(O), return_error=err, finished=follower.done, distance=distance,
                       corrections=corrections, fallbacks=fallbacks,
                       clouds=np.array(clouds) if clouds else np.zeros((0, 0, 3)), cloud_times=np.array(ctimes),
                       last_scan=last_scan)


def _checked_indices(value, n: int) -> np.ndarray:
    """The parent indices a student's resampler returned, as an int array (N,), or ValueError."""
    try:
        idx = np.asarray(value)
    except Exception as exc:                      # e.g. a ragged list
        raise ValueError(f"step returned {type(value).__name__}: expected {n} parent indices") from exc
    if idx.shape != (n,):
        raise ValueError(f"step returned an array of shape {idx.shape}: expected {n} parent indices, shape ({n},)")
    if idx.dtype.kind not in "iuf":
        raise ValueError(f"step returned an array of {idx.dtype}: expected integer parent indices")
    if idx.dtype.kind == "f" and not np.all(np.isfinite(idx) & (idx == np.round(idx))):
        raise ValueError("step returned non-integer values: expected integer parent indices in 0..N-1")
    if np.any((idx < 0) | (idx >= n)):
        raise ValueError(f"step returned indices outside 0..{n - 1}: expected parent indices in 0..N-1")
    return idx.astype(np.intp)


def run_resampler_route(resample_indices, seed: int, start, waypoints, init_offset, init_std,
                        n_particles: int = 100, max_time: float = 45.0) -> dict:
    """The chapter's filter on a leg of the route with ``resample_indices(weights, u) -> indices`` as
    its resampler: the closed-loop localisation error.

    ``start`` (3,) the true start pose; ``waypoints`` (K, 3) the leg; the filter's cloud starts
    ``init_offset`` (3,) away from the truth with spread ``init_std`` (3,) (m, m, rad). Each scan
    (5 Hz) the filter weighs its ``n_particles`` particles and calls ``resample_indices`` with the
    normalised weights (N,) and N uniforms ``u`` in [0, 1) drawn from the filter's generator; the
    N parent indices it returns (integers in 0..N−1, any order) are the resampled cloud. The
    controller steers with the filter's estimate, so a bad resampler steers the robot wrong.

    Returns ``rms_error_m`` (RMS over the leg of |estimated − true position|), ``final_error_m``
    (the same at the end), ``final_heading_error_rad``, ``finished`` (1.0 if the leg was driven to
    its end within ``max_time`` s) and ``trace`` (``time``, ``true``, ``estimate``, ``odometry``).
    """
    if not callable(resample_indices):
        raise ValueError("resample_indices must be a function (weights, u) -> parent indices")
    world = dataclasses.replace(load_world(), start=np.asarray(start, dtype=float).reshape(3),
                                waypoints=np.asarray(waypoints, dtype=float).reshape(-1, 3))

    def resampler(weights, rng):
        w = np.asarray(weights, dtype=float)
        u = rng.random(len(w))
        return _checked_indices(resample_indices(w.copy(), u), len(w))

    resampler.__name__ = getattr(resample_indices, "__name__", "resample_indices")
    r = run_route(resampler, seed=int(seed), n_particles=n_particles, world=world, max_time=max_time,
                  init_std=tuple(float(s) for s in init_std), init_offset=init_offset)
    err = r.estimate_error
    dist = np.hypot(err[:, 0], err[:, 1])
    return {"rms_error_m": float(np.sqrt(np.mean(dist ** 2))), "final_error_m": float(dist[-1]),
            "final_heading_error_rad": float(abs(err[-1, 2])), "finished": float(r.finished),
            "trace": {"time": r.time, "true": r.true, "estimate": r.estimate, "odometry": r.odometry}}
