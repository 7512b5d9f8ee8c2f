"""Section IV.1, Table III: the local planner, the Dynamic Window Approach (Fox, Burgard & Thrun
1997) as ROS ``base_local_planner`` / ``dwa_local_planner`` uses it.

Every control period ``dt`` (s), from the current velocity (v₀, ω₀):

1. the dynamic window (the velocities reachable in one period under the acceleration limits):

       v ∈ [max(v_min, v₀ − a_v·dt), min(v_max, v₀ + a_v·dt)]                         (DW.1)
       ω ∈ [max(−ω_max, ω₀ − a_ω·dt), min(ω_max, ω₀ + a_ω·dt)]                        (DW.2)

   is sampled on a ``vx_samples`` × ``vth_samples`` grid (end points included);
2. each sample (v, ω) is held for ``sim_time`` and rolled out with the unicycle model, in closed
   form (exact for constant v, ω):

       θ(t) = θ₀ + ω t,   [x, y](t) = [x₀, y₀] + v t · sinc(ωt/2) · [cos, sin](θ₀ + ωt/2)  (U)

   with sinc(u) = sin(u)/u, at t = h, 2h, …, sim_time (h = ``sim_step``);
3. a rollout whose robot disc (radius r) comes within ``safety_margin`` of a wall or of another
   robot's disc at any of its points is discarded; the others are scored (Table III, the lowest
   cost wins — the OCR's "highest score" is ROS's lowest cost):

       cost = path_distance_bias · d_path(p_end) + goal_distance_bias · d_goal(p_end)
              + occdist_scale · c_obs                                                  (T3)

   d_path (m): distance of the rollout's end point to the global path (the polyline); d_goal (m):
   distance of the end point to the local goal; c_obs: ROS's costmap inflation cost of the rollout's
   closest approach (the maximum along it), with clearance δ = (distance of the centre to the
   obstacle's surface) − r:

       c_obs = 252 · exp(−cost_scaling_factor · δ)   for δ + r ≤ inflation_radius, else 0  (C)

4. the lowest-cost sample is sent to the robot; repeat.

Units of the cost: ``dwa_local_planner`` multiplies path_distance_bias and goal_distance_bias by the
costmap resolution (its distances are counted in cells) and leaves occdist_scale alone (its
obstacle cost is the 0-254 costmap value). Distances here are in metres and c_obs is on the same
0-252 scale, so ROS's defaults (32, 24, 0.01) carry over unchanged: no rescaling.

Differences from ROS, by design: d_path and d_goal are Euclidean (ROS propagates a wavefront over
the costmap grid, which bends around obstacles); obstacles are exact segments and discs, not
costmap cells; the later ROS alignment / goal-front / oscillation costs are left out (Table III
does not have them).

A known limit of this greedy, end-point scoring: with path_distance_bias > goal_distance_bias the
planner stops in front of a robot standing on its global path and waits there (stepping off the
path costs more, 32 per m, than the progress it buys, 24 per m); it never touches it. In ROS's
navigation stack the global planner, replanning on a costmap that holds the other robot, supplies
a path around it. ``detour_path`` plays that part here for robots at known positions, and
``follow_path(..., replan=True)`` uses it.

Units: m, rad, s. Walls are segments (S, 2, 2) of half thickness ``wall_radius`` (0.025 m, as
``Restaurant.build_space`` makes them); other robots are discs (R, 2) of radius ``others_radius``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from course_pkg.geometry import distance_to_segments  # noqa: F401  (re-exported for the chapter's pages)
from course_pkg.geometry import squared_distance_to_segments as _seg_dist2
from course_pkg.planar import wrap_angle
# the path geometry lives in its own module; re-exported here, where the pages and tests look for it
from course_pkg.restaurant.path import (_clearance, _discs, _polyline_segments, _segments,  # noqa: F401
                                        clearance, detour_path, lookahead_goal, path_arclength, path_point,
                                        project_onto_path)
from course_pkg.validation import as_float, as_float_array, non_negative, positive, positive_int

#: ROS costmap values: the cost just outside the inscribed radius (INSCRIBED_INFLATED_OBSTACLE − 1).
MAX_INFLATED_COST = 252.0


@dataclass(frozen=True)
class DWAParams:
    """The local planner's numbers (SI units). Defaults: a Turtlebot3 Burger
    (``models/restaurant_world.json``: 0.22 m/s, 2.84 rad/s, radius 0.105 m; its ``acc_lim_x``
    2.5 m/s², ``acc_lim_theta`` 3.2 rad/s², ``sim_time`` 1.5 s, inflation radius 1.0 m and
    ``cost_scaling_factor`` 3.0 m⁻¹) and ``dwa_local_planner``'s default biases.

    ``max_speed``, ``min_speed`` (m/s; ``min_speed`` < 0 allows reversing), ``max_turn_rate``
    (rad/s), ``accel`` (m/s²), ``turn_accel`` (rad/s²), ``sim_time`` (s, rollout horizon),
    ``sim_step`` (s, rollout step; n_steps = round(sim_time / sim_step)), ``vx_samples``,
    ``vth_samples`` (grid of the window), ``path_distance_bias``, ``goal_distance_bias`` (per m),
    ``occdist_scale`` (per costmap unit), ``robot_radius`` (m), ``safety_margin`` (m, the clearance
    below which a rollout is discarded), ``inflation_radius`` (m), ``cost_scaling_factor`` (1/m).
    """

    max_speed: float = 0.22
    min_speed: float = 0.0
    max_turn_rate: float = 2.84
    accel: float = 2.5
    turn_accel: float = 3.2
    sim_time: float = 1.5
    sim_step: float = 0.1
    vx_samples: int = 20
    vth_samples: int = 21
    path_distance_bias: float = 32.0
    goal_distance_bias: float = 24.0
    occdist_scale: float = 0.01
    robot_radius: float = 0.105
    safety_margin: float = 0.05
    inflation_radius: float = 1.0
    cost_scaling_factor: float = 3.0

    def __post_init__(self):
        for name in ("max_speed", "max_turn_rate", "accel", "turn_accel", "sim_time", "sim_step",
                     "robot_radius", "inflation_radius"):
            positive(name, getattr(self, name))
        for name in ("path_distance_bias", "goal_distance_bias", "occdist_scale", "safety_margin",
                     "cost_scaling_factor"):
            non_negative(name, getattr(self, name))
        if not as_float("min_speed", self.min_speed) < self.max_speed:
            raise ValueError(f"min_speed must be below max_speed, got {self.min_speed} >= {self.max_speed}")
        if self.sim_step > self.sim_time:
            raise ValueError(f"sim_step must not exceed sim_time, got {self.sim_step} > {self.sim_time}")
        positive_int("vx_samples", self.vx_samples)
        positive_int("vth_samples", self.vth_samples)

    @property
    def n_steps(self) -> int:
        """Points per rollout: round(sim_time / sim_step)."""
        return max(1, int(round(self.sim_time / self.sim_step)))

    @classmethod
    def from_model(cls, **overrides) -> "DWAParams":
        """The robots' speed, turn rate and radius from ``models/restaurant_world.json``."""
        from course_pkg.restaurant.world import load_restaurant

        r = load_restaurant().data["robots"]
        d = dict(max_speed=r["max_speed"], max_turn_rate=r["max_turn_rate"], robot_radius=r["radius"])
        d.update(overrides)
        return cls(**d)


@dataclass(frozen=True)
class DWAEvaluation:
    """Everything one DWA step computed, for plotting and tests. n = vx_samples · vth_samples.

    ``window`` (v_lo, v_hi, ω_lo, ω_hi) (DW.1-2); ``samples`` (n, 2) [v, ω]; ``trajectories``
    (n, n_steps, 3) [x, y, θ] at t = h … sim_time (U); ``clearance`` (n,) m, the smallest of the
    rollout (robot surface to obstacle surface); ``admissible`` (n,) bool, clearance ≥
    safety_margin; ``path_cost``, ``goal_cost``, ``obstacle_cost`` (n,) the three weighted terms of
    (T3); ``cost`` (n,) their sum, +inf where not admissible; ``best`` the index of the chosen
    sample, or -1 when none is admissible; ``command`` (v, ω) sent to the robot.
    """

    window: tuple
    samples: np.ndarray
    trajectories: np.ndarray
    clearance: np.ndarray
    admissible: np.ndarray
    path_cost: np.ndarray
    goal_cost: np.ndarray
    obstacle_cost: np.ndarray
    cost: np.ndarray
    best: int
    command: tuple


@dataclass(frozen=True)
class FollowRun:
    """A ``follow_path`` run, K = number of control periods + 1.

    ``t`` (K,) s; ``pose`` (K, 3) [x, y, θ]; ``v`` (K, 2) [v, ω], the velocity held from t[k-1] to
    t[k] (``v[0]`` the initial velocity); ``reached`` whether the centre came within
    ``goal_tolerance`` of the path's end; ``t_reach`` the time it did (s; nan if never);
    ``min_clearance`` (m) the smallest clearance of the robot disc to walls and the other robots
    along the run (the unicycle's exact arcs, checked every ≤ 1 cm); ``path`` (Q, 2) the path that
    was followed (the given one, or its detour when ``replan``); ``fallbacks`` how many periods had
    no admissible sample (rotate in place).
    """

    t: np.ndarray
    pose: np.ndarray
    v: np.ndarray
    reached: bool
    t_reach: float
    min_clearance: float
    path: np.ndarray
    fallbacks: int


# ---------------------------------------------------------------------------------------------
# the obstacle cost


def inflation_cost(delta, params: DWAParams) -> np.ndarray:
    """ROS's costmap inflation cost (C) of a clearance δ (m): 252·exp(−κ δ) while δ + r ≤
    inflation_radius, 0 beyond; 253 (ROS's "inscribed") for δ < 0. κ = cost_scaling_factor.
    Shape of ``delta``."""
    _check_params(params)
    d = np.asarray(delta, dtype=float)
    c = MAX_INFLATED_COST * np.exp(-params.cost_scaling_factor * np.maximum(d, 0.0))
    c = np.where(d + params.robot_radius > params.inflation_radius, 0.0, c)
    return np.where(d < 0, MAX_INFLATED_COST + 1, c)


# ---------------------------------------------------------------------------------------------
# DWA


def dynamic_window(velocity, params: DWAParams, dt: float) -> tuple:
    """(DW.1-2): (v_lo, v_hi, ω_lo, ω_hi), the velocities reachable from ``velocity`` [v₀, ω₀]
    (m/s, rad/s) within one control period ``dt`` (s), intersected with the limits. A v₀ outside
    the limits (e.g. after changing them) is first clipped into them."""
    _check_params(params)
    v0, w0 = as_float_array("velocity", velocity, (2,))
    dt = positive("dt", dt)
    p = params
    v0 = min(max(v0, p.min_speed), p.max_speed)
    w0 = min(max(w0, -p.max_turn_rate), p.max_turn_rate)
    return (max(p.min_speed, v0 - p.accel * dt), min(p.max_speed, v0 + p.accel * dt),
            max(-p.max_turn_rate, w0 - p.turn_accel * dt), min(p.max_turn_rate, w0 + p.turn_accel * dt))


def sample_window(window: tuple, params: DWAParams) -> np.ndarray:
    """The window's ``vx_samples`` × ``vth_samples`` grid, end points included: (n, 2) [v, ω]."""
    v_lo, v_hi, w_lo, w_hi = window
    v = np.linspace(v_lo, v_hi, params.vx_samples) if v_hi > v_lo else np.array([v_lo])
    w = np.linspace(w_lo, w_hi, params.vth_samples) if w_hi > w_lo else np.array([w_lo])
    vv, ww = np.meshgrid(v, w, indexing="ij")
    return np.column_stack([vv.ravel(), ww.ravel()])


def rollout(pose, samples, sim_time: float, n_steps: int) -> np.ndarray:
    """Unicycle rollouts (U) of constant velocities ``samples`` (n, 2) [v, ω] from ``pose`` (3,)
    [x, y, θ]: shape (n, n_steps, 3) at t = k·sim_time/n_steps, k = 1 … n_steps. Exact (closed
    form), with θ not wrapped."""
    x0, y0, th0 = as_float_array("pose", pose, (3,))
    s = as_float_array("samples", samples, (None, 2))
    T = positive("sim_time", sim_time)
    m = positive_int("n_steps", n_steps)
    t = np.arange(1, m + 1) * (T / m)
    v, w = s[:, 0:1], s[:, 1:2]
    half = 0.5 * w * t                      # (n, m)
    chord = v * t * np.sinc(half / np.pi)   # np.sinc(x) = sin(πx)/(πx)
    mid = th0 + half
    out = np.empty((len(s), m, 3))
    out[..., 0] = x0 + chord * np.cos(mid)
    out[..., 1] = y0 + chord * np.sin(mid)
    out[..., 2] = th0 + 2.0 * half
    return out


def _check_params(params) -> None:
    if not isinstance(params, DWAParams):
        raise ValueError(f"params must be a DWAParams, got {type(params).__name__}")


def _check_common(pose, velocity, path, goal, walls, others, others_radius, params, dt, wall_radius):
    _check_params(params)
    others_radius = params.robot_radius if others_radius is None else others_radius
    pose = as_float_array("pose", pose, (3,))
    velocity = as_float_array("velocity", velocity, (2,))
    path = as_float_array("path", path, (None, 2))
    if len(path) == 0:
        raise ValueError("path must hold at least one point")
    goal = as_float_array("goal", goal, (2,))
    walls = _segments("walls", walls)
    others = _discs("others", others)
    others_radius = non_negative("others_radius", others_radius)
    dt = positive("dt", dt)
    wall_radius = non_negative("wall_radius", wall_radius)
    return pose, velocity, path, goal, walls, others, others_radius, dt, wall_radius


def dwa_evaluate(pose, velocity, path, goal, walls=None, others=None, params: DWAParams | None = None,
                 dt: float = 0.1, *, others_radius: float | None = None, wall_radius: float = 0.025) -> DWAEvaluation:
    """One DWA step, every sample kept (see the module docstring for DW.1-2, U, T3, C).

    ``pose`` (3,) [x, y, θ] (m, rad); ``velocity`` (2,) [v, ω] (m/s, rad/s) now; ``path`` (P, 2)
    the global path's waypoints; ``goal`` (2,) the local goal; ``walls`` (S, 2, 2) or None;
    ``others`` (R, 2) other robots' centres or None; ``params`` (default ``DWAParams()``); ``dt``
    (s) the control period the window is built over; ``others_radius`` (m) the other robots' radius
    (default: ``params.robot_radius``, robots of one kind); ``wall_radius`` (m) the walls' half
    thickness.

    Ties (turns in place all end where the robot stands, so (T3) cannot tell them apart) go to the
    end heading that points most nearly at the goal (Fox et al.'s heading term, used only here),
    then the smallest |ω|, then the largest v.
    When no sample is admissible the command is (0, ω): stop (at once, even if that is harder than
    ``accel`` allows) and turn in place toward the goal, ω = clip(Δθ/dt) into the ω window and
    ±max_turn_rate, Δθ the heading error to the goal; ``best`` is then -1.
    """
    params = DWAParams() if params is None else params
    pose, velocity, path, goal, walls, others, others_radius, dt, wall_radius = _check_common(
        pose, velocity, path, goal, walls, others, others_radius, params, dt, wall_radius)
    window = dynamic_window(velocity, params, dt)
    samples = sample_window(window, params)
    traj = rollout(pose, samples, params.sim_time, params.n_steps)
    n, m = traj.shape[:2]
    xy = traj[..., :2].reshape(-1, 2)
    clear = _clearance(xy, walls, others, others_radius, params.robot_radius, wall_radius).reshape(n, m).min(axis=1)
    admissible = clear >= params.safety_margin
    end = traj[:, -1, :2]
    d_path = np.sqrt(_seg_dist2(end, _polyline_segments(path)))
    d_goal = np.linalg.norm(end - goal, axis=1)
    path_cost = params.path_distance_bias * d_path
    goal_cost = params.goal_distance_bias * d_goal
    obstacle_cost = params.occdist_scale * inflation_cost(clear, params)
    cost = np.where(admissible, path_cost + goal_cost + obstacle_cost, np.inf)
    if admissible.any():
        tie = np.flatnonzero(cost <= cost.min() + 1e-9)      # e.g. every turn in place ends at the same point
        end_t = traj[tie, -1]
        heading_err = np.abs(wrap_angle(np.arctan2(goal[1] - end_t[:, 1], goal[0] - end_t[:, 0]) - end_t[:, 2]))
        best = int(tie[np.lexsort((-samples[tie, 0], np.abs(samples[tie, 1]), np.round(heading_err, 9)))[0]])
        command = (float(samples[best, 0]), float(samples[best, 1]))
    else:
        best = -1
        err = wrap_angle(np.arctan2(goal[1] - pose[1], goal[0] - pose[0]) - pose[2])
        w = np.clip(err / dt, -params.max_turn_rate, params.max_turn_rate)
        command = (0.0, float(np.clip(w, window[2], window[3])))
    return DWAEvaluation(window, samples, traj, clear, admissible, path_cost, goal_cost, obstacle_cost, cost,
                         best, command)


def dwa_command(pose, velocity, path, goal, walls=None, others=None, params: DWAParams | None = None,
                dt: float = 0.1, *, others_radius: float | None = None, wall_radius: float = 0.025) -> tuple:
    """The DWA command (v, ω) (m/s, rad/s): the admissible sample of the dynamic window of lowest
    cost (T3); (0, turn toward ``goal``) when none is admissible. Arguments as ``dwa_evaluate``."""
    return dwa_evaluate(pose, velocity, path, goal, walls, others, params, dt, others_radius=others_radius,
                        wall_radius=wall_radius).command


def unicycle_step(pose, v: float, w: float, dt: float) -> np.ndarray:
    """Pose (3,) after holding [v, ω] for ``dt`` from ``pose`` (3,) — (U), exact; θ wrapped."""
    p = rollout(pose, [[v, w]], dt, 1)[0, 0]
    p[2] = float(wrap_angle(p[2]))
    return p


def follow_path(start_pose, path, walls=None, others=None, params: DWAParams | None = None, dt: float = 0.1,
                max_time: float = 120.0, *, lookahead: float = 0.8, goal_tolerance: float = 0.1,
                start_velocity=(0.0, 0.0), replan: bool = False, pass_clearance: float = 0.25,
                others_radius: float | None = None, wall_radius: float = 0.025) -> FollowRun:
    """Drive a unicycle along the polyline ``path`` (P, 2) with DWA from ``start_pose`` (3,).

    Every ``dt`` (s): the local goal is the point ``lookahead`` (m) along the path beyond the
    robot's projection onto it (progress never runs backwards), ``dwa_command`` gives (v, ω), and
    the robot holds it for ``dt`` (U, exact; the command lies in the dynamic window, so it is
    reachable under the accelerations). Stops when the centre is within ``goal_tolerance`` (m) of
    the path's end, or at ``max_time`` (s). ``replan``: first reroute the path around ``others``
    with ``detour_path`` (ROS's global replanning; ``pass_clearance`` m beyond contact).
    Obstacles as in ``dwa_evaluate``; the robots in ``others`` stand still. ``start_velocity`` (2,)
    [v, ω] at t = 0.
    """
    params = DWAParams() if params is None else params
    _check_params(params)
    others_radius = params.robot_radius if others_radius is None else others_radius
    pose = as_float_array("start_pose", start_pose, (3,)).copy()
    vel = as_float_array("start_velocity", start_velocity, (2,))
    path = as_float_array("path", path, (None, 2))
    if len(path) < 1:
        raise ValueError("path must hold at least one point")
    walls = _segments("walls", walls)
    others = _discs("others", others)
    others_radius = non_negative("others_radius", others_radius)
    dt = positive("dt", dt)
    max_time = positive("max_time", max_time)
    lookahead = non_negative("lookahead", lookahead)
    tol = positive("goal_tolerance", goal_tolerance)
    wall_radius = non_negative("wall_radius", wall_radius)
    if replan and len(others):
        path = detour_path(path, others, others_radius, params.robot_radius, pass_clearance, walls, wall_radius)
    end = path[-1]
    n_max = int(np.ceil(max_time / dt))
    poses, vels = [pose.copy()], [vel.copy()]
    s, reached, t_reach, fallbacks = 0.0, False, np.nan, 0
    if np.linalg.norm(pose[:2] - end) <= tol:
        reached, t_reach = True, 0.0
    k = 0
    while not reached and k < n_max:
        goal, s = lookahead_goal(path, pose[:2], lookahead, s)
        ev = dwa_evaluate(pose, vel, path, goal, walls, others, params, dt, others_radius=others_radius,
                          wall_radius=wall_radius)
        fallbacks += ev.best < 0
        vel = np.array(ev.command)
        pose = unicycle_step(pose, vel[0], vel[1], dt)
        poses.append(pose.copy())
        vels.append(vel.copy())
        k += 1
        if np.linalg.norm(pose[:2] - end) <= tol:
            reached, t_reach = True, k * dt
    pose_arr, vel_arr = np.array(poses), np.array(vels)
    # clearance along the exact arcs, sampled every <= 1 cm
    sub = max(1, int(np.ceil(params.max_speed * dt / 0.01)))
    dense = [pose_arr[:1, :2]]
    for i in range(1, len(pose_arr)):
        dense.append(rollout(pose_arr[i - 1], vel_arr[i:i + 1], dt, sub)[0, :, :2])
    dense = np.vstack(dense)
    min_clear = float(_clearance(dense, walls, others, others_radius, params.robot_radius, wall_radius).min())
    return FollowRun(np.arange(len(pose_arr)) * dt, pose_arr, vel_arr, reached, float(t_reach), min_clear, path,
                     int(fallbacks))
