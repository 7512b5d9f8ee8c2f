"""Exercises of the tools chapter (notebook ``tools``): one real step of each library page.

* the two-link arm's kinematics (DART page), checked against the package's reference (itself tested
  against DART);
* a pymunk body stepped under a constant force (pymunk page), its reference tested against the
  closed form of Chipmunk's integrator;
* the characteristics of a mass-spring-damper's transfer function (python-control page), tested
  against the hand-derived values and python-control's own step response;
* the 4x4 pose of a chain of joints (meshcat page), tested against ``meshcat.transformations``,
  scipy's ``Rotation`` and DART's pose of the arm's hand;
* the shift between two images from ORB matches and Lowe's ratio test (OpenCV page), tested
  against the shift the images were made with;
* a simulator exercise: a PD joint-torque law with gravity compensation drives the DART arm to a
  target, scored on the final error, the overshoot and the peak torque.
"""

from __future__ import annotations

# The libraries the answers use are imported here, with the exercises, and not on the first call
# of a student's function: an import under the grader's call tracing takes many times longer
# (python-control's takes seconds), which would count against the function's time limit.
import control  # noqa: F401
import cv2  # noqa: F401
import numpy as np
import pymunk  # noqa: F401

from course_pkg.checker import Case, Exercise
from course_pkg.checker.simulation import Bound, Simulation
from course_pkg.tools import L1, L2, two_link_forward_kinematics, two_link_jacobian
from course_pkg.tools.bodies import pymunk_constant_force_motion
from course_pkg.tools.features import orb_ratio_shift, shifted_scene_pair
from course_pkg.tools.frames import chain_transform
from course_pkg.tools.joint_control import pd_gravity_torque, run_pd_reach, two_link_gravity_torque
from course_pkg.tools.modes import mass_spring_damper_characteristics


def _kinematics_cases(rng: np.random.Generator) -> list[Case]:
    cases = [
        Case((np.array([0.0, 0.0]), L1, L2), "edge: arm stretched along x"),
        Case((np.array([0.0, np.pi]), L1, L2), "edge: forearm folded back, θ2 = π"),
        Case((np.array([np.pi / 2, -np.pi / 2]), L1, L2), "edge: upper arm up, forearm level"),
        Case((np.array([-2.5, 4.0]), 0.3, 0.7), "angles beyond ±π"),
        Case((np.array([0.3, 0.2]), -0.5, 0.4), "bad input: negative l1 must raise ValueError"),
    ]
    for _ in range(6):
        theta = rng.uniform(-np.pi, np.pi, size=2)
        l1, l2 = rng.uniform(0.1, 1.0, size=2)
        cases.append(Case((theta, float(l1), float(l2)), "random angles and lengths"))
    return cases


def _pymunk_cases(rng: np.random.Generator) -> list[Case]:
    a = np.array
    g = a([0.0, -9.81])
    cases = [
        Case((1.0, a([0.0, 0.0]), a([1.0, 2.0]), a([0.0, 0.0]), a([0.0, 0.0]), 0.1, 10),
             "edge: no force, no gravity: uniform motion"),
        Case((0.5, a([1.0, 2.0]), a([0.3, -0.4]), a([2.0, 1.0]), g, 0.01, 0),
             "edge: n_steps = 0 leaves the state as it was"),
        Case((2.0, a([0.0, 10.0]), a([0.0, 0.0]), a([0.0, 0.0]), g, 0.01, 100),
             "free fall from rest for 1 s: pymunk moves before it accelerates"),
        Case((0.5, a([0.0, 0.0]), a([0.0, 0.0]), a([1.0, -0.5]), a([0.0, 0.0]), 1 / 60, 60),
             "a constant force, applied again before every step"),
        Case((3.0, a([-1.0, 0.5]), a([2.0, 5.0]), a([6.0, 0.0]), g, 1 / 240, 480),
             "a thrown body under gravity and a side force, 2 s at 240 Hz"),
        Case((-1.0, a([0.0, 0.0]), a([0.0, 0.0]), a([1.0, 0.0]), g, 0.01, 10),
             "bad input: negative mass must raise ValueError"),
        Case((1.0, a([0.0, 0.0]), a([0.0, 0.0]), a([1.0, 0.0]), g, 0.0, 10),
             "bad input: dt = 0 must raise ValueError"),
        Case((1.0, a([0.0, 0.0]), a([0.0, 0.0]), a([1.0, 0.0]), g, 0.01, 2.5),
             "bad input: a fractional n_steps must raise ValueError"),
        Case((1.0, a([0.0, 0.0, 0.0]), a([0.0, 0.0]), a([1.0, 0.0]), g, 0.01, 10),
             "bad input: a 3-D position must raise ValueError"),
    ]
    for _ in range(5):
        cases.append(Case((float(rng.uniform(0.1, 5.0)), rng.uniform(-5, 5, 2), rng.uniform(-3, 3, 2),
                           rng.uniform(-10, 10, 2), a([0.0, float(rng.choice([0.0, -9.81]))]),
                           float(rng.choice([1 / 60, 1 / 120, 0.01])), int(rng.integers(1, 200))),
                          "random body, force and step count"))
    return cases


def _transfer_cases(rng: np.random.Generator) -> list[Case]:
    wn = 2 * np.pi * 2.0
    cases = [
        Case((1.0, 0.0, 4.0), "edge: undamped (c = 0): poles on the imaginary axis, 100 % overshoot"),
        Case((1.0, 2.0, 1.0), "edge: critically damped (ζ = 1): a double pole, no overshoot"),
        Case((1.0, 5.0, 1.0), "overdamped (ζ = 2.5): two real poles, no overshoot"),
        Case((1.0, 2 * 0.05 * wn, wn**2), "the control page's 2 Hz mode, ζ = 0.05"),
        Case((2.0, 0.4, 50.0), "a lightly damped spring, m = 2 kg"),
        Case((0.0, 1.0, 1.0), "bad input: mass = 0 must raise ValueError"),
        Case((1.0, -0.1, 1.0), "bad input: negative damping must raise ValueError"),
        Case((1.0, 1.0, 0.0), "bad input: stiffness = 0 (no static gain) must raise ValueError"),
    ]
    for _ in range(6):
        m, k = float(rng.uniform(0.1, 10.0)), float(rng.uniform(1.0, 1000.0))
        zeta = float(rng.choice([rng.uniform(0.01, 0.9), rng.uniform(1.1, 3.0)]))
        cases.append(Case((m, 2 * zeta * np.sqrt(k * m), k), "random mass, stiffness and damping"))
    return cases


def _chain_cases(rng: np.random.Generator) -> list[Case]:
    a = np.array
    z = a([[0.0, 0.0, 1.0]])
    theta = a([0.7, -1.2])
    cases = [
        Case((z, a([0.0]), a([[0.3, -0.2, 0.5]])), "edge: one joint, no rotation: a pure translation"),
        Case((z, a([np.pi / 2]), a([[0.0, 0.0, 0.0]])), "edge: a quarter turn about z, no translation"),
        Case((a([[1.0, 1.0, 0.0]]), a([np.pi / 3]), a([[0.0, 0.0, 0.0]])),
             "rotation about a non-unit axis: normalise it"),
        Case((z, a([0.6]), a([[-0.3, 0.2, 0.15]])),
             "the meshcat page's box: translate, then rotate (the order matters)"),
        Case((np.repeat(z, 3, axis=0), a([theta[0], theta[1], 0.0]), a([[0.0, 0, 0], [L1, 0, 0], [L2, 0, 0]])),
             "the two-link arm's hand frame: shoulder, elbow, hand"),
        Case((a([[0.0, 0.0, 0.0]]), a([1.0]), a([[0.0, 0.0, 0.0]])), "bad input: a zero axis must raise ValueError"),
        Case((np.repeat(z, 2, axis=0), a([0.1, 0.2, 0.3]), np.zeros((2, 3))),
             "bad input: 3 angles for 2 axes must raise ValueError"),
        Case((a([[0.0, 1.0]]), a([0.1]), a([[0.0, 0.0, 0.0]])), "bad input: 2-D axes must raise ValueError"),
    ]
    for _ in range(5):
        n = int(rng.integers(2, 6))
        cases.append(Case((rng.normal(size=(n, 3)), rng.uniform(-np.pi, np.pi, n), rng.uniform(-1, 1, (n, 3))),
                          "random chain of 2 to 5 joints"))
    return cases


def _orb_cases(rng: np.random.Generator) -> list[Case]:
    scene = np.random.default_rng(20261221)         # the fixed scenes of the named cases
    blank = np.full((180, 240), 128, np.uint8)
    image, moved = shifted_scene_pair(scene, (12, 0))
    cases = [Case((image, moved), "edge: a shift along x only, 12 px")]
    for shift, noise, label in [((-9, 15), 0.0, "a diagonal shift"),
                                ((30, -25), 0.0, "a large shift, an eighth of the width"),
                                ((7, 11), 8.0, "a noisy moved image: the ratio test keeps the distinct matches")]:
        cases.append(Case(shifted_scene_pair(scene, shift, noise=noise), label))
    cases += [
        Case((image, moved[:, :200]), "bad input: images of different shapes must raise ValueError"),
        Case((blank, blank), "bad input: a blank image (no features) must raise ValueError"),
        Case((np.dstack([image] * 3), moved), "bad input: a colour image (H, W, 3) must raise ValueError"),
    ]
    for _ in range(3):
        shift = rng.integers(-35, 36, 2)
        shift[np.abs(shift) < 3] += 5                # no component near 0 or 1 px
        cases.append(Case(shifted_scene_pair(rng, shift, noise=float(rng.choice([0.0, 5.0]))),
                          "random scene and shift"))
    return cases


#: Joint gains of the simulator scenarios: (kp (N·m/rad), kd (N·m·s/rad)), one value per joint.
STIFF_GAINS = (np.array([60.0, 60.0]), np.array([12.0, 5.0]))
SOFT_GAINS = (np.array([30.0, 10.0]), np.array([8.0, 2.0]))


def _reach_cases(rng: np.random.Generator) -> list[Case]:
    down = np.array([-np.pi / 2, 0.0])
    cases = [
        Case((down, np.array([0.0, 0.0]), *STIFF_GAINS), "edge: from hanging down to level and stretched (most gravity)"),
        Case((down, np.array([np.pi / 6, np.pi / 2]), *STIFF_GAINS), "up and fold the elbow"),
        Case((np.array([0.0, 0.0]), np.array([-np.pi / 3, -np.pi / 2]), *SOFT_GAINS), "softer gains: level to low left"),
    ]
    for _ in range(2):              # each joint moves by 0.5 rad or more: up, the elbow either way
        start = down + rng.uniform(-0.5, 0.5, 2)
        move = np.array([rng.uniform(0.5, 2.0), rng.choice([-1.0, 1.0]) * rng.uniform(0.5, 1.5)])
        cases.append(Case((start, start + move, *STIFF_GAINS), "random start and target"))
    return cases


#: The bounds of a reach: at rest on the target, little overshoot, torques the URDF allows.
#: (The final error is the largest over the last 0.25 s; 200 N·m is the URDF's effort limit.)
REACH_BOUNDS = (Bound("final_error_rad", "<=", 0.01, "rad", "final joint error"),
                Bound("overshoot_rad", "<=", 0.15, "rad", "overshoot"),
                Bound("peak_torque_nm", "<=", 200.0, "N·m", "peak torque"))

EXERCISES = [
    Exercise(id="tools.forward_kinematics", function="forward_kinematics",
             reference=two_link_forward_kinematics, make_cases=_kinematics_cases, points=2.0,
             summary="hand position [x, y] of the planar two-link arm"),
    Exercise(id="tools.jacobian", function="jacobian", reference=two_link_jacobian,
             make_cases=_kinematics_cases, points=2.0,
             summary="the 2x2 Jacobian of the hand position"),
    Exercise(id="tools.pymunk_step", function="pymunk_step", reference=pymunk_constant_force_motion,
             make_cases=_pymunk_cases, points=2.0,
             summary="position and velocity of a pymunk body after n steps under a constant force"),
    Exercise(id="tools.transfer_function", function="transfer_function",
             reference=mass_spring_damper_characteristics, make_cases=_transfer_cases, points=2.0,
             summary="poles, ω_n, ζ, static gain and overshoot of a mass-spring-damper"),
    Exercise(id="tools.homogeneous_transform", function="homogeneous_transform", reference=chain_transform,
             make_cases=_chain_cases, points=2.0, summary="the 4x4 pose of a chain of joints (meshcat's convention)"),
    Exercise(id="tools.orb_match", function="orb_match", reference=orb_ratio_shift, make_cases=_orb_cases,
             points=2.0, rtol=0.0, atol=1.0,
             summary="the shift between two images (±1 px) and the number of ORB matches Lowe's ratio test keeps"),
    Exercise(id="tools.pd_torque", function="pd_torque", reference=pd_gravity_torque, make_cases=_reach_cases,
             points=3.0, summary="PD joint torques with gravity compensation, driving the DART arm to a target",
             simulation=Simulation(run=run_pd_reach, bounds=REACH_BOUNDS)),
]

#: Exercise notebooks of this chapter and the exercises each one grades.
NOTEBOOKS = {"tools": [e.id for e in EXERCISES]}

from course_pkg.checker import with_grading  # noqa: E402

EXERCISES = with_grading(EXERCISES, {
    # The gravity torque is half of the controller: calling the package's is its answer.
    "tools.pd_torque": dict(same_step=(two_link_gravity_torque,)),
    "tools.pymunk_step": dict(key_cases=("free fall", "constant force", "thrown")),
    "tools.homogeneous_transform": dict(key_cases=("non-unit axis", "order matters", "hand frame", "random chain")),
})

# What hint() says, first hint first: the idea, never the code.
HINTS = {
    "tools.forward_kinematics": (
        "The hand is the tip of two links laid end to end: the first at angle θ1 from the x axis, "
        "the second at θ1 + θ2 (θ2 is measured from the first link, not from x).",
        "Check your answer on the stretched arm (θ = 0 gives [l1 + l2, 0]) and the folded one "
        "(θ2 = π gives [l1 − l2, 0]); lengths that are not positive are bad input (ValueError).",
    ),
    "tools.jacobian": (
        "Column j of the Jacobian is how [x, y] changes when θj alone changes: differentiate each "
        "coordinate of the forward kinematics with respect to θ1, then θ2.",
        "θ1 moves both links, θ2 only the second: the second column contains l2 terms only. "
        "Compare with finite differences of your forward_kinematics at a few angles.",
    ),
    "tools.pymunk_step": (
        "Build the space as the pymunk page does (gravity, one dynamic body with a mass and a moment), "
        "then step it n times; pymunk clears a body's force after every step, so set it before each one.",
        "Chipmunk moves the body with its old velocity, then updates the velocity: after n steps "
        "x = x0 + n v0 dt + n(n − 1)/2 a dt², not ½ a t². Mass and dt must be positive, n a whole number.",
    ),
    "tools.transfer_function": (
        "m x'' + c x' + k x = F gives G(s) = 1/(m s² + c s + k): build it with control.tf and read its "
        "poles and its gain at s = 0.",
        "The poles are −ζω_n ± iω_n√(1 − ζ²): their product is ω_n², their sum −2ζω_n. The overshoot "
        "is 100·exp(−πζ/√(1 − ζ²)) % below ζ = 1 and 0 from ζ = 1 on.",
    ),
    "tools.homogeneous_transform": (
        "Each joint is [[R, p], [0, 1]] with R the rotation by the angle about the (normalised) axis "
        "(Rodrigues' formula) and p the translation; chain them by matrix products, base first.",
        "Within a joint the translation comes first: T = Trans(p)·Rot(u, q), as meshcat's "
        "translation_matrix(p) @ rotation_matrix(q, u). A zero axis is bad input (ValueError).",
    ),
    "tools.orb_match": (
        "Detect ORB keypoints and descriptors in both images, and for each descriptor of the first "
        "find its two nearest in the second (Hamming distance, knnMatch with k = 2).",
        "Keep a match only if its distance is strictly below 0.75 of the second best's (Lowe's ratio); "
        "return the median of p2 − p1 over the kept matches and how many were kept (fewer than 5: ValueError).",
    ),
    "tools.pd_torque": (
        "τ = Kp(θ* − θ) − Kd θ' + G(θ), joint by joint: the PD terms pull towards the target and damp "
        "the motion, G(θ) holds the arm up against gravity so nothing is left for the PD terms to fight.",
        "With gravity along −y and uniform rods (centres of mass at l/2, masses 2 kg and 1 kg): "
        "G1 = (m1 l1/2 + m2 l1) g cos θ1 + m2 (l2/2) g cos(θ1 + θ2), G2 = m2 (l2/2) g cos(θ1 + θ2).",
    ),
}

from course_pkg.checker import with_hints  # noqa: E402  (after EXERCISES, as the table names them)

EXERCISES = with_hints(EXERCISES, HINTS)
