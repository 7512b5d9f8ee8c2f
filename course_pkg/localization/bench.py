"""``python -m course_pkg bench localization``: the resamplers against filterpy's, one filter update,
one simulated scan.

filterpy (``filterpy.monte_carlo``) is the peer: same weights, same process, same run. It has no
RSR; RSR is timed against filterpy's systematic resampling, whose counts it reproduces. filterpy's
``residual_resample`` computes the residual as w − ⌊N w⌋ instead of N w − ⌊N w⌋ (its issue 290):
its time is comparable, its output is not. Its systematic/stratified loops do not pin the last
cumulative sum to 1, so the weights given to it are normalised in float64 beforehand.
"""

from __future__ import annotations

import numpy as np

from course_pkg.localization.resampling import METHODS, RESAMPLERS
from course_pkg.report import BenchRow, best_time

SIZES = (1000, 10000, 100000)


def _peer(method):
    from filterpy import monte_carlo as fp

    return {"multinomial": fp.multinomial_resample, "stratified": fp.stratified_resample,
            "systematic": fp.systematic_resample, "residual": fp.residual_resample,
            "rsr": fp.systematic_resample}[method]


def _safe_weights(n, rng):
    w = rng.random(n) + 1e-3
    w /= w.sum()
    # filterpy's loops index past the end if the last cumulative sum rounds below a point: make the
    # last particle's share absorb the round-off so that cumsum[-1] >= 1 in float64.
    while np.cumsum(w)[-1] < 1.0:
        w[-1] += 1e-15
    return w


def resample_rows(quick: bool = False) -> list[BenchRow]:
    rows = []
    rng = np.random.default_rng(0)
    for n in SIZES:
        w = _safe_weights(n, rng)
        for m in METHODS:
            ours = RESAMPLERS[m]
            peer = _peer(m)
            repeat = 3 if quick else 7
            number = max(1, (2000 if quick else 10000) // n)
            g = np.random.default_rng(1)
            # ours takes a few ms at most: more repeats cost little and steady the best time
            t_ours = best_time(lambda: ours(w, g), repeat=3 * repeat, number=number)
            np.random.seed(1)
            peer_number = max(1, number // 10) if m in ("stratified", "systematic", "rsr", "residual") else number
            t_peer = best_time(lambda: peer(w), repeat=repeat, number=peer_number)
            peer_name = "filterpy.systematic_resample" if m == "rsr" else f"filterpy.{m}_resample"
            rows.append(BenchRow(f"resample.{m}.n{n}", t_ours, peer_name, t_peer, n))
    return rows


def _update_setup(n_particles=1000):
    from course_pkg.localization.lidar import LaserScanner
    from course_pkg.localization.pf import ParticleFilter
    from course_pkg.localization.world import load_world

    world = load_world()
    scanner = LaserScanner.from_model()
    space = world.build_space()
    true = np.array([6.0, 1.3, 0.1])
    ranges = scanner.scan(space, true, np.random.default_rng(3))
    pf = ParticleFilter.from_model(world, scanner, "systematic", np.random.default_rng(4), true, n_particles=n_particles)
    return world, scanner, space, true, ranges, pf


def run(quick: bool = False) -> list[BenchRow]:
    """Every benchmark row (ids fixed by issue 4); ``quick``: fewer repetitions."""
    rows = resample_rows(quick)
    world, scanner, space, true, ranges, pf = _update_setup(1000)
    delta = np.array([0.02, 0.0, 0.001])
    start = pf.particles.copy()

    def update():
        pf.particles = start.copy()
        pf.update(delta, ranges)

    rows.append(BenchRow("pf.update.m1000", best_time(update, repeat=3 if quick else 10, number=1), None, None, 1000))
    rng = np.random.default_rng(5)
    rows.append(BenchRow("lidar.scan", best_time(lambda: scanner.scan(space, true, rng), repeat=3 if quick else 10,
                                                 number=3), None, None, scanner.beams))
    return rows
