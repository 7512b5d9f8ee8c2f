"""``python -m course_pkg reproduce shaping``: the paper's tables and claims beside our numbers.

Every number is computed in the run; the paper's values are those printed in Tables III-V and in the
text of section V.
"""

from __future__ import annotations

import numpy as np

from course_pkg.report import ReproRow
from course_pkg.shaping import ace, simulation
from course_pkg.shaping.shapers import fmis_zv_shaper, multimode_shaper, robust_shaper, shaper_delay

DT = 1e-3
#: Table III (and IV): per joint (omega_n Hz, zeta -- printed as "5" --, R_T) and the delays.
TABLE_III = [(1.806, 0.385, 3), (1.676, 0.107, 1), (1.672, 0.078, 0)]
TABLE_III_DELAY = [2.4, 1.19, 0.6]
#: Table IV: accelerator gains f_alpha and the MMR-IS-ACE delays.
TABLE_IV_F_ALPHA = [2.0, 5.0, 1.0]
TABLE_IV_DELAY = [0.7, 0.2, 0.4]
#: The command duration T (s) used for eq. (24) in the Table IV rows (the paper does not give it).
TABLE_IV_T = 2.0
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


def table4_delays(T: float = TABLE_IV_T, dt: float = DT) -> list[float]:
    return [ace.ace_delay(T, tn, fa) for tn, fa in zip(table3_delays(dt), TABLE_IV_F_ALPHA)]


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


def verification(rng_seed: int = SEED, quick: bool = False):
    """Estimation step (PolyMAX on simulated FRFs), then unshaped / MMR-IS / MMR-IS-ACE moves shaped
    with the *estimated* modes. Returns ``(modal_result, {kind: Run})``."""
    arm = simulation.ElasticArm()
    res = simulation.estimation_step(np.random.default_rng(rng_seed), arm=arm, max_order=24 if quick else 30)
    designs = simulation.designs_from_modes(res.est_f, res.est_z, r_t=R_T, f_alpha=F_ALPHA, f_ce=F_CE)
    runs = {kind: simulation.run(kind, designs, arm) for kind in ("unshaped", "mmr_is", "mmr_is_ace")}
    return res, runs


def reproduce(quick: bool = False) -> list[ReproRow]:
    rows = []
    for j, (ours, paper) in enumerate(zip(table3_delays(), TABLE_III_DELAY), start=1):
        rows.append(ReproRow(f"table3.delay.joint{j}", f"MMR-IS delay, Table III joint {j} (R_T+1 FMIS-ZV copies, dt 1 ms)",
                             "s", paper, float(ours), "|ours - paper| <= 0.01 s", bool(abs(ours - paper) <= 0.01)))
    for j, (ours, paper) in enumerate(zip(table5_delays(), TABLE_V_DELAY_MMR), start=1):
        rows.append(ReproRow(f"table5.delay_mmr_is.joint{j}", f"MMR-IS delay, Table V joint {j} modes", "s", paper,
                             float(ours), "within 5 % of paper", bool(abs(ours - paper) <= 0.05 * paper)))
    mmr = table3_delays()
    for j, (ours, paper) in enumerate(zip(table4_delays(), TABLE_IV_DELAY), start=1):
        rows.append(ReproRow(f"table4.delay_ace.joint{j}",
                             f"MMR-IS-ACE delay alpha*T + t_n - T, eq. 24, T = {TABLE_IV_T:g} s, Table IV f_alpha",
                             "s", paper, float(ours), "below the MMR-IS delay (paper's T unknown)",
                             bool(ours < mmr[j - 1])))
    claims = paper_reduction_claims()
    rows.append(ReproRow("claim.delay_reduction_min_pct", "smallest per-joint delay cut, Table IV vs III (paper's numbers)",
                         "%", 33.3, float(min(claims["table4_vs_3_per_joint"])), "|ours - paper| <= 0.1",
                         bool(abs(min(claims["table4_vs_3_per_joint"]) - 33.3) <= 0.1)))
    lo, hi = table5_claim_interval()
    rows.append(ReproRow("claim.table5_reduction_min_pct", "smallest per-joint delay cut, Table V (paper's numbers)",
                         "%", 75.8, float(min(claims["table5_per_joint"])),
                         f"paper within [{lo:.1f}, {hi:.1f}] (rounding of the printed delays)", bool(lo <= 75.8 <= hi)))
    res, runs = verification(quick=quick)
    peaks = {k: float(simulation.residual_peak(r).max()) for k, r in runs.items()}
    rows.append(ReproRow("sim.link_peak_unshaped_rad", "residual link vibration after the move, joints 1-3, unshaped",
                         "rad", None, peaks["unshaped"], "larger than shaped", bool(peaks["unshaped"] > peaks["mmr_is"])))
    rows.append(ReproRow("sim.link_peak_shaped_rad", "residual link vibration after the move, joints 1-3, MMR-IS",
                         "rad", 0.01, peaks["mmr_is"], "<= 0.01 rad (paper: within +-0.01 rad)",
                         bool(peaks["mmr_is"] <= 0.01)))
    rows.append(ReproRow("sim.link_peak_ace_rad", "residual link vibration after the move, joints 1-3, MMR-IS-ACE",
                         "rad", 0.01, peaks["mmr_is_ace"], "<= 0.01 rad and < unshaped",
                         bool(peaks["mmr_is_ace"] <= 0.01 and peaks["mmr_is_ace"] < peaks["unshaped"])))
    rows.append(ReproRow("modal.freq_rel_error_max", "PolyMAX natural frequency, largest relative error (visible modes)",
                         "1", None, float(res.err_f.max()), "<= 0.02", bool(res.err_f.max() <= 0.02)))
    rows.append(ReproRow("modal.damping_rel_error_max", "PolyMAX damping ratio, largest relative error (visible modes)",
                         "1", None, float(res.err_z.max()), "<= 0.10", bool(res.err_z.max() <= 0.10)))
    return rows
