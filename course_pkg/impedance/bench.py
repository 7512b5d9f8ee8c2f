"""``python -m course_pkg bench impedance``: the full closed loop against real time.

10 s of simulated time at 1 kHz: DART plant, quantised encoders, integration-by-parts observer,
contact force (eq. 9), impedance controller (14)-(16), inverse kinematics, computed torque (6) and
the simulated patient (the early-rehabilitation experiment). The peer is real time itself
(peer_s = 10 s): ratio = wall time / simulated time, so 0.05 means 20× faster than real time.
"""

from __future__ import annotations

from course_pkg.impedance import scenarios as S
from course_pkg.report import BenchRow, best_time

SIM_TIME = 10.0


def run(quick: bool = False) -> list[BenchRow]:
    """One row, ``closed_loop.10s_1khz``; best of 1 (quick) or 3 runs."""
    S.rehabilitation(T=0.05)  # warm up: import DART, load the URDF once
    wall = best_time(lambda: S.rehabilitation(T=SIM_TIME), repeat=1 if quick else 3)
    return [BenchRow("closed_loop.10s_1khz", wall, "real time", SIM_TIME, int(round(SIM_TIME / 1e-3)))]
