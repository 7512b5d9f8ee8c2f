"""``python -m course_pkg reproduce impedance``: the paper's tables and experiments, re-run in simulation.

Chain of the run (as on the real device): the identification experiment gives φ̂; the observers
and controllers of every later experiment use φ̂, while the plant (DART) is built from the paper's
φ. Every number is computed in the run; the paper's values are those printed in its tables and
its design targets (§VI-D).
"""

from __future__ import annotations

import numpy as np

from course_pkg.impedance import load_design as LD
from course_pkg.impedance import scenarios as S
from course_pkg.impedance.dynamics import PHI_PAPER
from course_pkg.impedance.simulator import mae, rmse
from course_pkg.report import Criterion, ReproRow, at_most, between, make_row, within

#: Paper values: Table II (N m), Table III (N), §VI-D targets (N, J), §V-B (b = b0).
PAPER = {
    "table2.rmse.shoulder": 1.2336, "table2.mae.shoulder": 1.0407,
    "table2.rmse.elbow": 0.5192, "table2.mae.elbow": 0.3939,
    "table3.rmse.fx": 2.4640, "table3.rmse.fy": 2.5001, "table3.mae.fx": 1.1788, "table3.mae.fy": 1.2371,
    "biceps.force_max": 40.0, "biceps.energy_max": 10.0,
    "shoulder.force_max": 40.0, "shoulder.energy_max": 10.0,
    "biceps.paper_rule.force_max": 40.0, "biceps.paper_rule.energy_max": 10.0,
    "shoulder.paper_rule.force_max": 40.0, "shoulder.paper_rule.energy_max": 10.0,
    "rehab.assist_force_max": 20.0, "aerobic.best_b_over_b0": 1.0,
}
#: §VI-D's limits (N, J), its damper (N s/m) and the stroke time of our simulated user (s).
F_LIMIT, E_LIMIT, B_TRAINING, STROKE_TIME = 40.0, 10.0, 50.0, 5.0
#: The stroke model's prediction for the paper's own loads (M = 4 kg, h = 0.25 m; k = 80 N/m,
#: Δx = 0.5 m): what the paper's static rule really asks of the user (load_design).
PAPER_RULE_PREDICTION = {
    "biceps.paper_rule.force_max": LD.stroke_peak_force(4.0, B_TRAINING, 0.0, 10.0, 0.25, STROKE_TIME),
    "biceps.paper_rule.energy_max": LD.stroke_energy(4.0, B_TRAINING, 0.0, 10.0, 0.25, STROKE_TIME),
    "shoulder.paper_rule.force_max": LD.stroke_peak_force(4.0, B_TRAINING, 80.0, 0.0, 0.5, STROKE_TIME),
    "shoulder.paper_rule.energy_max": LD.stroke_energy(4.0, B_TRAINING, 80.0, 0.0, 0.5, STROKE_TIME),
}
#: How close the simulated paper-rule runs must come to the stroke model (relative).
PREDICTION_TOL = 0.02
#: Table III: two-sided relative band around the paper's numbers (the results page says why).
TABLE3_REL = 0.25


def training_designs() -> dict:
    """The loads of the dynamic rules (load_design) for §VI-D's limits, damper and our stroke time:
    ``{"biceps": (M kg, h m), "shoulder": (k N/m, Δx m)}``."""
    return {"biceps": LD.weight_training_load_dynamic(F_LIMIT, E_LIMIT, B_TRAINING, STROKE_TIME),
            "shoulder": LD.spring_load_dynamic(F_LIMIT, E_LIMIT, S.SHOULDER["Mz"][0], B_TRAINING, STROKE_TIME)}


AEROBIC_RATIOS_FULL = (0.4, 0.55, 0.7, 0.85, 1.0, 1.2, 1.45, 1.8, 2.5)
AEROBIC_RATIOS_QUICK = (0.5, 0.75, 1.0, 1.35, 2.0)


def rehab_assistance(log) -> np.ndarray:
    """The spring-damper's pull on the patient along y (N): Kz (x0 - pr) + Bz (ẋ0 - ṗr)."""
    x0 = np.array([S.rehab_x0(t)[0][1] for t in log.t])
    dx0 = np.array([S.rehab_x0(t)[1][1] for t in log.t])
    return S.REHAB["Kz"][1] * (x0 - log.p_r[:, 1]) + S.REHAB["Bz"][1] * (dx0 - log.dp_r[:, 1])


def damper_loss(log, axis: int, B: float) -> float:
    """B ∫ ẋ² dt (J): the energy the virtual damper takes, up to the time of the energy maximum."""
    E = S.energy(log, axis)
    k = int(np.argmax(E))
    dt = float(log.t[1] - log.t[0])
    return float(B * np.sum(log.dp[: k + 1, axis] ** 2) * dt)


def run_all(quick: bool = False, progress: bool = False) -> dict:
    """Every experiment of §VI: the logs and the numbers of the rows (a dict)."""
    out = {}
    steps = ["identification", "table2", "table3", "biceps", "shoulder", "rehab", "aerobic"]
    bar = None
    if progress:
        from course_pkg.progress import progress
        bar = progress(total=len(steps), desc="experiments")
    def tick():
        if bar is not None:
            bar.update(1)
    log = S.identification_run(6.0 if quick else 10.0)
    phi_hat = S.identify_from_run(log)
    out["identification"] = log
    out["phi_hat"] = phi_hat
    out["phi_rel_error"] = np.abs(phi_hat / PHI_PAPER - 1)
    tick()
    # Tables II and III are always the full 16 s runs (cheap; their numbers depend on the length)
    T = 16.0
    out["table2"] = S.table2_run(T, phi_model=phi_hat)
    tick()
    out["table3"] = S.table3_run(T, phi_model=phi_hat)
    tick()
    designs = training_designs()
    out["designs"] = designs
    out["biceps_paper_rule"] = S.biceps(phi_model=phi_hat)
    out["biceps"] = S.biceps(phi_model=phi_hat, load=designs["biceps"])
    tick()
    out["shoulder_paper_rule"] = S.shoulder(phi_model=phi_hat)
    out["shoulder"] = S.shoulder(phi_model=phi_hat, load=designs["shoulder"])
    tick()
    out["rehab"] = S.rehabilitation(8.0 if quick else 16.0, phi_model=phi_hat)
    tick()
    ratios = AEROBIC_RATIOS_QUICK if quick else AEROBIC_RATIOS_FULL
    out["aerobic_ratios"] = np.array(ratios)
    out["aerobic_power"], out["aerobic_best"] = S.aerobic_sweep(ratios, 5.0 if quick else 6.0, phi_model=phi_hat)
    tick()
    if bar is not None:
        bar.close()
    return out


def _rms_mae_of_profile_user(T: float = 16.0, dt: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """RMS and mean |.| (N) of Table III's user force: the error of an observer that outputs 0."""
    user = S.ProfileUser()
    F = np.array([user.force(t, None, None) for t in np.arange(0.0, T, dt)])
    return np.sqrt(np.mean(F ** 2, axis=0)), np.mean(np.abs(F), axis=0)


def _rms_mae_of_table2_disturbance(T: float = 16.0, dt: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """RMS and mean |.| (N m) of the injected τd (18)-(19): the error of an observer that outputs 0."""
    d = np.array([S.table2_disturbance(t) for t in np.arange(0.0, T, dt)])
    return np.sqrt(np.mean(d ** 2, axis=0)), np.mean(np.abs(d), axis=0)


_T2_RMS, _T2_MAE = _rms_mae_of_table2_disturbance()
_T3_RMS, _T3_MAE = _rms_mae_of_profile_user()
_SWAPPED = PHI_PAPER.copy()
_SWAPPED[[1, 2]] = _SWAPPED[[2, 1]]

#: Row id -> the criterion its number must meet (the results page explains each tolerance).
CRITERIA: dict[str, Criterion] = {
    "identification.phi_rel_error_max": at_most(0.02),
    **{f"table2.{k}.{j}": at_most(PAPER[f"table2.{k}.{j}"], "(the paper's device error: ours has no unmodelled dynamics)")
       for j in ("shoulder", "elbow") for k in ("rmse", "mae")},
    **{f"table3.{k}.{c}": within(PAPER[f"table3.{k}.{c}"], rel=TABLE3_REL) for k in ("rmse", "mae") for c in ("fx", "fy")},
    "dob.direct_over_ibp_rmse": between(0.9, 1.1),
    "biceps.force_max": between(0.9 * F_LIMIT, F_LIMIT),
    "biceps.energy_max": between(0.9 * E_LIMIT, E_LIMIT),
    "shoulder.force_max": between(0.9 * F_LIMIT, F_LIMIT),
    "shoulder.energy_max": between(0.9 * E_LIMIT, E_LIMIT),
    **{rid: within(round(v, 2), rel=PREDICTION_TOL, of="the stroke model's") for rid, v in PAPER_RULE_PREDICTION.items()},
    "rehab.assist_force_max": at_most(20.0, "N (the paper's limit)"),
    "rehab.tracking_rmse": at_most(0.1, "m (a fifth of the 0.5 m stroke)"),
    "aerobic.best_b_over_b0": within(1.0, rel=0.15),
}

#: Row id -> (value, the wrong implementation that gives it): every criterion must reject it.
WRONG: dict[str, tuple[float, str]] = {
    "identification.phi_rel_error_max": (float(np.max(np.abs(_SWAPPED / PHI_PAPER - 1))),
                                         "phi_2 and phi_3 swapped (regressor columns out of order)"),
    **{f"table2.rmse.{j}": (float(_T2_RMS[i]), "no observer: tau_hat = 0 (RMS of the injected tau_d)")
       for i, j in enumerate(("shoulder", "elbow"))},
    **{f"table2.mae.{j}": (float(_T2_MAE[i]), "no observer: tau_hat = 0 (mean |tau_d|)")
       for i, j in enumerate(("shoulder", "elbow"))},
    **{f"table3.rmse.{c}": (float(_T3_RMS[i]), "no observer: F_hat = 0 (RMS of the user's force)")
       for i, c in enumerate(("fx", "fy"))},
    **{f"table3.mae.{c}": (float(_T3_MAE[i]), "no observer: F_hat = 0 (mean |F| of the user)")
       for i, c in enumerate(("fx", "fy"))},
    "dob.direct_over_ibp_rmse": (float(np.sqrt(np.mean(_T2_RMS ** 2)) / PAPER["table2.rmse.shoulder"]),
                                 "eq. (7) as printed, (θ̈ - θ̈) = 0: tau_hat stays 0 (at least this ratio)"),
    "biceps.force_max": (PAPER_RULE_PREDICTION["biceps.paper_rule.force_max"], "the paper's static rule M = F/g"),
    "biceps.energy_max": (PAPER_RULE_PREDICTION["biceps.paper_rule.energy_max"], "the paper's static rule h = E/F"),
    "shoulder.force_max": (PAPER_RULE_PREDICTION["shoulder.paper_rule.force_max"],
                           "the paper's static rule k = F/dx"),
    "shoulder.energy_max": (PAPER_RULE_PREDICTION["shoulder.paper_rule.energy_max"],
                            "the paper's static rule E = k dx^2 / 2"),
    "biceps.paper_rule.force_max": (F_LIMIT, "the static F = M g (no acceleration, no damper)"),
    "biceps.paper_rule.energy_max": (E_LIMIT, "the static E = M g h (no damper loss)"),
    "shoulder.paper_rule.force_max": (F_LIMIT, "the static F = k dx (no acceleration, no damper)"),
    "shoulder.paper_rule.energy_max": (E_LIMIT, "the static E = k dx^2 / 2 (no damper loss)"),
    "rehab.assist_force_max": ((20.0 / 0.25) * 0.5, "k = F/x with x the half stroke 0.25 m, at the far end"),
    "rehab.tracking_rmse": (0.25 / np.sqrt(2), "a handle that never moves (0.25 m sine amplitude)"),
    "aerobic.best_b_over_b0": (0.5, "a controller rendering twice the commanded damping"),
}


def rows_from(res: dict) -> list[ReproRow]:
    """The ``reproduce`` rows from :func:`run_all`'s results; ``ok`` is ``CRITERIA[id](ours)``."""
    rows = []

    def add(id_, kind, quantity, unit, ours):
        rows.append(make_row(id_, kind, quantity, unit, PAPER.get(id_), ours, CRITERIA[id_]))

    add("identification.phi_rel_error_max", "check", "max_i |φ̂_i/φ_i - 1|, quantised encoders", "1",
        float(np.max(res["phi_rel_error"])))
    t2 = res["table2"]
    err = t2.tau_hat - t2.tau_d
    r, m = rmse(err), mae(err)
    for j, name in enumerate(("shoulder", "elbow")):
        for k, val in (("rmse", r[j]), ("mae", m[j])):
            add(f"table2.{k}.{name}", "check", f"Table II {k.upper()} of τ̂d, {name} joint", "N m", val)
    t3 = res["table3"]
    ef = t3.F_hat - t3.F
    r, m = rmse(ef), mae(ef)
    for k, vals in (("rmse", r), ("mae", m)):
        for j, comp in enumerate(("fx", "fy")):
            add(f"table3.{k}.{comp}", "reproduction", f"Table III {k.upper()} of F̂, {comp[1]} component", "N",
                vals[j])
    ratio = float(np.sqrt(np.mean((t2.tau_hat_direct - t2.tau_d) ** 2)) / np.sqrt(np.mean(err ** 2)))
    add("dob.direct_over_ibp_rmse", "check", "RMSE direct form (7) / RMSE integration by parts (8), Table II run",
        "1", ratio)
    designs = res["designs"]
    for name, axis in (("biceps", 0), ("shoulder", 1)):
        a, b = designs[name]
        load = f"M {a:.3g} kg, h {b:.3g} m" if name == "biceps" else f"k {a:.3g} N/m, dx {b:.3g} m"
        eq = 20 if axis == 0 else 21
        lg = res[name]
        add(f"{name}.force_max", "reproduction", f"{name}, dynamic rule ({load}): max |F| (force sensor)", "N",
            float(np.max(np.abs(lg.F[:, axis]))))
        add(f"{name}.energy_max", "reproduction", f"{name}, dynamic rule ({load}): max E(t) of eq. ({eq})", "J",
            float(np.max(S.energy(lg, axis))))
        lg = res[f"{name}_paper_rule"]
        add(f"{name}.paper_rule.force_max", "check", f"{name}, the paper's loads: max |F| vs the stroke model",
            "N", float(np.max(np.abs(lg.F[:, axis]))))
        add(f"{name}.paper_rule.energy_max", "check", f"{name}, the paper's loads: max E(t) vs the stroke model",
            "J", float(np.max(S.energy(lg, axis))))
    lg = res["rehab"]
    add("rehab.assist_force_max", "check", "rehabilitation: max spring-damper assistance", "N",
        float(np.max(np.abs(rehab_assistance(lg)))))
    x0 = np.array([S.rehab_x0(t)[0][1] for t in lg.t])
    add("rehab.tracking_rmse", "check", "rehabilitation: RMSE of y - x0y", "m", float(rmse(lg.p[:, 1] - x0)))
    add("aerobic.best_b_over_b0", "check",
        "aerobic: damper b of maximum user power / b0 (Hill-line user: b0 optimal by construction)", "1",
        res["aerobic_best"])
    return rows


def reproduce(quick: bool = False) -> list[ReproRow]:
    """Re-run the chapter's experiments; one row per reproduced number (ids fixed by issue #3)."""
    return rows_from(run_all(quick))
