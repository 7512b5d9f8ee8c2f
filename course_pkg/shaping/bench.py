"""``python -m course_pkg bench shaping``: shaping a 6-joint command and its four derivatives, and the
elastic-joint simulation's real-time factor."""

from __future__ import annotations

import time

import numpy as np

from course_pkg.report import BenchRow, best_time
from course_pkg.shaping.shapers import discretize, multimode_shaper, shaped_derivatives
from course_pkg.shaping.trajectory import RestToRest, time_grid

DT = 1e-3
#: Table V, joint 2: three modes, robustness type 6 (the largest shaper of the paper).
MODES = [(16.3459, 0.0392), (20.0127, 0.0356), (13.0155, 0.0488)]
R_T = 6


def _shaped_command():
    t = time_grid(10.0, DT)
    traj = RestToRest(np.zeros(6), np.linspace(0.5, 1.0, 6), 8.0)
    Q = traj.derivatives(t)
    shaper = multimode_shaper(MODES, R_T, DT)
    return shaped_derivatives(Q, shaper, DT)


def _direct_convolution():
    """The same five shaped signals by direct (non-FFT) convolution: the peer."""
    t = time_grid(10.0, DT)
    traj = RestToRest(np.zeros(6), np.linspace(0.5, 1.0, 6), 8.0)
    Q = traj.derivatives(t)
    seq = discretize(multimode_shaper(MODES, R_T, DT), DT)
    out = np.empty((5, t.size + seq.size - 1, 6))
    for k in range(5):
        for j in range(6):
            c = Q[k, :, j]
            padded = np.concatenate([c, np.full(seq.size - 1, c[-1])]) - c[0]
            out[k, :, j] = np.convolve(padded, seq)[: padded.size] + c[0]
    return out


def _elastic_sim(seconds: float = 5.0):
    from course_pkg.shaping import simulation
    from course_pkg.shaping.control import elastic_inverse_dynamics
    from course_pkg.shaping.model import ElasticArm, simulate

    arm = ElasticArm()
    t = time_grid(seconds, DT)[:-1]
    traj = RestToRest(simulation.Q_HOME, simulation.Q_HOME + simulation.MOVE, 1.0)
    Q = traj.derivatives(t)
    ff = elastic_inverse_dynamics(arm, Q, DT, stiffness=np.inf)
    t0 = time.perf_counter()
    simulate(arm, DT, ff.u_ff, ff.ref, ff.ref_d, simulation.gains(), Q[0, 0])
    return time.perf_counter() - t0, t.size


def run(quick: bool = False) -> list[BenchRow]:
    repeat = 1 if quick else 3
    ours = best_time(_shaped_command, repeat=repeat)
    peer = best_time(_direct_convolution, repeat=repeat)
    rows = [BenchRow("shaped_command.6joints_10s", ours, "direct np.convolve", peer, 5 * 6 * 10001)]
    wall, steps = min(_elastic_sim() for _ in range(repeat))
    rows.append(BenchRow("elastic_sim.5s", wall, "real time", 5.0, steps))
    return rows
