"""``python -m course_pkg reproduce vision``: the recognition, the pose, the sweep and the pick-up.

The paper prints no table: its experiments are Figs. 18–19 (the bracket found, the bracket picked
up). These rows are ours, measured over generated scenes with exact ground truth
(:mod:`course_pkg.vision.scenes`): 60 scenes with the bracket and 30 without (quick: 12 and 6),
each with its own background photograph, light, blur, noise and JPEG quality; 10 waist sweeps
(quick: 2). All rows are ``check`` rows (properties of ours that could fail).

* ``detect.success_rate`` — the share of bracket scenes where :func:`detect_bracket` finds all four
  marks, each within 3 px of the truth; ≥ 0.90.
* ``detect.false_positive_rate`` — the share of scenes *without* the bracket where it says found; 0.
* ``detect.corner_error_px_p95`` — the 95th percentile of |centroid − true mark centre| over the
  found scenes' marks; ≤ 1 px.
* ``pose.holding_point_error_mm_p95`` — the 95th percentile of |holding point − truth| (robot frame,
  depth from one plane fitted to the bracket's face) over the located scenes; ≤ 3 mm.
* ``sweep.stop_angle_error_deg_max`` — the largest |stop angle − true stop angle| of the sweeps; ≤ 0.5°.
* ``ik.*``, ``pickup.*`` — the arms (:mod:`course_pkg.vision.pickup`) on the located scenes.
"""

from __future__ import annotations

import math

import numpy as np

from course_pkg import report
from course_pkg.progress import progress
from course_pkg.vision import detect, scenes, sweep

N_SCENES, N_EMPTY, N_SWEEPS = 60, 30, 10
N_SCENES_QUICK, N_EMPTY_QUICK, N_SWEEPS_QUICK = 12, 6, 2
#: A found mark further than this from the truth counts as a wrong detection.
CORRECT_PX = 3.0
SEED_SCENES, SEED_EMPTY, SEED_SWEEP = 10, 11, 12

CRITERIA = {
    "detect.success_rate": report.at_least(0.90, "of the scenes with the bracket"),
    "detect.false_positive_rate": report.equals(0.0),
    "detect.corner_error_px_p95": report.at_most(1.0, "px"),
    "pose.holding_point_error_mm_p95": report.at_most(3.0, "mm"),
    "sweep.stop_angle_error_deg_max": report.at_most(0.5, "deg"),
}
WRONG = {
    "detect.success_rate": (0.77, "ORB limited to 1000 features per frame (measured for the issue)"),
    "detect.false_positive_rate": (0.5, "no floor on the RANSAC support (any 4 matches make a bracket)"),
    "detect.corner_error_px_p95": (2.5, "marks taken where the homography puts them, without the "
                                        "HSV mask and the moments"),
    "pose.holding_point_error_mm_p95": (15.0, "holding points at the marks on the top surface "
                                              "(eq. 23 without z_offset: the tabs' centres are 15 mm up)"),
    "sweep.stop_angle_error_deg_max": (3.0, "stop at the first frame that finds the bracket (one "
                                            "3° search step) without squaring the bottom edge"),
}


def evaluate(scene_list, method: str = "face") -> list[dict]:
    """Detection and location on each scene: one dict per scene (truth, what was found, errors)."""
    out = []
    for s in progress(scene_list, desc="detect", unit="scene"):
        det = detect.detect_bracket(s.image)
        rec = dict(scene=s, detection=det, found=det.found, reason=det.reason, correct=False,
                   corner_error_px=None, location=None, holding_error_mm=None)
        if det.found and s.has_bracket:
            err = np.linalg.norm(det.corners_px - s.marks_px, axis=1)
            rec["corner_error_px"] = err
            rec["correct"] = bool(np.all(err < CORRECT_PX))
            loc = detect.locate_bracket(det, s.depth, s.waist_angle, method)
            rec["location"] = loc
            if loc.found:
                rec["holding_error_mm"] = 1000 * np.linalg.norm(loc.holding_robot - s.holding_robot, axis=1)
        out.append(rec)
    return out


def run_sweeps(n: int, seed: int = SEED_SWEEP, keep_frames: bool = False) -> list[sweep.SweepResult]:
    """``n`` seeded waist sweeps: bracket 30–45° to one side (alternating), the waist starting at 0."""
    results = []
    for i in progress(range(n), desc="sweep", unit="sweep"):
        rng = np.random.default_rng([seed, i])
        azimuth = math.radians(rng.uniform(30, 45)) * (1 if i % 2 == 0 else -1)
        T = sweep.sweep_pose(rng, azimuth)
        results.append(sweep.run_sweep(T, rng, conditions=scenes.random_conditions(rng), keep_frames=keep_frames))
    return results


def arm_scenes(evaluated: list[dict]) -> list[dict]:
    """The scenes the arms are given: truth pose, detected marks (None when not located), waist."""
    out = []
    for r in evaluated:
        s, loc = r["scene"], r["location"]
        if not s.has_bracket:
            continue
        out.append(dict(T_robot_bracket=s.T_robot_bracket, waist_angle=s.waist_angle,
                        detected_marks_robot=loc.marks_robot if (loc is not None and loc.found) else None))
    return out


def perception_rows(evaluated: list[dict], empty: list[dict], sweeps: list) -> list[report.ReproRow]:
    """The five perception rows from evaluated scenes, empty scenes and sweeps."""
    c = CRITERIA
    n = len(evaluated)
    success = sum(r["correct"] for r in evaluated) / n
    fp = sum(r["found"] for r in empty) / len(empty)
    corner = np.concatenate([r["corner_error_px"] for r in evaluated if r["correct"]])
    hold = np.concatenate([r["holding_error_mm"] for r in evaluated if r["correct"] and r["holding_error_mm"] is not None])
    stop = max(s.error_deg if s.stopped else math.inf for s in sweeps)
    return [
        report.make_row("detect.success_rate", "check", f"bracket found, 4 marks within {CORRECT_PX:g} px ({n} scenes)",
                        "fraction", None, success, c["detect.success_rate"]),
        report.make_row("detect.false_positive_rate", "check", f"found in scenes without it ({len(empty)})",
                        "fraction", None, fp, c["detect.false_positive_rate"]),
        report.make_row("detect.corner_error_px_p95", "check", "mark centroid error, 95th percentile",
                        "px", None, float(np.percentile(corner, 95)), c["detect.corner_error_px_p95"]),
        report.make_row("pose.holding_point_error_mm_p95", "check", "holding point error (face-plane depth), p95",
                        "mm", None, float(np.percentile(hold, 95)), c["pose.holding_point_error_mm_p95"]),
        report.make_row("sweep.stop_angle_error_deg_max", "check", f"waist stop angle error, worst of {len(sweeps)}",
                        "deg", None, stop, c["sweep.stop_angle_error_deg_max"]),
    ]


def run(quick: bool = False) -> dict:
    """Every row, with what they were computed from: ``{"rows", "scenes", "empty", "sweeps"}``
    (the evaluated scenes of :func:`evaluate`, the sweeps of :func:`run_sweeps`)."""
    n, n_empty, n_sweeps = (N_SCENES_QUICK, N_EMPTY_QUICK, N_SWEEPS_QUICK) if quick else (N_SCENES, N_EMPTY, N_SWEEPS)
    evaluated = evaluate(scenes.make_scenes(n, SEED_SCENES))
    empty = evaluate(scenes.make_scenes(n_empty, SEED_EMPTY, with_bracket=False))
    sweeps = run_sweeps(n_sweeps)
    rows = perception_rows(evaluated, empty, sweeps)
    try:
        from course_pkg.vision import pickup
    except ImportError:  # the arms' module is not in this tree
        pickup = None
    if pickup is not None:
        CRITERIA.update(pickup.ARM_CRITERIA)
        WRONG.update(pickup.ARM_WRONG)
        rows += pickup.arm_rows(arm_scenes(evaluated), quick)
    return dict(rows=rows, scenes=evaluated, empty=empty, sweeps=sweeps)


def reproduce(quick: bool = False) -> list[report.ReproRow]:
    """Every row (module docstring); ``quick``: fewer scenes and sweeps."""
    return run(quick)["rows"]
