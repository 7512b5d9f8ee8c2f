"""``python -m course_pkg reproduce impedance``: the paper's tables and experiments, re-run in simulation.

Chain of the run (as on the real device): the identification experiment gives φ̂; the observers
and controllers of every later experiment use φ̂, while the plant (DART) is built from the paper's
φ. Every number is computed in the run; the paper's values are those printed in its tables and
its design targets (§VI-D).
"""

from __future__ import annotations

import numpy as np

from course_pkg.impedance import scenarios as S
from course_pkg.impedance.dynamics import PHI_PAPER
from course_pkg.impedance.simulator import mae, rmse
from course_pkg.report import ReproRow

#: Paper values: Table II (N m), Table III (N), §VI-D targets (N, J), §V-B (b = b0).
PAPER = {
    "table2.rmse.shoulder": 1.2336, "table2.mae.shoulder": 1.0407,
    "table2.rmse.elbow": 0.5192, "table2.mae.elbow": 0.3939,
    "table3.rmse.fx": 2.4640, "table3.rmse.fy": 2.5001, "table3.mae.fx": 1.1788, "table3.mae.fy": 1.2371,
    "biceps.force_max": 40.0, "biceps.energy_max": 10.0,
    "shoulder.force_max": 40.0, "shoulder.energy_max": 10.0,
    "rehab.assist_force_max": 20.0, "aerobic.best_b_over_b0": 1.0,
}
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
    T = 8.0 if quick else 16.0
    out["table2"] = S.table2_run(T, phi_model=phi_hat)
    tick()
    out["table3"] = S.table3_run(T, phi_model=phi_hat)
    tick()
    out["biceps"] = S.biceps(phi_model=phi_hat)
    tick()
    out["shoulder"] = S.shoulder(phi_model=phi_hat)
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


def rows_from(res: dict) -> list[ReproRow]:
    """The ``reproduce`` rows from :func:`run_all`'s results."""
    rows = []

    def add(id_, quantity, unit, ours, criterion, ok):
        rows.append(ReproRow(id_, quantity, unit, PAPER.get(id_), float(ours), criterion, bool(ok)))

    e = float(np.max(res["phi_rel_error"]))
    add("identification.phi_rel_error_max", "max_i |φ̂_i/φ_i - 1|, quantised encoders", "1", e, "<= 0.02", e <= 0.02)
    t2 = res["table2"]
    err = t2.tau_hat - t2.tau_d
    r, m = rmse(err), mae(err)
    for j, name in enumerate(("shoulder", "elbow")):
        for kind, val in (("rmse", r[j]), ("mae", m[j])):
            rid = f"table2.{kind}.{name}"
            add(rid, f"Table II {kind.upper()} of τ̂d, {name} joint", "N m", val,
                "<= paper (exact-structure model, simulated device)", val <= PAPER[rid])
    t3 = res["table3"]
    ef = t3.F_hat - t3.F
    r, m = rmse(ef), mae(ef)
    for kind, vals in (("rmse", r), ("mae", m)):
        for j, comp in enumerate(("fx", "fy")):
            rid = f"table3.{kind}.{comp}"
            add(rid, f"Table III {kind.upper()} of F̂, {comp[1]} component", "N", vals[j],
                "<= 2 × paper (same order; different user and singular crossings)", vals[j] <= 2 * PAPER[rid])
    ratio = float(np.sqrt(np.mean((t2.tau_hat_direct - t2.tau_d) ** 2)) / np.sqrt(np.mean(err ** 2)))
    add("dob.direct_over_ibp_rmse", "RMSE direct form (7) / RMSE integration by parts (8), Table II run", "1", ratio,
        "in [0.9, 1.1]: with backward differences (7) telescopes into (8)", 0.9 <= ratio <= 1.1)
    for name, axis, B in (("biceps", 0, 50.0), ("shoulder", 1, 50.0)):
        lg = res[name]
        fmax = float(np.max(np.abs(lg.F[:, axis])))
        emax = float(np.max(S.energy(lg, axis)))
        loss = damper_loss(lg, axis, B)
        add(f"{name}.force_max", f"{name}: max |F| along the motion (force sensor)", "N", fmax,
            "within 15 % of the design force", abs(fmax / 40.0 - 1) <= 0.15)
        add(f"{name}.energy_max", f"{name}: max E(t) of eq. ({20 if axis == 0 else 21})", "J", emax,
            f"E - B∫ẋ²dt within 10 % of paper (damper loss here {loss:.3g} J)", abs(emax - loss - 10.0) <= 1.0)
    lg = res["rehab"]
    assist = float(np.max(np.abs(rehab_assistance(lg))))
    add("rehab.assist_force_max", "rehabilitation: max spring-damper assistance", "N", assist, "<= paper (the 20 N limit)",
        assist <= 20.0)
    x0 = np.array([S.rehab_x0(t)[0][1] for t in lg.t])
    tr = float(rmse(lg.p[:, 1] - x0))
    add("rehab.tracking_rmse", "rehabilitation: RMSE of y - x0y", "m", tr, "<= 0.1 m (a fifth of the 0.5 m stroke)", tr <= 0.1)
    best = res["aerobic_best"]
    add("aerobic.best_b_over_b0", "aerobic: damper b of maximum user power / b0", "1", best, "within 15 % of 1",
        abs(best - 1) <= 0.15)
    return rows


def reproduce(quick: bool = False) -> list[ReproRow]:
    """Re-run the chapter's experiments; one row per reproduced number (ids fixed by issue #3)."""
    return rows_from(run_all(quick))
