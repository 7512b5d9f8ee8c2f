"""Section V: the robot drives the closed ~80 m route with the particle filter (or odometry alone)
in the loop, as in the paper's experiment; Table I is the error of the return pose.

Every control cycle (ΔT = 50 ms): the controller (Fig. 2) steers toward the next waypoint using the
*estimated* pose; the simulated robot (pymunk) moves with slip; its encoders (eq. 1) give an
odometry increment; the filter predicts (eq. 2). Every scan period (10 Hz) the scanner casts its
rays and the filter corrects and resamples. At the end the robot believes it is back at the start
pose; the error of the *true* pose against the start is what the paper measured (Table I).
"""

from __future__ import annotations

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


def run_route(method: str = "rsr", seed: int = 0, n_particles: int | None = None, world: World | None = None,
              max_time: float = 400.0, cloud_every: float = 0.0, use_alpha: bool = True,
              init_std=None, progress: bool = False) -> RouteResult:
    """Drive the route of ``world`` once.

    ``method``: a resampling scheme (the filter is in the loop), or ``"odometry"`` (dead reckoning
    alone steers the robot). ``seed`` fixes everything random (wheel radius errors, slip, scanner
    noise, the filter's draws): the robot's own randomness comes from a stream that does not depend
    on ``method``. ``cloud_every`` (s) > 0 stores particle snapshots for an animation.
    ``max_time`` (s) bounds the run; a run that times out reports ``finished=False``.
    ``init_std`` (m, m, rad) overrides the spread of the initial cloud around the start pose.
    ``use_alpha=False`` weighs with eq. (9) as printed (ρ only).
    """
    positive("max_time", max_time)
    world = world or load_world()
    params = TriOmniParams.from_model()
    scanner = LaserScanner.from_model()
    gains = PostureGains.from_model()
    rng_world = np.random.default_rng([seed, 0])
    rng_sensor = np.random.default_rng([seed, 1])
    rng_pf = np.random.default_rng([seed, 2])
    space = world.build_space()
    start = world.start.copy()
    robot = TriOmniRobot(space, params, start, rng_world)
    odo = Odometry(params, start)
    pf = None
    if method != "odometry":
        pf = ParticleFilter.from_model(world, scanner, method, rng_pf, start, n_particles=n_particles,
                                       use_alpha=use_alpha, init_std=init_std)
    follower = WaypointFollower(world.waypoints, gains)
    dt = params.control_period
    scan_every = max(1, int(round(1.0 / (scanner.scan_rate_hz * dt))))
    cloud_steps = int(round(cloud_every / dt)) if cloud_every > 0 else 0
    n_steps = int(max_time / dt)
    T, X, E, O, clouds, ctimes = [], [], [], [], [], []
    estimate = start.copy()
    corrections = fallbacks = 0
    last_scan = None
    bar = None
    if progress:
        from course_pkg.progress import progress
        bar = progress(total=n_steps, desc=f"route, {method}", leave=False)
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
    return RouteResult(method=method, seed=seed, time=np.array(T), true=np.array(X), estimate=np.array(E),
                       odometry=np.array(O), return_error=err, finished=follower.done, distance=distance,
                       corrections=corrections, fallbacks=fallbacks,
                       clouds=np.array(clouds) if clouds else np.zeros((0, 0, 3)), cloud_times=np.array(ctimes),
                       last_scan=last_scan)
