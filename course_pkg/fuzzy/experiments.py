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

Control energy is Σ (u_R² + u_L²) T (V² s), the paper's "consume more control energy".
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from course_pkg.fuzzy.pid import PID
from course_pkg.fuzzy.robot import I90Robot, RobotParams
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


def paper_pid(limit: float = 12.0) -> PID:
    """The paper's gains, K_P = 5, K_I = 250, K_D = 5, read as V/m, V/(m s), V s/m."""
    return PID(kp=5.0, ki=250.0, kd=5.0, period=0.1, limit=limit)


class FuzzyLaw:
    """A :class:`SugenoController` as a control law ``(e, de) -> V``."""

    kind = "fuzzy"

    def __init__(self, controller: SugenoController):
        self.controller = controller

    def reset(self):
        pass

    def __call__(self, e: float, de: float) -> float:
        return float(self.controller(e, de))


def make_law(kind: str, job: str, **pid_gains):
    """A control law ``(e, de) -> u`` (V): ``kind`` "fuzzy" or "pid" (the paper's gains unless
    ``pid_gains`` give others), for ``job`` "target" or "line"."""
    if job not in ("target", "line"):
        raise ValueError(f"job must be 'target' or 'line', got {job!r}")
    if kind == "fuzzy":
        return FuzzyLaw(target_fuzzy() if job == "target" else line_fuzzy())
    if kind == "pid":
        limit = 12.0 if job == "target" else 3.0
        gains = {**{"kp": 5.0, "ki": 250.0, "kd": 5.0}, **pid_gains}
        return PID(period=0.1, limit=limit, **gains)
    raise ValueError(f"kind must be 'fuzzy' or 'pid', got {kind!r}")


@dataclass
class Run:
    """One experiment: time (K,), true poses (K, 3), voltages (K, 2) [right, left], the error the
    controller saw (K,), and the scores."""

    kind: str
    job: str
    t: np.ndarray
    pose: np.ndarray
    u: np.ndarray
    e_seen: np.ndarray
    tracking_error: float            # m
    energy: float                    # V² s
    collided: bool
    extra: dict = field(default_factory=dict)


def _board(x: float, half_width: float = 0.5) -> np.ndarray:
    return np.array([[[x, -half_width], [x, half_width]]])


def run_target(case: str, law, seed: int = 0, duration: float = 12.0, params: RobotParams | None = None) -> Run:
    """Drive up to the target of ``case`` (see :data:`TARGET_CASES`) with ``law``."""
    if case not in TARGET_CASES:
        raise ValueError(f"case must be one of {', '.join(TARGET_CASES)}, got {case!r}")
    c = TARGET_CASES[case]
    params = params or RobotParams.from_model()
    space = static_space(_board(c["object"] + BOARD_RADIUS), radius=BOARD_RADIUS)
    robot = I90Robot(space, (-params.length / 2, 0.0, 0.0), params, np.random.default_rng(seed))
    d_star = c["object"] - c["target"]
    law.reset()
    T = params.control_period
    steps = int(round(positive("duration", duration) / T))
    t, poses, us, es = [], [], [], []
    for k in range(steps):
        e = d_star - robot.ultrasonic("front")
        u = law(e, robot.speed)
        s = STRAIGHT_GAIN * (robot.travel[1] - robot.travel[0])
        ur, ul = (float(np.clip(x, -LIMIT, LIMIT)) for x in (u + s, u - s))   # what the motors receive
        t.append(k * T)
        poses.append(robot.pose)
        us.append((ur, ul))
        es.append(e)
        robot.step(ur, ul)
    final = robot.front_point
    u = np.array(us)
    return Run(law.kind, "target", np.array(t), np.array(poses), u, np.array(es), float(abs(final[0] - c["target"])),
               float(np.sum(u ** 2) * T), robot.collided,
               {"case": case, "final_front": final, "lateral": float(abs(final[1]))})


def run_line(law, seed: int = 0, params: RobotParams | None = None, base_voltage: float = LINE_BASE_VOLTAGE,
             max_time: float = 20.0) -> Run:
    """Track the line y = 0 for :data:`LINE` ["length"] m with steering law ``law``."""
    params = params or RobotParams.from_model()
    wall_y = LINE["wall_y"]
    space = static_space(np.array([[[-1.0, wall_y + BOARD_RADIUS], [LINE["length"] + 1.0, wall_y + BOARD_RADIUS]]]),
                         radius=BOARD_RADIUS)
    robot = I90Robot(space, (0.0, 0.0, 0.0), params, np.random.default_rng(seed))
    law.reset()
    T = params.control_period
    t, poses, us, es = [], [], [], []
    k = 0
    heading = 0.0                                   # the start heading is known
    while robot.pose[0] < LINE["length"] and k * T < max_time:
        y_seen = wall_y - params.width / 2 - robot.ultrasonic("left")
        dv = law(y_seen, robot.speed * np.sin(heading))
        u = tuple(float(np.clip(x, -LIMIT, LIMIT)) for x in (base_voltage + dv, base_voltage - dv))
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
               float(np.sqrt(np.mean(pose[:, 1] ** 2))), float(np.sum(u ** 2) * T), robot.collided)


#: The grid the PID is tuned on ("fine-tuned by a try-and-error method"): K_P (V/m), K_I (V/(m s)),
#: K_D (V s/m), per job. Conditional-integration anti-windup on, which the paper's PID lacks.
TUNING_GRID = {
    "target": {"kp": (10.0, 20.0, 40.0, 80.0, 160.0), "ki": (0.0, 4.0, 16.0, 64.0, 256.0), "kd": (0.0, 10.0, 20.0, 40.0, 80.0, 160.0, 320.0)},
    "line": {"kp": (10.0, 20.0, 40.0, 80.0, 160.0), "ki": (0.0, 4.0, 16.0, 64.0, 256.0), "kd": (0.0, 10.0, 20.0, 40.0, 80.0, 160.0, 320.0)},
}
#: A collision counts as this much tracking error (m) while tuning.
COLLISION_PENALTY = 1.0
#: While tuning, each V² s of control energy costs as much as this much tracking error (m): a hand
#: tuner rejects gains that chatter between the supply rails on the ranger's noise, and so does this.
ENERGY_WEIGHT = 1e-5


def tuned_pid_score(job: str, kp: float, ki: float, kd: float, seed: int = 0) -> float:
    """What the tuning minimises (m): the mean target error over cases 1-3, or the line's RMS
    lateral error, plus :data:`ENERGY_WEIGHT` × the control energy (a collision adds
    :data:`COLLISION_PENALTY`)."""
    def law():
        return PID(kp, ki, kd, period=0.1, limit=12.0 if job == "target" else 3.0, anti_windup=True)
    if job == "target":
        runs = [run_target(c, law(), seed) for c in TARGET_CASES]
        return float(np.mean([r.tracking_error + ENERGY_WEIGHT * r.energy + COLLISION_PENALTY * r.collided
                              for r in runs]))
    if job == "line":
        r = run_line(law(), seed)
        return r.tracking_error + ENERGY_WEIGHT * r.energy + COLLISION_PENALTY * r.collided
    raise ValueError(f"job must be 'target' or 'line', got {job!r}")


def tune_pid(job: str, grid: dict | None = None, seed: int = 0) -> tuple[dict, float]:
    """The best gains on ``grid`` (default :data:`TUNING_GRID` [job]) and their score (m)."""
    g = grid or TUNING_GRID[job]
    best, best_score = None, np.inf
    for kp in g["kp"]:
        for ki in g["ki"]:
            for kd in g["kd"]:
                s = tuned_pid_score(job, kp, ki, kd, seed)
                if s < best_score:
                    best, best_score = {"kp": kp, "ki": ki, "kd": kd}, s
    return best, float(best_score)
