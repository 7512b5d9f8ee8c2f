"""The one executor (course_pkg.parallel): inline, the local process pool and a Dask cluster give
the same results; a chapter's sweep runs on the cluster with identical rows (issue 12, part 4)."""

import concurrent.futures as cf
import subprocess
import sys

import pytest

from course_pkg.parallel import InlineExecutor, executor


def _square(x):
    return x * x


def _fails(x):
    raise ValueError(f"bad {x}")


@pytest.fixture(scope="module")
def cluster():
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as c:
        yield c


def test_every_executor_is_a_concurrent_futures_executor_with_the_same_results(cluster):
    for kwargs in ({"jobs": 1}, {"jobs": 2}, {"scheduler": cluster.scheduler_address}):
        with executor(**kwargs) as pool:
            assert isinstance(pool, cf.Executor), kwargs
            assert list(pool.map(_square, range(6))) == [0, 1, 4, 9, 16, 25], kwargs
            future = pool.submit(_fails, 3)
            with pytest.raises(ValueError, match="bad 3"):
                future.result(timeout=60)


def test_inline_executor_runs_at_once():
    seen = []
    future = InlineExecutor().submit(seen.append, 1)
    assert future.done() and seen == [1]


def test_jobs_must_be_a_whole_number():
    with pytest.raises(ValueError, match="jobs must be a whole number"):
        with executor(jobs=0):
            pass


def test_localization_sweep_on_the_cluster_gives_identical_rows(cluster):
    from course_pkg.localization import reproduce

    local = [r.as_dict() for r in reproduce.reproduce(quick=True, seeds=1, processes=1, max_time=4.0)]
    with executor(scheduler=cluster.scheduler_address) as pool:
        on_dask = [r.as_dict() for r in reproduce.reproduce(quick=True, seeds=1, max_time=4.0, executor=pool)]
    assert on_dask == local and len(local) > 10


def test_reproduce_on_a_scheduler_for_a_chapter_without_an_executor_is_one_line(cluster):
    p = subprocess.run([sys.executable, "-m", "course_pkg", "reproduce", "shaping", "--scheduler",
                        cluster.scheduler_address], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1
    assert "cannot run its sweep on a scheduler yet" in p.stderr
