"""``python -m course_pkg bench fuzzy``: Sugeno inference against simpful, and one experiment run.

* ``sugeno.scalar``: one evaluation (e, de) → V from two floats, ours on the scalar fast path
  (:meth:`~course_pkg.fuzzy.sugeno.SugenoController.scalar`, what a 10 Hz control loop calls),
  simpful one ``set_variable`` × 2 + ``Sugeno_inference``; ``n`` = points timed (one at a time).
* ``sugeno.nN`` (N = 1, 100, 10000): N controller evaluations (e, de) → V, ours vectorised over the
  batch (:meth:`~course_pkg.fuzzy.sugeno.SugenoController.batch`), simpful (the peer, the same 25 rules, triangles and singletons, product AND) one point at
  a time, as its API takes them; the outputs are checked equal first.
* ``experiment.target.case1``: one 12 s simulated target run (120 control steps, pymunk at 100 Hz
  inside); ``n`` = control steps. Against the 12 s of real time it covers.
"""

from __future__ import annotations

import contextlib
import io

import numpy as np

from course_pkg.fuzzy.experiments import make_law, run_target, target_fuzzy
from course_pkg.fuzzy.sugeno import simpful_system
from course_pkg.report import BenchRow, best_time

SIZES = (1, 100, 10000)


def _simpful_eval(fs, e, de):
    out = np.empty(len(e))
    with contextlib.redirect_stdout(io.StringIO()):      # simpful prints its detected model type
        for k, (a, b) in enumerate(zip(e.tolist(), de.tolist())):
            fs.set_variable("e", a)
            fs.set_variable("de", b)
            out[k] = fs.Sugeno_inference(["V"])["V"]
    return out


def run(quick: bool = False) -> list[BenchRow]:
    """Every benchmark row; ``quick``: fewer repetitions and no N = 10000 simpful pass."""
    ours = target_fuzzy()
    with contextlib.redirect_stdout(io.StringIO()):
        fs = simpful_system(ours)
    rng = np.random.default_rng(0)
    rows = []
    pts = [(float(a), float(b)) for a, b in zip(rng.uniform(-1.2, 1.2, 100) * ours.e_range,
                                                rng.uniform(-1.2, 1.2, 100) * ours.de_range)]
    e1, d1 = (np.array(x) for x in zip(*pts))
    if not np.allclose([ours.scalar(a, b) for a, b in pts], _simpful_eval(fs, e1, d1), atol=1e-9):
        raise RuntimeError("ours (scalar) and simpful disagree: the benchmark would compare different systems")

    def ours_scalar():
        for a, b in pts:
            ours(a, b)

    repeat = 3 if quick else 7
    t_ours = best_time(ours_scalar, repeat=repeat) / len(pts)
    t_peer = best_time(lambda: _simpful_eval(fs, e1, d1), repeat=repeat) / len(pts)
    rows.append(BenchRow("sugeno.scalar", t_ours, "simpful.Sugeno_inference", t_peer, len(pts)))
    for n in SIZES:
        e = rng.uniform(-1.2, 1.2, n) * ours.e_range
        de = rng.uniform(-1.2, 1.2, n) * ours.de_range
        check = slice(0, min(n, 200))
        if not np.allclose(ours.batch(e[check], de[check]), _simpful_eval(fs, e[check], de[check]), atol=1e-9):
            raise RuntimeError("ours and simpful disagree: the benchmark would compare different systems")
        repeat = 3 if quick else 7
        t_ours = best_time(lambda: ours.batch(e, de), repeat=repeat, number=max(1, 1000 // n))
        if quick and n > 1000:
            t_peer = None
        else:
            t_peer = best_time(lambda: _simpful_eval(fs, e, de), repeat=1 if n > 1000 else repeat)
        rows.append(BenchRow(f"sugeno.n{n}", t_ours, "simpful.Sugeno_inference" if t_peer else None, t_peer, n))
    t = best_time(lambda: run_target("case1", make_law("fuzzy", "target")), repeat=2 if quick else 5)
    rows.append(BenchRow("experiment.target.case1", t, None, None, 120))
    return rows
