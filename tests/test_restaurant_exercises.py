"""The restaurant chapter's exercises: the references pass their own checks, the cases cover edges,
random inputs and bad inputs, and plausible wrong answers fail with a message naming the failing
input."""

import heapq
import itertools

import nbformat
import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment
from scipy.stats import chi2, norm

from course_pkg.checker import get_exercise, notebook_exercises, run_checks
from course_pkg.paths import repo_root
from course_pkg.restaurant import exercises
from course_pkg.restaurant.graph import dijkstra, shortest_path
from course_pkg.restaurant.kld import kld_sample_size

EX = {e.id: e for e in exercises.EXERCISES}


def _failures(result) -> str:
    """Every failing case's line (the message lists the first few only)."""
    return "\n".join(result.failures)


def test_ids_and_notebook():
    assert list(EX) == ["restaurant.dijkstra_distances", "restaurant.shortest_path", "restaurant.kld_sample_size",
                        "restaurant.auction_winners", "restaurant.dwa_score", "restaurant.action_transition",
                        "restaurant.dwa_command"]
    assert all(e.function == e.id.split(".")[1] for e in exercises.EXERCISES)
    assert [e.id for e in exercises.EXERCISES if e.simulation is not None] == ["restaurant.dwa_command"]
    assert exercises.NOTEBOOKS == {"restaurant": list(EX)}
    assert [e.id for e in notebook_exercises("restaurant")] == list(EX)
    assert get_exercise("restaurant.auction_winners").function == "auction_winners"
    assert EX["restaurant.shortest_path"].reference is shortest_path
    assert EX["restaurant.kld_sample_size"].reference is kld_sample_size


def test_the_label_convention_edge_then_bad_input_then_random():
    """Edge cases first, then the bad inputs (exactly the cases where the reference raises
    ValueError), then the random ones (as tests/test_exercise_definitions.py asks of other chapters)."""
    order = {"edge": 0, "bad input": 1, "random": 2}
    for ex in exercises.EXERCISES:
        cases = ex.cases(11)
        kinds = [next((k for k in order if c.label.startswith(k)), None) for c in cases]
        known = [order[k] for k in kinds if k is not None]
        assert known == sorted(known), ex.id
        assert kinds[-1] == "random", ex.id
        if ex.simulation is None:
            for case, kind in zip(cases, kinds):
                assert (ex.expected(case).error == "ValueError") == (kind == "bad input"), (ex.id, case.label)


@pytest.mark.parametrize("ex", exercises.EXERCISES, ids=lambda e: e.id)
def test_integer_arguments_are_python_ints(ex):
    """The grader sends numpy integers as Python ints: the notebook's check must see the same types."""
    for case in ex.cases(3):
        assert not any(isinstance(a, np.integer) for a in case.args), case.label


def test_dijkstra_reference_is_the_package_distances_and_matches_scipy_on_every_valid_case():
    """scipy.sparse.csgraph's Dijkstra (its own C code: a dense matrix's zeros are "no edge" there too)."""
    from scipy.sparse.csgraph import dijkstra as scipy_dijkstra

    ex = EX["restaurant.dijkstra_distances"]
    n_valid = 0
    for seed in (5, 6):
        for case in ex.cases(seed):
            if case.label.startswith("bad input"):
                continue
            w, s = case.args
            assert np.allclose(ex.reference(w, s), scipy_dijkstra(w, indices=s, directed=True)), case.label
            assert np.array_equal(ex.reference(w, s), dijkstra(w, s)[0])
            n_valid += 1
    assert n_valid >= 30
    unit = next(c for c in ex.cases(0) if "unit weights" in c.label)
    assert ex.expected(unit).value.tolist() == [0, 1, 2, 3, 4, 2, 4, 3]


def _validated(w, source):
    w = np.asarray(w, dtype=float)
    if w.ndim != 2 or w.shape[0] != w.shape[1] or w.shape[0] == 0 or not np.all(np.isfinite(w)) or np.any(w < 0):
        raise ValueError("weights")
    if isinstance(source, bool) or not isinstance(source, (int, np.integer)) or not 0 <= source < len(w):
        raise ValueError("source")
    return w


def test_dijkstra_that_fixes_a_distance_when_first_reached_fails_on_the_detour():
    def first_reached(weights, source):
        w = _validated(weights, source)
        dist = np.full(len(w), np.inf)
        dist[source] = 0.0
        queue = [(0.0, source)]
        while queue:
            d, u = heapq.heappop(queue)
            for v in np.flatnonzero(w[u]):
                if dist[v] == np.inf:
                    dist[v] = d + w[u, v]
                    heapq.heappush(queue, (dist[v], int(v)))
        return dist

    result = run_checks(EX["restaurant.dijkstra_distances"], first_reached)
    assert result.status == "failed" and 0 < result.points < result.max_points
    assert "a long direct edge" in _failures(result) and "expected array([0., 2., 1., 3.])" in _failures(result)
    assert "eq. (1), unit weights" not in _failures(result)           # breadth-first search is right there


def test_dijkstra_with_zero_as_an_edge_or_the_transposed_matrix_fails():
    def zero_is_an_edge(weights, source):
        w = _validated(weights, source)
        n = len(w)
        dist = np.full(n, np.inf)
        dist[source] = 0.0
        done = np.zeros(n, dtype=bool)
        queue = [(0.0, source)]
        while queue:
            d, u = heapq.heappop(queue)
            if done[u]:
                continue
            done[u] = True
            for v in range(n):                                  # every v, w[u, v] = 0 included
                if d + w[u, v] < dist[v]:
                    dist[v] = d + w[u, v]
                    heapq.heappush(queue, (dist[v], v))
        return dist

    result = run_checks(EX["restaurant.dijkstra_distances"], zero_is_an_edge)
    assert result.status == "failed" and "0 means no edge" in _failures(result)
    assert "expected array([0., 6., 5.]), returned array([0., 0., 0.])" in _failures(result)

    transposed = run_checks(EX["restaurant.dijkstra_distances"], lambda w, s: exercises.dijkstra_distances(np.asarray(w).T, s))
    assert transposed.status == "failed" and "one-way cycle" in _failures(transposed)
    assert "expected array([4., 0., 3.]), returned array([2., 0., 3.])" in _failures(transposed)


def test_dijkstra_without_input_checks_fails_the_bad_inputs():
    def unchecked(weights, source):
        return exercises.dijkstra_distances(np.nan_to_num(np.abs(np.asarray(weights, dtype=float)), posinf=0.0),
                                            int(source) % len(weights))

    result = run_checks(EX["restaurant.dijkstra_distances"], unchecked)
    assert result.status == "failed" and "should raise ValueError" in _failures(result)


def test_shortest_path_not_reversed_or_wrapping_negative_targets_fails():
    not_reversed = run_checks(EX["restaurant.shortest_path"], lambda p, t: shortest_path(p, t)[::-1])
    assert not_reversed.status == "failed" and "a chain with source 5" in _failures(not_reversed)

    def wraps(previous, target):
        prev = list(previous)
        return shortest_path(prev, target % len(prev)) if prev else shortest_path(prev, target)

    result = run_checks(EX["restaurant.shortest_path"], wraps)
    assert result.status == "failed" and "target -1 must raise ValueError" in _failures(result)

    def no_cycle_check(previous, target):
        prev = np.asarray(previous, dtype=int)
        if not 0 <= target < len(prev):
            raise ValueError("target")
        path = [int(target)]
        while prev[path[-1]] >= 0 and len(path) <= 3 * len(prev):
            path.append(int(prev[path[-1]]))
        return path[::-1]

    result = run_checks(EX["restaurant.shortest_path"], no_cycle_check)
    assert result.status == "failed" and "cycle" in _failures(result)


def test_shortest_path_walks_scipys_shortest_paths_and_the_random_trees():
    """The reference's path on graphs built here: its edges exist and add up to scipy's distance; on
    the random trees of the cases: each step is a previous[] pointer, from the root to the target."""
    from scipy.sparse.csgraph import dijkstra as scipy_dijkstra

    rng = np.random.default_rng(8)
    for trial in range(20):
        n = int(rng.integers(4, 25))
        w = exercises._geometric_graph(rng, n, int(rng.integers(2, 5)))
        if trial % 2:
            w = exercises._directed(rng, w, 0.3)
        source = int(rng.integers(n))
        dist = scipy_dijkstra(w, indices=source, directed=True)
        prev = dijkstra(w, source)[1]
        for target in range(n):
            path = shortest_path(prev, target)
            if np.isinf(dist[target]):
                assert path == [target] and target != source
                continue
            assert path[0] == source and path[-1] == target and len(set(path)) == len(path)
            assert all(w[a, b] > 0 for a, b in zip(path, path[1:]))
            assert sum(w[a, b] for a, b in zip(path, path[1:])) == pytest.approx(dist[target])
    for case in EX["restaurant.shortest_path"].cases(4):
        if case.label.startswith("random tree"):
            prev, target = case.args
            path = shortest_path(prev, target)
            assert prev[path[0]] == -1 and path[-1] == target
            assert all(prev[b] == a for a, b in zip(path, path[1:]))


def test_kld_reference_approaches_the_exact_chi2_quantile():
    """Table I's M_x is Wilson-Hilferty's approximation of χ²_{k-1, 1-δ} / (2ε): against
    scipy.stats.chi2 its relative error falls as 1/(k − 1) (below 0.2/(k − 1) from k = 4), and k = 2
    gives the hand value 65.8577 (the exact quantile: 66.349)."""
    for k in (4, 6, 11, 30, 101, 1001, 5000):
        for delta in (0.001, 0.01, 0.05, 0.161, 0.3, 0.5, 0.9):
            for eps in (0.01, 0.05, 0.2):
                exact = chi2.ppf(1 - delta, k - 1) / (2 * eps)
                assert abs(kld_sample_size(k, eps, delta) / exact - 1) < 0.2 / (k - 1), (k, delta, eps)
    assert kld_sample_size(2, 0.05, 0.01) == pytest.approx(65.8577, abs=1e-4)
    assert chi2.ppf(0.99, 1) / 0.1 == pytest.approx(66.349, abs=1e-3)
    for case in EX["restaurant.kld_sample_size"].cases(9):
        k, eps, delta = case.args
        if not case.label.startswith("bad input") and k >= 4:
            exact = chi2.ppf(1 - delta, k - 1) / (2 * eps)
            assert abs(EX["restaurant.kld_sample_size"].reference(k, eps, delta) / exact - 1) < 0.2 / (k - 1)


def _kld(k, epsilon, delta, *, power=3, df=None, z=None):
    if isinstance(k, bool) or not isinstance(k, int) or k < 0 or not (np.isfinite(epsilon) and epsilon > 0) \
            or not 0 < delta < 1:
        raise ValueError("bad input")
    if k <= 1:
        return 1.0
    n = k - 1 if df is None else df(k)
    a = 2 / (9 * n)
    zz = norm.ppf(1 - delta) if z is None else z(delta)
    return n / (2 * epsilon) * (1 - a + np.sqrt(a) * zz) ** power


@pytest.mark.parametrize("wrong, label", [
    (lambda k, e, d: _kld(k, e, d, power=2), "k = 2, the first k"),                     # the square, not the cube
    (lambda k, e, d: _kld(k, e, d, df=lambda k: k), "k = 2, the first k"),              # k where k − 1 belongs
    (lambda k, e, d: _kld(k, e, d, z=norm.ppf), "the upper quantile"),                  # z_δ, not z_{1−δ}
    (lambda k, e, d: _kld(k, e, d, z=lambda d: 0.99), "the chapter's ε = 0.05"),        # amcl's kld_z as z
    (lambda k, e, d: _kld(k, e, d) and (1.0 if k <= 1 else chi2.ppf(1 - d, k - 1) / (2 * e)), "exact χ² quantile"),
    (lambda k, e, d: _kld(max(k, 2), e, d), "k = 0, no bin occupied"),                 # no k ≤ 1 convention
])
def test_kld_wrong_formulas_fail(wrong, label):
    result = run_checks(EX["restaurant.kld_sample_size"], wrong)
    assert result.status == "failed", result.message
    if label == "exact χ² quantile":
        assert "expected 65.8577, got 66.349" in _failures(result)
    else:
        assert label in _failures(result)


def test_kld_with_the_square_prints_the_expected_and_the_returned_value():
    result = run_checks(EX["restaurant.kld_sample_size"], lambda k, e, d: _kld(k, e, d, power=2))
    line = next(ln for ln in _failures(result).splitlines() if "k = 2, the first k" in ln)
    assert "kld_sample_size(k=2, epsilon=0.05, delta=0.01)" in line and "expected 65.8577" in line


def test_auction_by_the_optimal_assignment_or_ignoring_priority_fails():
    def hungarian(costs, priorities):
        c = np.asarray(costs, dtype=float)
        winners = np.full(c.shape[1], -1)
        if c.size:
            rows, cols = linear_sum_assignment(c)
            winners[cols] = rows
        return winners

    result = run_checks(EX["restaurant.auction_winners"], hungarian)
    assert result.status == "failed" and "greedy by priority is not optimal" in _failures(result)
    assert "expected array([0, 1]), returned array([1, 0])" in _failures(result)

    fifo_only = run_checks(EX["restaurant.auction_winners"], lambda c, p: exercises.auction_winners(c, np.zeros(len(p), int)))
    assert fifo_only.status == "failed" and "one robot, three tasks" in _failures(fifo_only)

    def unstable(costs, priorities):                          # ranks reversed within a level: LIFO
        p = np.asarray(priorities, dtype=float)
        t = len(p)
        order = np.lexsort((-np.arange(t), p)) if t else np.zeros(0, int)
        out = np.full(t, -1)
        c = np.asarray(costs, dtype=float)
        if c.ndim != 2 or not np.all(np.isfinite(c)) or p.shape != (c.shape[1],) or not np.all(np.isin(p, (0, 1, 2))):
            raise ValueError("bad input")
        free = list(range(c.shape[0]))
        for j in order:
            if not free:
                break
            out[j] = free.pop(int(np.argmin(c[free, j])))
        return out

    result = run_checks(EX["restaurant.auction_winners"], unstable)
    assert result.status == "failed" and "first in first out" in _failures(result)


def _brute_force_market(costs, priorities):
    """The round as an exhaustive search: of every way to give the first min(R, T) tasks of the queue
    (by rank, then arrival) to distinct robots, the one whose (bid, robot) sequence in queue order is
    lexicographically smallest: the most urgent task gets the best bid there is, and so on."""
    c = np.asarray(costs, dtype=float)
    n_robots, n_tasks = c.shape
    queue = sorted(range(n_tasks), key=lambda j: (priorities[j], j))
    sold = queue[:min(n_robots, n_tasks)]
    best = min(itertools.permutations(range(n_robots), len(sold)),
               key=lambda robots: [(c[r, j], r) for r, j in zip(robots, sold)])
    winners = np.full(n_tasks, -1)
    winners[sold] = best
    return winners


def test_auction_reference_is_the_brute_force_market_on_every_valid_case():
    ex = EX["restaurant.auction_winners"]
    n = 0
    for seed in (2, 3, 4):
        for case in ex.cases(seed):
            if not case.label.startswith("bad input"):
                assert ex.reference(*case.args).tolist() == _brute_force_market(*case.args).tolist(), case.label
                n += 1
    assert n >= 30


def test_auction_floor_case_has_an_exact_tie():
    ex = EX["restaurant.auction_winners"]
    floor = ex.cases(0)[0]
    costs, priorities = floor.args
    assert costs.shape == (3, 6) and priorities.tolist() == [0, 0, 1, 1, 2, 2]
    assert costs[0, 1] == costs[2, 1]                                 # R1 and R3 tie for Reception 2
    assert ex.expected(floor).value.tolist() == [1, 0, 2, -1, -1, -1]


def test_stubs_are_not_attempted():
    def stub(*args):
        raise NotImplementedError("Replace this line with your solution.")

    for ex in exercises.EXERCISES:
        assert run_checks(ex, stub).status == "not_attempted"


def test_solutions_are_written_from_the_tables():
    """The solved notebook must not call the package's references (only the checker)."""
    nb = nbformat.read(repo_root() / "solutions" / "restaurant.ipynb", as_version=4)
    code = "\n".join(c.source for c in nb.cells if c.cell_type == "code")
    assert "course_pkg.restaurant" not in code and "from course_pkg.checker import check" in code
    assert nb.metadata["course"] == {"chapter": "restaurant", "notebook": "restaurant", "role": "solution"}
    for ex in exercises.EXERCISES:
        assert f'check("{ex.id}", {ex.function})' in code


# --------------------------------------------------------------------------- dwa_score

def test_dwa_score_reference_is_the_planners_cost_for_every_rollout():
    """The reference, point by point, against dwa_evaluate's vectorised (T3) on the floor."""
    from course_pkg.restaurant.dwa import dwa_evaluate
    from course_pkg.restaurant.world import load_restaurant

    rest = load_restaurant()
    route = np.array([rest.standby[0], rest.circle_points[2], rest.circle_points[1],
                      rest.task_points["reception"][0]])
    score = EX["restaurant.dwa_score"].reference
    n_inf = 0
    for pose, vel in [((6.0, 1.0, np.pi), (0.1, 0.0)), ((3.5, 0.3, -1.5), (0.2, 0.0)), ((7.3, 2.0, 1.5), (0.0, 0.0))]:
        ev = dwa_evaluate(pose, vel, route, route[2], rest.walls)
        ours = np.array([score(t, route, route[2], rest.walls) for t in ev.trajectories])
        assert np.allclose(ours, ev.cost, rtol=1e-9, atol=1e-9, equal_nan=False)
        n_inf += int(np.isinf(ev.cost).sum())
    assert n_inf > 0                      # the scenes include discarded rollouts (near the walls)


def test_dwa_score_reference_agrees_with_pymunk_distances_and_a_dense_path():
    """Every valid case of dwa_score recomputed from pymunk's point queries on the wall segments (their
    surface, half thickness 0.025 m) and the path sampled every millimetre."""
    import pymunk

    ex = EX["restaurant.dwa_score"]
    n_finite = n_inf = 0
    for case in ex.cases(6):
        if case.label.startswith("bad input"):
            continue
        traj, path, goal, walls = (np.asarray(a, dtype=float) for a in case.args)
        walls = walls.reshape(-1, 2, 2)
        if len(walls):
            space = pymunk.Space()
            shapes = [pymunk.Segment(space.static_body, tuple(a), tuple(b), 0.025) for a, b in walls]
            space.add(*shapes)
            space.step(1e-6)
            delta = min(s.point_query(tuple(p)).distance for s in shapes for p in traj[:, :2]) - 0.105
        else:
            delta = np.inf
        expected = ex.reference(*case.args)
        if delta < 0.05:
            assert expected == np.inf, case.label
            n_inf += 1
            continue
        ends = path if len(path) == 1 else np.vstack([np.linspace(a, b, max(2, int(np.linalg.norm(b - a) / 1e-3)))
                                                      for a, b in zip(path[:-1], path[1:])])
        d_path = np.linalg.norm(ends - traj[-1, :2], axis=1).min()
        c_obs = 252 * np.exp(-3 * delta) if delta + 0.105 <= 1.0 else 0.0
        mine = 32 * d_path + 24 * np.linalg.norm(traj[-1, :2] - goal) + 0.01 * c_obs
        assert expected == pytest.approx(mine, abs=0.04), case.label        # d_path sampled to 1 mm: 32 × 1e-3
        n_finite += 1
    assert n_finite >= 10 and n_inf >= 2


def _score(traj, path, goal, walls, *, at_end=False, discard=True):
    traj, path, goal = np.asarray(traj, float), np.asarray(path, float), np.asarray(goal, float)
    walls = np.asarray(walls, float).reshape(-1, 2, 2)
    if traj.ndim != 2 or traj.shape[1] not in (2, 3) or len(traj) == 0 or not np.all(np.isfinite(traj)) or path.shape[-1:] != (2,) \
            or len(path) == 0 or goal.shape != (2,):
        raise ValueError("bad")
    from course_pkg.geometry import distance_to_segments
    from course_pkg.restaurant.path import clearance
    pts = traj[-1:, :2] if at_end else traj[:, :2]
    delta = float(clearance(pts, walls).min())
    if delta < 0.05 and discard:
        return float("inf")
    seg = np.stack([path[:-1], path[1:]], 1) if len(path) > 1 else np.stack([path, path], 1)
    c = 252 * np.exp(-3 * max(delta, 0)) if delta + 0.105 <= 1.0 else 0.0
    return 32 * float(distance_to_segments(traj[-1, :2], seg)) + 24 * float(np.linalg.norm(traj[-1, :2] - goal)) + 0.01 * c


@pytest.mark.parametrize("wrong,label", [
    (lambda *a: _score(*a, at_end=True), "the closest approach is in the middle"),
    (lambda *a: _score(*a, discard=False), "safety margin"),
])
def test_dwa_score_wrong_obstacle_terms_fail(wrong, label):
    assert run_checks(EX["restaurant.dwa_score"], _score).status == "passed"     # the right one passes
    result = run_checks(EX["restaurant.dwa_score"], wrong)
    assert result.status == "failed" and label in _failures(result)


# --------------------------------------------------------------------------- action_transition

def _transition(state, event, drop=()):
    table = {("PENDING", "accept"): "ACTIVE", ("RECALLING", "accept"): "PREEMPTING",
             ("PENDING", "reject"): "REJECTED", ("RECALLING", "reject"): "REJECTED",
             ("PENDING", "cancel_request"): "RECALLING", ("ACTIVE", "cancel_request"): "PREEMPTING",
             ("PENDING", "cancel"): "RECALLED", ("RECALLING", "cancel"): "RECALLED",
             ("ACTIVE", "cancel"): "PREEMPTED", ("PREEMPTING", "cancel"): "PREEMPTED",
             ("ACTIVE", "succeed"): "SUCCEEDED", ("PREEMPTING", "succeed"): "SUCCEEDED",
             ("ACTIVE", "abort"): "ABORTED", ("PREEMPTING", "abort"): "ABORTED"}
    if (state, event) in drop or (state, event) not in table:
        raise ValueError(f"{event} in {state}")
    return table[(state, event)]


def test_action_transition_an_independent_table_passes_and_plausible_wrong_ones_fail():
    ex = EX["restaurant.action_transition"]
    assert run_checks(ex, _transition).status == "passed"
    strict = run_checks(ex, lambda s, e: _transition(s, e, drop={("PENDING", "cancel"), ("PREEMPTING", "succeed")}))
    assert strict.status == "failed" and "PENDING + cancel" in _failures(strict)

    def no_op(state, event):                 # actionlib's quiet "return False": the state unchanged
        try:
            return _transition(state, event)
        except ValueError:
            return state
    lax = run_checks(ex, no_op)
    assert lax.status == "failed" and "cancel_request in PREEMPTING" in _failures(lax)
