"""Paper 6, section IV.2: the market-based allocation (Fig. 7) against the optimal assignment."""

import itertools

import numpy as np
import pytest

from course_pkg.restaurant.allocation import Task, auction, optimal_assignment, queue_order


def _tasks():
    return [Task("plate", "plate retrieval", "table 1", "kitchen", 0), Task("meal", "meal delivery", "kitchen", "table 2", 1),
            Task("rec b", "reception", "reception", "table 2", 3), Task("rec a", "reception", "reception", "table 1", 2)]


def test_queue_order_is_priority_then_fifo():
    assert [t.name for t in queue_order(_tasks())] == ["rec a", "rec b", "meal", "plate"]


def test_auction_sells_in_queue_order_to_the_lowest_bid():
    cost = {("rec a", 0): 5.0, ("rec a", 1): 2.0, ("rec a", 2): 9.0,
            ("rec b", 0): 1.0, ("rec b", 2): 1.0, ("meal", 2): 4.0}
    sold = auction(_tasks(), [0, 1, 2], lambda r, t: cost[(t.name, r)])
    assert [(t.name, r, b) for t, r, b in sold] == [("rec a", 1, 2.0), ("rec b", 0, 1.0), ("meal", 2, 4.0)]
    assert auction(_tasks(), [], lambda r, t: 0.0) == []
    with pytest.raises(ValueError, match="bid"):
        auction(_tasks(), [0], lambda r, t: np.inf)


def test_optimal_assignment_is_optimal_and_bounds_the_auction():
    rng = np.random.default_rng(0)
    for _ in range(20):
        c = rng.random((3, 3))
        rows, cols, best = optimal_assignment(c)
        brute = min(sum(c[i, p[i]] for i in range(3)) for p in itertools.permutations(range(3)))
        assert best == pytest.approx(brute)
        tasks = [Task(f"t{j}", "meal delivery", "kitchen", "table 1", j) for j in range(3)]
        sold = auction(tasks, [0, 1, 2], lambda r, t: c[r, t.order])
        assert sum(b for _, _, b in sold) >= best - 1e-12


def test_bad_input():
    with pytest.raises(ValueError, match="kind"):
        Task("x", "dessert", "kitchen", "table 1")
    with pytest.raises(ValueError, match="cost_matrix"):
        optimal_assignment(np.zeros((0, 3)))
