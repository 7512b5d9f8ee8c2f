"""Section IV.1 and IV.3: shortest paths on the graph of transition points — Dijkstra (Table II).

The global planner of the paper's navigation stack (Fig. 4) is Dijkstra's algorithm, printed as
Table II: every vertex starts at distance ∞ except the source (0); repeatedly take the unvisited
vertex u of smallest distance and relax each neighbour v, dist[v] ← min(dist[v], dist[u] + w(u, v)),
remembering previous[v] = u. With a binary heap for Q ("decrease-key" done lazily: push the new
distance, skip stale entries) it costs O((V + E) log V).

The robots move between the eight circle points of Fig. 8(f), whose adjacency matrix (1) the paper
describes (1 = connected, at distance 1) but does not print; ``models/restaurant_world.json`` holds
ours. :func:`route` plans task point → circle point → … → circle point → task point.
"""

from __future__ import annotations

import heapq

import numpy as np

from course_pkg.validation import as_float_array


def _weights(weights) -> np.ndarray:
    w = as_float_array("weights", weights)
    if w.ndim != 2 or w.shape[0] != w.shape[1] or w.shape[0] == 0:
        raise ValueError(f"weights must be a square (V, V) matrix, got shape {w.shape}")
    if np.any(w < 0):
        raise ValueError("weights must be non-negative (0 = no edge)")
    return w


def _csr(weights):
    """(V, indptr, indices, data) of a ``scipy.sparse`` matrix, validated; None for anything else."""
    try:
        from scipy.sparse import issparse
    except ImportError:  # pragma: no cover - scipy is a dependency
        return None
    if not issparse(weights):
        return None
    if weights.ndim != 2 or weights.shape[0] != weights.shape[1] or weights.shape[0] == 0:
        raise ValueError(f"weights must be a square (V, V) matrix, got shape {weights.shape}")
    m = weights.tocsr()
    data = np.asarray(m.data, dtype=float)
    if np.any(data < 0) or not np.all(np.isfinite(data)):
        raise ValueError("weights must be finite and non-negative (0 = no edge)")
    return m.shape[0], m.indptr, m.indices, data


def dijkstra(weights, source: int) -> tuple[np.ndarray, np.ndarray]:
    """Table II: shortest distances from ``source`` over the graph ``weights`` (V, V), where
    ``weights[u, v] > 0`` is the length of edge u → v and 0 means no edge. ``weights`` is a dense
    array, as Table II reads it, or a ``scipy.sparse`` matrix (the map grid's 30 080 cells: a dense
    matrix would be 7 GB); the loop is the same.

    Returns ``dist`` (V,) (∞ where unreachable) and ``previous`` (V,) int, −1 for the source and
    unreachable vertices.
    """
    sparse = _csr(weights)
    if sparse is None:
        w = _weights(weights)
        n = len(w)
        rows = [np.flatnonzero(row) for row in w]
        neighbours = [(r, w[u, r]) for u, r in enumerate(rows)]
    else:
        n, indptr, indices, data = sparse
    if isinstance(source, bool) or not isinstance(source, (int, np.integer)) or not 0 <= source < n:
        raise ValueError(f"source must be a vertex index in 0..{n - 1}, got {source!r}")
    dist = np.full(n, np.inf)
    previous = np.full(n, -1, dtype=int)
    dist[source] = 0.0
    done = np.zeros(n, dtype=bool)
    dist_l, prev_l = dist.tolist(), previous.tolist()       # Python lists: ~5x faster to index in the loop
    queue = [(0.0, int(source))]
    while queue:
        d, u = heapq.heappop(queue)
        if done[u]:
            continue                                  # a stale entry: u was reached more cheaply
        done[u] = True
        if sparse is None:
            vs, ws = neighbours[u]
        else:
            a, b = indptr[u], indptr[u + 1]
            vs, ws = indices[a:b], data[a:b]
        for v, wuv in zip(vs.tolist(), ws.tolist()):
            if wuv == 0:
                continue                              # an explicit zero is no edge
            alt = d + wuv
            if alt < dist_l[v]:
                dist_l[v] = alt
                prev_l[v] = u
                heapq.heappush(queue, (alt, v))
    return np.array(dist_l, dtype=float), np.array(prev_l, dtype=int)


def shortest_path(previous, target: int) -> list[int]:
    """The vertices from the source to ``target`` read back through ``previous`` (V,) (as
    :func:`dijkstra` returns it: −1 marks the source and unreachable vertices). ``previous`` alone
    cannot tell the two apart: an unreachable target gives ``[target]``, so check its distance.
    """
    prev = np.asarray(previous)
    if prev.ndim != 1 or prev.size == 0 or not np.issubdtype(prev.dtype, np.integer):
        raise ValueError(f"previous must be a non-empty 1-D integer array, got {prev!r}")
    if np.any((prev < -1) | (prev >= len(prev))):
        raise ValueError("previous must hold vertex indices or -1")
    if isinstance(target, bool) or not isinstance(target, (int, np.integer)) or not 0 <= target < len(prev):
        raise ValueError(f"target must be a vertex index in 0..{len(prev) - 1}, got {target!r}")
    path = [int(target)]
    while prev[path[-1]] >= 0:
        path.append(int(prev[path[-1]]))
        if len(path) > len(prev):
            raise ValueError("previous has a cycle")
    return path[::-1]


def route(restaurant, start: str | tuple, goal: str | tuple, weights=None) -> tuple[np.ndarray, float]:
    """Waypoints (K, 2) (m) and length (m) of the robot's route between two named points of the
    floor (task point names, or "standby"), through the circle points on the shortest path of
    ``weights`` (default: the metric graph, edges weighted by their length).

    A point is a name or a pair (position (2,), circle index). The route leaves the start by its
    circle point and enters the goal by its circle point, as Fig. 8 prescribes.
    """
    w = restaurant.metric_weights() if weights is None else _weights(weights)
    a_pos, a_via = _point(restaurant, start)
    b_pos, b_via = _point(restaurant, goal)
    dist, prev = dijkstra(w, a_via)
    nodes = shortest_path(prev, b_via)
    if not nodes or nodes[0] != a_via:
        raise ValueError(f"no route from {start!r} to {goal!r}")
    pts = np.vstack([a_pos, restaurant.circle_points[nodes], b_pos])
    return pts, float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))


def _point(restaurant, p):
    if isinstance(p, str):
        if p == "standby":
            return restaurant.standby
        if p not in restaurant.task_points:
            raise ValueError(f"unknown point {p!r}: one of standby, {', '.join(restaurant.task_points)}")
        return restaurant.task_points[p]
    pos, via = p
    return as_float_array("point", pos, (2,)), int(via)
