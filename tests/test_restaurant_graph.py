"""Paper 6, sections IV.1/IV.3: the floor's graph (eq. 1) and Dijkstra (Table II) against scipy."""

import numpy as np
import pytest
from scipy.sparse.csgraph import dijkstra as scipy_dijkstra

from course_pkg.planar import cast_rays
from course_pkg.restaurant.bench import geometric_graph
from course_pkg.restaurant.graph import dijkstra, route, shortest_path
from course_pkg.restaurant.world import load_restaurant


def test_adjacency_is_symmetric_and_edges_clear_the_walls():
    r = load_restaurant()
    a = r.adjacency_matrix()
    assert a.shape == (8, 8) and np.array_equal(a, a.T) and np.all(np.diag(a) == 0)
    space = r.build_space()
    for i, j in r.edges:                       # every edge of the graph is a free straight line
        p, q = r.circle_points[i], r.circle_points[j]
        d = np.linalg.norm(q - p)
        assert cast_rays(space, p, [np.arctan2(*(q - p)[::-1])], d)[0] == pytest.approx(d)
    for name, (pos, via) in list(r.task_points.items()) + [("standby", r.standby)]:
        q = r.circle_points[via]
        d = np.linalg.norm(q - pos)
        assert cast_rays(space, pos, [np.arctan2(*(q - pos)[::-1])], d)[0] == pytest.approx(d), name


@pytest.mark.parametrize("seed", range(5))
def test_dijkstra_equals_scipy(seed):
    rng = np.random.default_rng(seed)
    w = geometric_graph(60, rng, k=3)
    w[rng.random(w.shape) < 0.3] = 0.0                       # directed, maybe disconnected
    for s in (0, 7, 59):
        ours, prev = dijkstra(w, s)
        assert np.allclose(ours, scipy_dijkstra(w, indices=s, directed=True))
        for t in np.flatnonzero(np.isfinite(ours)):          # the paths are real and as long as claimed
            path = shortest_path(prev, t)
            assert path[0] == s and path[-1] == t
            assert sum(w[u, v] for u, v in zip(path, path[1:])) == pytest.approx(ours[t])


def test_unit_graph_counts_hops_and_unreachable():
    r = load_restaurant()
    d, prev = dijkstra(r.adjacency_matrix(), 0)
    assert d.tolist() == [0, 1, 2, 3, 4, 2, 4, 3]
    w = np.zeros((3, 3))
    w[0, 1] = 1.0
    d, prev = dijkstra(w, 0)
    assert d[2] == np.inf and shortest_path(prev, 2) == [2] and prev[2] == -1


def test_route_goes_through_circle_points():
    r = load_restaurant()
    pts, length = route(r, "kitchen", "table 3")
    assert np.allclose(pts[0], r.task_points["kitchen"][0]) and np.allclose(pts[-1], r.task_points["table 3"][0])
    assert np.allclose(pts[1:-1], r.circle_points[[4, 3, 6]])
    assert length == pytest.approx(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))


@pytest.mark.parametrize("bad,match", [(np.ones((2, 3)), "weights"), (-np.ones((2, 2)), "weights"),
                                       (np.full((2, 2), np.nan), "weights")])
def test_bad_weights(bad, match):
    with pytest.raises(ValueError, match=match):
        dijkstra(bad, 0)


def test_bad_source_and_points():
    with pytest.raises(ValueError, match="source"):
        dijkstra(np.zeros((2, 2)), 2)
    with pytest.raises(ValueError, match="unknown point"):
        route(load_restaurant(), "bar", "kitchen")


def test_shortest_path_checks_its_input():
    for bad_prev in ([0.5, -1], [3, -1], [-2, -1]):
        with pytest.raises(ValueError, match="previous"):
            shortest_path(np.array(bad_prev), 0)
    with pytest.raises(ValueError, match="target"):
        shortest_path(np.array([-1, 0]), True)
    with pytest.raises(ValueError, match="cycle"):
        shortest_path(np.array([1, 0]), 0)
