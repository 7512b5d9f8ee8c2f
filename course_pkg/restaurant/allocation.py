"""Section IV.2: market-based task allocation by the Boss node (Fig. 7).

Tasks wait in a first-in first-out queue, ranked by kind: reception first (it "has to be finished
immediately"), then meal delivery, then plate retrieval. Whenever robots are free, the Boss node
offers the first task of the highest rank; every free robot bids its cost, the length of its
shortest route (Dijkstra, :mod:`~course_pkg.restaurant.graph`) to the task's first point; the
lowest bid wins (ties: the lower robot index). Then the next task is offered to the robots still
free, and so on: a sequential single-item auction.

:func:`optimal_assignment` is what the auction gives up for speed and priority: the assignment of
free robots to waiting tasks with the least total cost, by the Hungarian method
(``scipy.optimize.linear_sum_assignment``), ignoring rank.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from course_pkg.validation import as_float_array

#: Rank of each kind of task: lower is served first.
PRIORITY = {"reception": 0, "meal delivery": 1, "plate retrieval": 2}


@dataclass(frozen=True)
class Task:
    """A request: ``kind`` (a key of :data:`PRIORITY`), from point ``start`` to point ``end``
    (names of the floor's points), arrival order ``order`` (FIFO within a rank)."""

    name: str
    kind: str
    start: str
    end: str
    order: int = 0

    def __post_init__(self):
        if self.kind not in PRIORITY:
            raise ValueError(f"kind must be one of {', '.join(PRIORITY)}, got {self.kind!r}")

    @property
    def rank(self) -> tuple:
        return (PRIORITY[self.kind], self.order)


def queue_order(tasks) -> list[Task]:
    """``tasks`` in the order the Boss node offers them: by rank, then first in, first out."""
    return sorted(tasks, key=lambda t: t.rank)


def auction(tasks, free_robots, cost) -> list[tuple[Task, int, float]]:
    """One round of the market: offer the waiting ``tasks`` in queue order to the ``free_robots``
    (indices); ``cost(robot, task)`` is a robot's bid (m). Returns (task, winner, bid) for each task
    sold, until tasks or free robots run out."""
    free = list(free_robots)
    sold = []
    for task in queue_order(tasks):
        if not free:
            break
        bids = np.array([cost(r, task) for r in free], dtype=float)
        if not np.all(np.isfinite(bids)):
            raise ValueError(f"every bid must be finite, got {bids} for {task.name}")
        k = int(np.argmin(bids))                     # the first minimum: ties go to the lower index
        sold.append((task, free.pop(k), float(bids[k])))
    return sold


def optimal_assignment(cost_matrix) -> tuple[np.ndarray, np.ndarray, float]:
    """The least-total-cost assignment of robots (rows) to tasks (columns) of ``cost_matrix``
    (R, T): (robot indices, task indices, total cost), by ``scipy.optimize.linear_sum_assignment``."""
    from scipy.optimize import linear_sum_assignment

    c = as_float_array("cost_matrix", cost_matrix)
    if c.ndim != 2 or 0 in c.shape:
        raise ValueError(f"cost_matrix must be a non-empty (R, T) matrix, got shape {c.shape}")
    rows, cols = linear_sum_assignment(c)
    return rows, cols, float(c[rows, cols].sum())


def nearest_free(tasks, free_robots, distance) -> list[tuple[Task, int, float]]:
    """The baseline without a market: each free robot, in index order, takes the waiting task whose
    first point is nearest to it by ``distance(robot, task)`` (m) — robots that pick their own work,
    the reverse of the auction, where each task in queue order picks its robot. Returns (task,
    robot, distance) like :func:`auction`, until tasks or free robots run out."""
    left = list(tasks)
    sold = []
    for robot in free_robots:
        if not left:
            break
        d = np.array([distance(robot, t) for t in left], dtype=float)
        if not np.all(np.isfinite(d)):
            raise ValueError(f"every distance must be finite, got {d} for robot {robot}")
        j = int(np.argmin(d))                       # ties: the task first in the list
        sold.append((left.pop(j), robot, float(d[j])))
    return sold
