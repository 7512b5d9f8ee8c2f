"""Section IV: the experiments — tracking a straight line (Table III) and a target position in front
of an object (Tables IV-VI), with the fuzzy controller and with the PID.

Both controllers see the same thing: the displacement error e (m, position minus reference) from an
ultrasonic ranger, and its rate de, the "velocity error" of Fig. 4, from the wheel encoders (a
difference of two noisy ranges divided by T would be mostly noise: 3 mm of ranger noise is 4 cm/s
of rate); both output a voltage; both run at T = 0.1 s (the I90 streams its sensors at 10 Hz).

* **Target** (cases 1-3): an object (a 1 m wide board) stands across the x axis at x_obj; the robot
  starts with its front bumper at x = 0 and must stop with it at x_target = x_obj − d*. The front
  ranger reads d, so e = d* − d, and both wheels get the same voltage. Tracking error: |x_front −
  x_target| at the end of the run (cm), from the true pose; de = ẋ, the mean of the two wheels'
  encoder speeds: the distance the controller controls
  (the sideways drift of the front, a few millimetres to 2 cm, is kept as ``extra["lateral"]``). Both wheels get the controller's
  voltage, balanced by the encoders so that the robot keeps straight (u_R,L = V ± K_s (s_L − s_R),
  s the wheels' travelled distances): the same for both controllers.
* **Line** (Table III): the path is y = 0 for 2 m; a wall runs parallel to it at y = 0.6 m and the
  left ranger gives the lateral position, e = y, and the encoders its rate, de = v sin θ̂ (θ̂ the
  heading integrated from the encoders, eq. 3). The wheels get V0 ± ΔV with ΔV from the controller
  (a second controller of the same kind, scaled to the steering job). Tracking error: the RMS of
  the true y over the run (cm). The motors' 4 % left/right mismatch is the disturbance.

The paper's PID (:func:`paper_pid`) is two wheel-speed loops (section III.B: the PIDs "control the
velocity"): a target run sets both wheels' reference by the outer distance law
:func:`target_speed_reference`, a line run sets v_0 ± Δv by the outer path law
:func:`line_speed_references`; both laws' gains follow from the speed loop (:func:`outer_gains`).
The position-to-voltage reading of the same gains is kind "pid_position"; "pid_tuned" is a
position-to-voltage PID with anti-windup tuned on held-out seeds (:func:`tune_pid`).

Control energy is Σ (u_R² + u_L²) T (V² s), the paper's "consume more control energy".
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from course_pkg.fuzzy.pid import (DUTY_PERCENT_VOLTS, PAPER_GAINS, PID, SpeedLoopPID, bandwidth_rad_s,
                                  speed_loop)
from course_pkg.fuzzy.robot import I90Robot, RobotParams, motor_speed_target
from course_pkg.fuzzy.sugeno import SugenoController
from course_pkg.planar import static_space
from course_pkg.validation import positive

#: Tables IV-VI: object x, target x (m), and the paper's tracking errors (cm): fuzzy, PID.
TARGET_CASES = {
    "case1": {"object": 2.00, "target": 1.80, "paper": (0.6107, 6.1984), "table": "table4"},
    "case2": {"object": 3.40, "target": 0.95, "paper": (0.5704, 6.9999), "table": "table5"},
    "case3": {"object": 2.10, "target": 1.98, "paper": (1.6954, 8.6238), "table": "table6"},
}
#: Table III: the straight line (m) and the paper's tracking errors (cm): fuzzy, PID.
LINE = {"length": 2.0, "wall_y": 0.6, "paper": (1.2715, 8.8298), "table": "table3"}
#: Base voltage of the line run (V): about 0.36 m/s.
LINE_BASE_VOLTAGE = 6.0
#: K_s (V/m): the encoder balance that keeps the target runs straight.
STRAIGHT_GAIN = 40.0
#: Half thickness of the object and the wall (m).
BOARD_RADIUS = 0.01
#: The motors' supply (V): the voltages applied (and counted in the energy) are clipped to it.
LIMIT = 12.0


def target_fuzzy() -> SugenoController:
    """The fuzzy controller for target tracking: sets over ±0.2 m and ±0.4 m/s, singletons ±12 V."""
    return SugenoController(e_range=0.20, de_range=0.40, outputs=(-12.0, -6.0, 0.0, 6.0, 12.0))


def line_fuzzy() -> SugenoController:
    """The fuzzy steering controller for the line: sets over ±0.05 m and ±0.10 m/s, ΔV ±3 V."""
    return SugenoController(e_range=0.05, de_range=0.10, outputs=(-3.0, -1.5, 0.0, 1.5, 3.0))


def paper_pid() -> SpeedLoopPID:
    """The paper's PID as section III.B describes it: two wheel-speed loops with K_P 5, K_I 250,
    K_D 5 on a command in percent of the 12 V supply (:class:`~course_pkg.fuzzy.pid.SpeedLoopPID`),
    under the outer laws :func:`target_speed_reference` and :func:`line_speed_references`."""
    return SpeedLoopPID()


def position_pid_paper_gains(limit: float = 12.0) -> PID:
    """The other reading of the paper's gains: one PID from the displacement error (m) straight to
    the voltage (V/m, V/(m s), V s/m). Its linear loop is unstable (:doc:`pid` page); kept to show
    what that reading gives."""
    return PID(kp=PAPER_GAINS["kp"], ki=PAPER_GAINS["ki"], kd=PAPER_GAINS["kd"], period=0.1, limit=limit)


@lru_cache(maxsize=4)
def outer_gains(params: RobotParams | None = None) -> dict:
    """The outer laws' gains, derived from the nominal robot's speed loop (the designer knows the
    model, not each seed's mismatch): its −3 dB bandwidth ω_b (rad/s, python-control) and an
    outer loop four times slower, ω_o = ω_b / 4, so that the wheels follow their references.

    * target: v_ref = clip(−K_o e, ±v_max), K_o = ω_o (1/s), v_max the speed at
      :data:`LINE_BASE_VOLTAGE` (m/s);
    * line: Δv = −(b/2)(k_y y + k_θ θ̂), which makes the lateral dynamics ÿ + k_θ ẏ + v_0 k_y y = 0
      (ẏ = v_0 θ, θ̇ = 2Δv/b): k_θ = 2ζω_o, k_y = ω_o² / v_0, ζ = 1/√2.
    """
    p = params or RobotParams.from_model()
    loop = speed_loop(DUTY_PERCENT_VOLTS, p.motor_gain, p.motor_time_constant, p.control_period)
    wb = bandwidth_rad_s(loop)
    wo = wb / 4
    v0 = float(motor_speed_target(LINE_BASE_VOLTAGE, p))
    return {"bandwidth": wb, "ko": wo, "vmax": v0, "v0": v0, "k_theta": 2 * wo / np.sqrt(2),
            "k_y": wo ** 2 / v0}


def target_speed_reference(e: float, gains: dict) -> float:
    """Outer target law (m/s): v_ref = clip(−K_o e, ±v_max), ``e`` = d* − d (m), the same error
    the fuzzy controller sees (negative while the robot is short of its target)."""
    return float(np.clip(-gains["ko"] * e, -gains["vmax"], gains["vmax"]))


def line_speed_references(y: float, heading: float, gains: dict, wheel_base: float) -> np.ndarray:
    """Outer line law: wheel speed references (2,) [right, left] (m/s), v_0 ± Δv with
    Δv = −(b/2)(k_y y + k_θ θ̂) (:func:`outer_gains`); ``y`` (m), ``heading`` θ̂ (rad)."""
    dv = -0.5 * wheel_base * (gains["k_y"] * y + gains["k_theta"] * heading)
    return np.array([gains["v0"] + dv, gains["v0"] - dv])


class FuzzyLaw:
    """A :class:`SugenoController` as a control law ``(e, de) -> V``."""

    kind = "fuzzy"
    structure = "voltage"

    def __init__(self, controller: SugenoController):
        self.controller = controller

    def reset(self):
        pass

    def __call__(self, e: float, de: float) -> float:
        return float(self.controller(e, de))


#: The controllers of the chapter: the fuzzy one, the paper's PID (speed loops), the paper's gains
#: read as a position-to-voltage PID, and a position-to-voltage PID tuned for our robot.
KINDS = ("fuzzy", "pid", "pid_position", "pid_tuned")


def make_law(kind: str, job: str, **pid_gains):
    """A control law for ``job`` "target" or "line": ``kind`` one of :data:`KINDS`;
    "pid_tuned" needs ``pid_gains`` (kp, ki, kd) and runs with anti-windup. Voltage laws are
    ``(e, de) -> u`` (V); the speed-loop PID (``structure == "speed"``) has ``voltages``."""
    if job not in ("target", "line"):
        raise ValueError(f"job must be 'target' or 'line', got {job!r}")
    limit = 12.0 if job == "target" else 3.0
    if kind == "fuzzy":
        return FuzzyLaw(target_fuzzy() if job == "target" else line_fuzzy())
    if kind == "pid":
        return paper_pid()
    if kind == "pid_position":
        law = position_pid_paper_gains(limit)
        law.kind = "pid_position"
        return law
    if kind == "pid_tuned":
        if set(pid_gains) != {"kp", "ki", "kd"}:
            raise ValueError("pid_gains: kind 'pid_tuned' needs kp, ki and kd")
        law = PID(period=0.1, limit=limit, anti_windup=True, **pid_gains)
        law.kind = "pid_tuned"
        return law
    raise ValueError(f"kind must be one of {', '.join(KINDS)}, got {kind!r}")


@dataclass
class Run:
    """One experiment: time (K,), true poses (K, 3), voltages (K, 2) [right, left], the error the
    controller saw (K,), and the scores. ``overshoot`` (m): how far the front bumper went past the
    target (target runs), the peak |y| (line runs)."""

    kind: str
    job: str
    t: np.ndarray
    pose: np.ndarray
    u: np.ndarray
    e_seen: np.ndarray
    tracking_error: float            # m
    energy: float                    # V² s
    collided: bool
    overshoot: float = 0.0           # m
    extra: dict = field(default_factory=dict)


def _board(x: float, half_width: float = 0.5) -> np.ndarray:
    return np.array([[[x, -half_width], [x, half_width]]])


def run_target(case: str, law, seed: int = 0, duration: float = 12.0, params: RobotParams | None = None) -> Run:
    """Drive up to the target of ``case`` (see :data:`TARGET_CASES`) with ``law`` (a voltage law,
    or the speed-loop PID under :func:`target_speed_reference`)."""
    if case not in TARGET_CASES:
        raise ValueError(f"case must be one of {', '.join(TARGET_CASES)}, got {case!r}")
    c = TARGET_CASES[case]
    params = params or RobotParams.from_model()
    space = static_space(_board(c["object"] + BOARD_RADIUS), radius=BOARD_RADIUS)
    robot = I90Robot(space, (-params.length / 2, 0.0, 0.0), params, np.random.default_rng(seed))
    d_star = c["object"] - c["target"]
    law.reset()
    speed_loops = getattr(law, "structure", "voltage") == "speed"
    outer = outer_gains() if speed_loops else None
    T = params.control_period
    steps = int(round(positive("duration", duration) / T))
    t, poses, us, es, front = [], [], [], [], []
    for k in range(steps):
        e = d_star - robot.ultrasonic("front")
        if speed_loops:
            # the paper's two speed loops, nothing more: no balance term (the integrators hold
            # the wheels' speeds equal, not their travel)
            ur, ul = law.voltages(target_speed_reference(e, outer), robot.encoder_speed)
        else:
            u = law(e, robot.speed)
            s = STRAIGHT_GAIN * (robot.travel[1] - robot.travel[0])
            ur, ul = u + s, u - s
        ur, ul = (float(np.clip(x, -LIMIT, LIMIT)) for x in (ur, ul))    # what the motors receive
        t.append(k * T)
        poses.append(robot.pose)
        us.append((ur, ul))
        es.append(e)
        robot.step(ur, ul)
        front.append(robot.front_point[0])
    final = robot.front_point
    u = np.array(us)
    return Run(law.kind, "target", np.array(t), np.array(poses), u, np.array(es), float(abs(final[0] - c["target"])),
               float(np.sum(u ** 2) * T), robot.collided, float(max(0.0, max(front) - c["target"])),
               {"case": case, "final_front": final, "lateral": float(abs(final[1]))})


def run_line(law, seed: int = 0, params: RobotParams | None = None, base_voltage: float = LINE_BASE_VOLTAGE,
             max_time: float = 20.0) -> Run:
    """Track the line y = 0 for :data:`LINE` ["length"] m with steering law ``law`` (a voltage
    law giving ΔV, or the speed-loop PID under :func:`line_speed_references`)."""
    params = params or RobotParams.from_model()
    wall_y = LINE["wall_y"]
    space = static_space(np.array([[[-1.0, wall_y + BOARD_RADIUS], [LINE["length"] + 1.0, wall_y + BOARD_RADIUS]]]),
                         radius=BOARD_RADIUS)
    robot = I90Robot(space, (0.0, 0.0, 0.0), params, np.random.default_rng(seed))
    law.reset()
    speed_loops = getattr(law, "structure", "voltage") == "speed"
    outer = outer_gains() if speed_loops else None
    T = params.control_period
    t, poses, us, es = [], [], [], []
    k = 0
    heading = 0.0                                   # the start heading is known
    while robot.pose[0] < LINE["length"] and k * T < max_time:
        y_seen = wall_y - params.width / 2 - robot.ultrasonic("left")
        if speed_loops:
            v_ref = line_speed_references(y_seen, heading, outer, params.wheel_base)
            u = law.voltages(v_ref, robot.encoder_speed)
        else:
            dv = law(y_seen, robot.speed * np.sin(heading))
            u = (base_voltage + dv, base_voltage - dv)
        u = tuple(float(np.clip(x, -LIMIT, LIMIT)) for x in u)
        t.append(k * T)
        poses.append(robot.pose)
        us.append(u)
        es.append(y_seen)
        travel = robot.travel.copy()
        robot.step(*u)
        step = robot.travel - travel
        heading += (step[0] - step[1]) / params.wheel_base          # eq. (3), from the encoders
        k += 1
    pose = np.array(poses)
    u = np.array(us)
    return Run(law.kind, "line", np.array(t), pose, u, np.array(es),
               float(np.sqrt(np.mean(pose[:, 1] ** 2))), float(np.sum(u ** 2) * T), robot.collided,
               float(np.max(np.abs(pose[:, 1]))))


#: Range of the drawn left/right motor mismatch of the Monte Carlo seeds.
MISMATCH_RANGE = 0.05


def seed_params(seed: int) -> RobotParams:
    """The robot of Monte Carlo seed ``seed``: seed 0 nominal, others with a motor mismatch drawn
    from U(−5 %, 5 %); the seed also seeds the sensor noise of its runs."""
    if seed == 0:
        return RobotParams.from_model()
    m = np.random.default_rng([seed, 7]).uniform(-MISMATCH_RANGE, MISMATCH_RANGE)
    return RobotParams.from_model(motor_gain_mismatch=float(m))


#: The grid the PID is tuned on ("fine-tuned by a try-and-error method"): K_P (V/m), K_I (V/(m s)),
#: K_D (V s/m), per job. Conditional-integration anti-windup on, which the paper's PID lacks.
TUNING_GRID = {
    "target": {"kp": (10.0, 20.0, 40.0, 80.0, 160.0), "ki": (0.0, 4.0, 16.0, 64.0),
               "kd": (10.0, 20.0, 40.0, 80.0, 160.0, 320.0)},
    "line": {"kp": (10.0, 20.0, 40.0, 80.0, 160.0), "ki": (0.0, 4.0, 16.0, 64.0),
             "kd": (10.0, 20.0, 40.0, 80.0, 160.0, 320.0)},
}
#: The smaller grid of quick mode (the results page).
QUICK_TUNING_GRID = {job: {"kp": (20.0, 40.0, 80.0), "ki": (0.0, 4.0, 16.0), "kd": (20.0, 80.0, 160.0)}
                     for job in ("target", "line")}
#: Held-out seeds the PID is tuned on; the Monte Carlo reports on seeds 0..N−1, which never
#: include them.
TUNING_SEEDS = (1001, 1002, 1003)
#: A collision counts as this much error (m) while tuning.
COLLISION_PENALTY = 1.0
#: While tuning, each V² s of control energy costs as much as this much error (m): a hand tuner
#: rejects gains that chatter between the supply rails on the ranger's noise, and so does this.
ENERGY_WEIGHT = 1e-5


def run_job(job: str, law, seed: int, case: str | None = None) -> Run:
    """One run of ``job`` ("line", or "target" with ``case``) on the robot of ``seed``."""
    if job == "line":
        return run_line(law, seed, seed_params(seed))
    if job == "target":
        return run_target(case, law, seed, params=seed_params(seed))
    raise ValueError(f"job must be 'target' or 'line', got {job!r}")


def tuned_pid_score(job: str, kp: float, ki: float, kd: float, seeds=TUNING_SEEDS) -> float:
    """What the tuning minimises (m), averaged over ``seeds`` (and cases 1-3 for "target"): the
    tracking error + the overshoot (past the target; the peak |y| on the line) +
    :data:`COLLISION_PENALTY` per collision + :data:`ENERGY_WEIGHT` × the control energy."""
    if job not in ("target", "line"):
        raise ValueError(f"job must be 'target' or 'line', got {job!r}")
    cases = list(TARGET_CASES) if job == "target" else [None]
    scores = []
    for seed in seeds:
        for case in cases:
            r = run_job(job, make_law("pid_tuned", job, kp=kp, ki=ki, kd=kd), seed, case)
            scores.append(r.tracking_error + r.overshoot + COLLISION_PENALTY * r.collided
                          + ENERGY_WEIGHT * r.energy)
    return float(np.mean(scores))


def _score_star(args):
    return tuned_pid_score(*args)


def tune_pid(job: str, grid: dict | None = None, seeds=TUNING_SEEDS, executor=None) -> tuple[dict, float]:
    """The best gains on ``grid`` (default :data:`TUNING_GRID` [job]) over the held-out ``seeds``,
    and their score (m). ``executor`` (a ``concurrent.futures.Executor``) spreads the grid."""
    g = grid or TUNING_GRID[job]
    points = [(kp, ki, kd) for kp in g["kp"] for ki in g["ki"] for kd in g["kd"]]
    args = [(job, kp, ki, kd, tuple(seeds)) for kp, ki, kd in points]
    scores = list(executor.map(_score_star, args)) if executor is not None else [_score_star(a) for a in args]
    i = int(np.argmin(scores))
    return dict(zip(("kp", "ki", "kd"), points[i])), float(scores[i])
