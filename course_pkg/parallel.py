"""One executor for the work that may outgrow one machine: grading a class, paper-scale sweeps.

:func:`executor` yields a :class:`concurrent.futures.Executor`:

* ``scheduler="tcp://HOST:PORT"``: a Dask distributed cluster, through the executor Dask's
  ``Client.get_executor()`` returns (each task runs on some worker of the cluster);
* else ``jobs > 1``: the local process pool (:class:`concurrent.futures.ProcessPoolExecutor`);
* else :class:`InlineExecutor`, which runs each task at once in this process.

Callers only ``submit`` and ``map``, so a sweep or a class gives the same results whichever runs
it; the functions and arguments must be picklable (module-level functions, plain data).
"""

from __future__ import annotations

import concurrent.futures as cf
from contextlib import contextmanager

__all__ = ["InlineExecutor", "executor"]


class InlineExecutor(cf.Executor):
    """Runs each submitted call at once, here (no processes: for ``jobs=1`` and for debugging)."""

    def submit(self, fn, /, *args, **kwargs):
        future = cf.Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # handed to the caller through the future, as a pool would
            future.set_exception(exc)
        return future


@contextmanager
def executor(jobs: int = 1, scheduler: str | None = None):
    """The executor for ``jobs`` local processes, or for the Dask cluster at ``scheduler``.

    ``scheduler`` is a Dask scheduler address (``tcp://127.0.0.1:8786``); the client connects for
    the duration of the ``with`` block. ``jobs`` is ignored when ``scheduler`` is given.
    """
    if scheduler:
        from distributed import Client

        client = Client(scheduler, set_as_default=False, timeout=30)
        try:
            # pure=False: two equal tasks (the same notebook twice) are both run, not merged.
            yield client.get_executor(pure=False)
        finally:
            client.close()
        return
    if not isinstance(jobs, int) or isinstance(jobs, bool) or jobs < 1:
        raise ValueError(f"jobs must be a whole number >= 1, got {jobs!r}")
    if jobs == 1:
        yield InlineExecutor()
        return
    with cf.ProcessPoolExecutor(max_workers=jobs) as pool:
        yield pool
