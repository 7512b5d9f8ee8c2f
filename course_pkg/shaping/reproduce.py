"""``python -m course_pkg reproduce shaping``: the paper's tables and claims beside our numbers.

Every number is computed in the run; the paper's values are those printed in Tables III-V and in the
text of section V.
"""

from __future__ import annotations

import numpy as np

from course_pkg.report import Criterion, ReproRow, at_least, at_most, make_row, within
from course_pkg.shaping import ace, simulation
from course_pkg.shaping.shapers import fmis_zv_shaper, multimode_shaper, robust_shaper, shaper_delay

DT = 1e-3
#: Table III (and IV): per joint (omega_n Hz, zeta -- printed as "5" --, R_T) and the delays.
TABLE_III = [(1.806, 0.385, 3), (1.676, 0.107, 1), (1.672, 0.078, 0)]
TABLE_III_DELAY = [2.4, 1.19, 0.6]
#: Table IV: accelerator gains f_alpha and the MMR-IS-ACE delays.
TABLE_IV_F_ALPHA = [2.0, 5.0, 1.0]
TABLE_IV_DELAY = [0.7, 0.2, 0.4]
#: Half a unit of the last printed digit of Table IV's delays (s): the two-sided tolerance.
TABLE_IV_TOL = 0.05
#: The command duration (s) an earlier version of the rows used for every joint: the wrong value the
#: Table IV criteria must reject (joint 2 comes out negative, -0.30 s).
TABLE_IV_T_ARBITRARY = 2.0
#: Table V: modes (Hz, zeta) per joint, robustness types, MMR-IS and MMR-IS-ACE delays.
TABLE_V = [([(11.3528, 0.0586), (13.0124, 0.0436)], 6),
           ([(16.3459, 0.0392), (20.0127, 0.0356), (13.0155, 0.0488)], 6),
           ([(8.3456, 0.0542), (6.68, 0.0633)], 3)]
TABLE_V_DELAY_MMR = [1.1, 1.3, 1.04]
TABLE_V_DELAY_ACE = [0.27, 0.31, 0.05]
#: The verification step's shaper settings (robustness type, accelerator and compensation gains).
R_T = 1
F_ALPHA = 0.5
F_CE = 0.1
SEED = 5


def table3_delays(dt: float = DT) -> list[float]:
    """Delay (s) of R_T + 1 convolved FMIS-ZV shapers for each joint of Table III."""
    return [shaper_delay(robust_shaper(fmis_zv_shaper(f, z, dt), r)) for f, z, r in TABLE_III]


def table3_alternatives(dt: float = DT) -> dict:
    """The delays the other readings of "robustness type" and of eq. (26) would give (s)."""
    from course_pkg.shaping.shapers import zv_shaper
    return {
        "FMIS-ZV, R_T + 1 copies (ours)": table3_delays(dt),
        "FMIS-ZV, R_T copies": [shaper_delay(robust_shaper(fmis_zv_shaper(f, z, dt), r - 1)) if r else 0.0
                                for f, z, r in TABLE_III],
        "ZV (half period), R_T + 1 copies": [shaper_delay(robust_shaper(zv_shaper(f, z), r)) for f, z, r in TABLE_III],
    }


def table5_delays(dt: float = DT) -> list[float]:
    return [shaper_delay(multimode_shaper(modes, r, dt)) for modes, r in TABLE_V]


def table4_delays(T: float | None = None, dt: float = DT) -> list[float]:
    """MMR-IS-ACE delays ``alpha T + t_n - T`` (eqs. 24-25) of the Table IV joints (s).

    ``T=None`` (the rows): T is what eq. (24) says it is, "the time instant of the last impulse in
    the time sequence", i.e. the shaper's own delay t_n, so the delay is t_n / (1 + f_alpha).
    A number: one command duration T (s) for every joint.
    """
    tns = table3_delays(dt)
    return [ace.ace_delay(tn if T is None else T, tn, fa) for tn, fa in zip(tns, TABLE_IV_F_ALPHA)]


#: The readings of eqs. (24)-(25) that :func:`table4_search` tries: name -> delay(T, t_n, f_alpha).
TABLE4_READINGS = {
    "end of the shaped accelerated command: alpha T + t_n - T": ace.ace_delay,
    "shaper scaled with the command: alpha t_n": lambda T, tn, fa: ace.accelerator_alpha(T, tn, fa) * tn,
}


def table4_search(T_grid=None, tol: float = TABLE_IV_TOL, dt: float = DT) -> dict:
    """Search for one command duration T that gives all three Table IV delays.

    For each reading of :data:`TABLE4_READINGS` and each joint, the range of T (s) on ``T_grid``
    (default 0.01..100 s, 20 000 log-spaced points) whose delay is within ``tol`` of the paper's
    0.7 / 0.2 / 0.4 s, and the T common to all three joints. Returns
    ``{reading: {"per_joint": [(T_lo, T_hi) or None, ...], "common": (T_lo, T_hi) or None,
    "best_T": T minimising the largest miss, "best_miss": that miss (s)}}``.
    """
    T_grid = np.geomspace(0.01, 100.0, 20_000) if T_grid is None else np.asarray(T_grid, dtype=float)
    tns = table3_delays(dt)
    out = {}
    for name, delay in TABLE4_READINGS.items():
        d = np.array([[delay(T, tn, fa) for T in T_grid] for tn, fa in zip(tns, TABLE_IV_F_ALPHA)])
        miss = np.abs(d - np.array(TABLE_IV_DELAY)[:, None])
        hit = miss <= tol
        per = [(float(T_grid[h].min()), float(T_grid[h].max())) if h.any() else None for h in hit]
        both = hit.all(axis=0)
        k = int(np.argmin(miss.max(axis=0)))
        out[name] = {"per_joint": per,
                     "common": (float(T_grid[both].min()), float(T_grid[both].max())) if both.any() else None,
                     "best_T": float(T_grid[k]), "best_miss": float(miss[:, k].max())}
    return out


def paper_reduction_claims() -> dict:
    """The smallest per-joint delay reduction (%) implied by the paper's own tables: Table IV vs III
    (the text says "at least 33.3 %") and Table V ACE vs MMR-IS ("at least 75.8 %")."""
    r34 = [100 * (a - b) / a for a, b in zip(TABLE_III_DELAY, TABLE_IV_DELAY)]
    r5 = [100 * (a - b) / a for a, b in zip(TABLE_V_DELAY_MMR, TABLE_V_DELAY_ACE)]
    overall = 100 * (max(TABLE_III_DELAY) - max(TABLE_IV_DELAY)) / max(TABLE_III_DELAY)
    return {"table4_vs_3_per_joint": r34, "table4_vs_3_max_delays": overall, "table5_per_joint": r5}


def table5_claim_interval() -> tuple[float, float]:
    """The range of the smallest Table V reduction (%) when each printed delay may be off by half a
    unit of its last printed digit (1.1 may be 1.05..1.15, 0.27 may be 0.265..0.275, ...)."""
    def half_unit(x):
        text = f"{x:g}"
        decimals = len(text.split(".")[1]) if "." in text else 0
        return 0.5 * 10 ** -decimals
    lows, highs = [], []
    for a, b in zip(TABLE_V_DELAY_MMR, TABLE_V_DELAY_ACE):
        da, db = half_unit(a), half_unit(b)
        lows.append(100 * ((a - da) - (b + db)) / (a - da))
        highs.append(100 * ((a + da) - (b - db)) / (a + da))
    return min(lows), min(highs)


def paper_arithmetic_claims() -> dict:
    """The two ``claim.*`` numbers, from the paper's printed delays only (%)."""
    claims = paper_reduction_claims()
    return {"claim.delay_reduction_min_pct": float(min(claims["table4_vs_3_per_joint"])),
            "claim.table5_reduction_min_pct": float(min(claims["table5_per_joint"]))}


def verification(rng_seed: int = SEED, quick: bool = False):
    """Estimation step (PolyMAX on simulated FRFs), then unshaped / MMR-IS / MMR-IS-ACE moves shaped
    with the *estimated* modes. Returns ``(modal_result, {kind: Run})``."""
    arm = simulation.ElasticArm()
    res = simulation.estimation_step(np.random.default_rng(rng_seed), arm=arm, max_order=24 if quick else 30)
    designs = simulation.designs_from_modes(res.est_f, res.est_z, r_t=R_T, f_alpha=F_ALPHA, f_ce=F_CE)
    runs = {kind: simulation.run(kind, designs, arm) for kind in ("unshaped", "mmr_is", "mmr_is_ace")}
    return res, runs


def _table5_tol() -> float:
    lo, hi = table5_claim_interval()
    return max(75.8 - lo, hi - 75.8)


#: Residual link vibration allowed after a shaped move, as a fraction of the unshaped run's.
VIBRATION_FRACTION = 0.10
#: The unshaped move must ring at least this much (rad) for the ratios to mean anything.
UNSHAPED_PEAK_MIN = 1e-4

_MAX_TABLE4 = [ace.ace_delay(TABLE_IV_T_ARBITRARY, tn, fa) for tn, fa in zip(TABLE_III_DELAY, TABLE_IV_F_ALPHA)]

#: Row id -> the criterion its number must meet (see the results page for why each tolerance).
CRITERIA: dict[str, Criterion] = {
    **{f"table3.delay.joint{j}": within(p, abs_tol=0.01) for j, p in enumerate(TABLE_III_DELAY, 1)},
    **{f"table5.delay_mmr_is.joint{j}": within(p, rel=0.05) for j, p in enumerate(TABLE_V_DELAY_MMR, 1)},
    **{f"table4.delay_ace.joint{j}": within(p, abs_tol=TABLE_IV_TOL) for j, p in enumerate(TABLE_IV_DELAY, 1)},
    "claim.delay_reduction_min_pct": within(33.3, abs_tol=0.1),
    "claim.table5_reduction_min_pct": within(75.8, abs_tol=round(_table5_tol(), 2)),
    "sim.link_peak_unshaped_rad": at_least(UNSHAPED_PEAK_MIN, "rad (the elastic joints ring)"),
    "sim.link_peak_shaped_over_unshaped": at_most(VIBRATION_FRACTION, "(10 % of the unshaped run)"),
    "sim.link_peak_ace_over_unshaped": at_most(VIBRATION_FRACTION, "(10 % of the unshaped run)"),
    "modal.freq_rel_error_max": at_most(0.02),
    "modal.damping_rel_error_max": at_most(0.10),
}

#: Row id -> (value, the wrong implementation that gives it): every criterion must reject it.
WRONG: dict[str, tuple[float, str]] = {
    **{f"table3.delay.joint{j}": (d, "R_T copies of the FMIS-ZV shaper instead of R_T + 1")
       for j, d in enumerate(table3_alternatives()["FMIS-ZV, R_T copies"], 1)},
    **{f"table5.delay_mmr_is.joint{j}": (0.5 * d, "ZV shapers (half a damped period) instead of FMIS-ZV")
       for j, d in enumerate(table5_delays(), 1)},
    **{f"table4.delay_ace.joint{j}": (d, f"one command duration T = {TABLE_IV_T_ARBITRARY:g} s for every joint")
       for j, d in enumerate(_MAX_TABLE4, 1)},
    "claim.delay_reduction_min_pct": (100 * (2.4 - 0.7) / 2.4, "the text's 0.7 s vs 2.4 s (largest delays)"),
    "claim.table5_reduction_min_pct": (float(np.mean(paper_reduction_claims()["table5_per_joint"])),
                                       "the mean per-joint cut instead of the smallest"),
    "sim.link_peak_unshaped_rad": (0.0, "rigid joints (infinite stiffness): nothing rings"),
    "sim.link_peak_shaped_over_unshaped": (1.0, "the unshaped command sent as the shaped one"),
    "sim.link_peak_ace_over_unshaped": (1.0, "the unshaped command sent as the shaped one"),
    "modal.freq_rel_error_max": (2 * np.pi - 1, "a pole's |lambda| in rad/s read as Hz"),
    "modal.damping_rel_error_max": (2 * np.pi * 6.68 - 1, "sigma = zeta omega_n (1/s) read as zeta"),
}


def reproduce(quick: bool = False) -> list[ReproRow]:
    """The chapter's rows (ids of its issue); ``ok`` is ``CRITERIA[id](ours)``."""
    rows = []

    def add(id_, kind, quantity, unit, paper, ours):
        rows.append(make_row(id_, kind, quantity, unit, paper, ours, CRITERIA[id_]))

    for j, (ours, paper) in enumerate(zip(table3_delays(), TABLE_III_DELAY), start=1):
        add(f"table3.delay.joint{j}", "reproduction",
            f"MMR-IS delay, Table III joint {j} (R_T+1 FMIS-ZV copies, dt 1 ms)", "s", paper, ours)
    for j, (ours, paper) in enumerate(zip(table5_delays(), TABLE_V_DELAY_MMR), start=1):
        add(f"table5.delay_mmr_is.joint{j}", "reproduction", f"MMR-IS delay, Table V joint {j} modes", "s",
            paper, ours)
    for j, (ours, paper) in enumerate(zip(table4_delays(), TABLE_IV_DELAY), start=1):
        add(f"table4.delay_ace.joint{j}", "reproduction",
            f"MMR-IS-ACE delay t_n/(1+f_alpha), eq. 24 with T = t_n (the last impulse), joint {j}",
            "s", paper, ours)
    arith = paper_arithmetic_claims()
    add("claim.delay_reduction_min_pct", "paper_arithmetic",
        "smallest per-joint delay cut, Table IV vs III (paper's printed delays)", "%", 33.3,
        arith["claim.delay_reduction_min_pct"])
    add("claim.table5_reduction_min_pct", "paper_arithmetic",
        "smallest per-joint delay cut, Table V (paper's printed delays)", "%", 75.8,
        arith["claim.table5_reduction_min_pct"])
    res, runs = verification(quick=quick)
    peaks = {k: float(simulation.residual_peak(r).max()) for k, r in runs.items()}
    add("sim.link_peak_unshaped_rad", "check", "residual link vibration after the move, joints 1-3, unshaped",
        "rad", None, peaks["unshaped"])
    add("sim.link_peak_shaped_over_unshaped", "check",
        "residual link vibration, MMR-IS / unshaped (joints 1-3)", "1", None, peaks["mmr_is"] / peaks["unshaped"])
    add("sim.link_peak_ace_over_unshaped", "check",
        "residual link vibration, MMR-IS-ACE / unshaped (joints 1-3)", "1", None,
        peaks["mmr_is_ace"] / peaks["unshaped"])
    add("modal.freq_rel_error_max", "check", "PolyMAX natural frequency, largest relative error (visible modes)",
        "1", None, float(res.err_f.max()))
    add("modal.damping_rel_error_max", "check", "PolyMAX damping ratio, largest relative error (visible modes)",
        "1", None, float(res.err_z.max()))
    return rows
