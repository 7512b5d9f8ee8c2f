"""Throughput of grading a class: the local process pool (--jobs 2) against a 2-worker Dask
LocalCluster (processes, 127.0.0.1), the same notebooks, in the same run (issue 12, part 4).

    .venv/bin/python tests/grading/throughput.py [--n 100]

The class is N tools notebooks, a quarter each correct, wrong, half-done and unattempted (the
answers of make_submissions.py). Prints one JSON object: seconds and notebooks per minute for both,
and the cluster's overhead relative to the pool (cluster start-up counted separately).
"""

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import nbformat

sys.path.insert(0, str(Path(__file__).parent))
from make_submissions import CASES  # noqa: E402

from course_pkg.grading import grade_many  # noqa: E402


def make_class(folder: Path, n: int) -> list[Path]:
    kinds = ["correct", "wrong_answer", "half_correct", "unattempted"]
    paths = []
    for i in range(n):
        path = folder / f"student_{i:03d}.ipynb"
        nbformat.write(CASES[kinds[i % 4]][0], path)
        paths.append(path)
    return paths


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--n", type=int, default=100)
    args = parser.parse_args()
    from distributed import LocalCluster

    with tempfile.TemporaryDirectory() as tmp:
        paths = make_class(Path(tmp), args.n)
        start = time.perf_counter()
        local = grade_many(paths, jobs=2, seed=1, progress=False)
        local_s = time.perf_counter() - start

        start = time.perf_counter()
        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address=None, memory_limit=0)
        startup_s = time.perf_counter() - start
        try:
            start = time.perf_counter()
            on_dask = grade_many(paths, scheduler=cluster.scheduler_address, seed=1, progress=False)
            dask_s = time.perf_counter() - start
        finally:
            cluster.close()
    same = [(r.total, [e.status for e in r.exercises]) for r in local] == \
           [(r.total, [e.status for e in r.exercises]) for r in on_dask]
    print(json.dumps({
        "notebooks": args.n,
        "jobs2_s": round(local_s, 1), "jobs2_per_min": round(60 * args.n / local_s, 1),
        "dask2_s": round(dask_s, 1), "dask2_per_min": round(60 * args.n / dask_s, 1),
        "dask_cluster_startup_s": round(startup_s, 1),
        "dask_overhead": round(dask_s / local_s - 1, 3),
        "same_grades": same,
    }, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
