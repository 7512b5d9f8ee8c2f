"""The floor as a ROS ``map_server`` map, and what the navigation stack computes from it.

ROS robots do not see wall segments: they load an occupancy grid, ``map.pgm`` + ``map.yaml``
(``map_server``'s format), and both AMCL and the global planner work on its cells. This module

* writes the floor of ``models/restaurant_world.json`` as ``models/restaurant_map.pgm`` +
  ``models/restaurant_map.yaml`` (:func:`rasterize`, :func:`write_map`, :func:`generate_map_files`;
  0.05 m per cell, a cell is occupied when its centre is within the wall's half thickness plus half
  a cell of a wall's centre line, free inside the outer walls, unknown outside them);
* reads that format back (:func:`load_map`), as ``map_server`` does: with p = (255 − v)/255 for a
  pixel value v (``negate: 0``), a cell is occupied if p > ``occupied_thresh``, free if
  p < ``free_thresh``, unknown otherwise; the image's first row is the top of the map (largest y);
* computes AMCL's likelihood field, the distance (m) of every cell to the nearest occupied cell,
  with ``scipy.ndimage.distance_transform_edt`` (:func:`obstacle_distance`; amcl's
  ``map_update_cspace`` does the same up to ``laser_likelihood_max_dist``);
* plans on the grid (:class:`GridPlanner`): the cells a robot disc of radius r can stand on
  (free, more than r from every occupied cell: the costmap's inscribed inflation) joined to their 8
  neighbours by edges of length h or h√2 (h the resolution), shortest paths by
  ``scipy.sparse.csgraph.dijkstra`` — the graph the hand-written Dijkstra of Table II is compared
  with on the map grid (``bench restaurant``, ``tests/test_restaurant_map.py``).

Units: m. Arrays are indexed [row, column] = [y, x] with row 0 at the map's origin (lowest y),
as ROS's ``nav_msgs/OccupancyGrid`` stores them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from course_pkg.geometry import squared_distance_to_segments
from course_pkg.paths import model_path
from course_pkg.validation import as_float_array, non_negative, positive

#: ROS OccupancyGrid cell values.
FREE, OCCUPIED, UNKNOWN = 0, 100, -1
#: Pixel values map_saver writes: occupied black, free white (254), unknown grey.
PIXEL = {FREE: 254, OCCUPIED: 0, UNKNOWN: 205}
#: The committed map's resolution (m per cell) and the margin of unknown cells around the floor (m).
RESOLUTION = 0.05
MARGIN = 0.5
MAP_NAME = "restaurant_map"


@dataclass(frozen=True)
class OccupancyMap:
    """``cells`` (ny, nx) int8 of :data:`FREE` / :data:`OCCUPIED` / :data:`UNKNOWN`, row 0 at y =
    ``origin[1]``; ``resolution`` (m per cell); ``origin`` (x, y, yaw) of the lower-left corner of
    cell [0, 0] (m, rad; yaw must be 0 here, as the course's maps are axis-aligned)."""

    cells: np.ndarray
    resolution: float
    origin: tuple

    @property
    def shape(self) -> tuple:
        return self.cells.shape

    def cell_centres(self) -> np.ndarray:
        """(ny, nx, 2) world coordinates (m) of every cell's centre."""
        ny, nx = self.cells.shape
        x = self.origin[0] + (np.arange(nx) + 0.5) * self.resolution
        y = self.origin[1] + (np.arange(ny) + 0.5) * self.resolution
        xx, yy = np.meshgrid(x, y)
        return np.stack([xx, yy], axis=-1)

    def cell_of(self, xy) -> np.ndarray:
        """[row, column] (..., 2) int of the cells holding the points ``xy`` (..., 2) (m); may lie
        outside the grid (check with :meth:`contains`)."""
        p = np.asarray(xy, dtype=float)
        col = np.floor((p[..., 0] - self.origin[0]) / self.resolution).astype(int)
        row = np.floor((p[..., 1] - self.origin[1]) / self.resolution).astype(int)
        return np.stack([row, col], axis=-1)

    def contains(self, rc) -> np.ndarray:
        rc = np.asarray(rc)
        return (rc[..., 0] >= 0) & (rc[..., 0] < self.cells.shape[0]) & (rc[..., 1] >= 0) & \
            (rc[..., 1] < self.cells.shape[1])

    def centre(self, rc) -> np.ndarray:
        """World coordinates (..., 2) (m) of the centres of cells ``rc`` (..., 2) [row, column]."""
        rc = np.asarray(rc, dtype=float)
        return np.stack([self.origin[0] + (rc[..., 1] + 0.5) * self.resolution,
                         self.origin[1] + (rc[..., 0] + 0.5) * self.resolution], axis=-1)


def rasterize(restaurant=None, resolution: float = RESOLUTION, margin: float = MARGIN,
              wall_radius: float = 0.025) -> OccupancyMap:
    """The floor's walls on a grid of ``resolution`` (m) covering the walls' bounding box plus
    ``margin`` (m) of unknown cells: occupied where a cell's centre is within ``wall_radius`` +
    ``resolution``/2 of a wall's centre line (the wall, ``wall_radius`` thick on each side, covers
    part of the cell), free inside the outer walls' box, unknown outside."""
    from course_pkg.restaurant.world import load_restaurant

    rest = load_restaurant() if restaurant is None else restaurant
    h = positive("resolution", resolution)
    margin = non_negative("margin", margin)
    wr = non_negative("wall_radius", wall_radius)
    lo = rest.walls.reshape(-1, 2).min(axis=0)
    hi = rest.walls.reshape(-1, 2).max(axis=0)
    origin = lo - margin
    nx, ny = (int(n) for n in np.ceil(np.round((hi + margin - origin) / h, 9)).astype(int))
    empty = OccupancyMap(np.zeros((ny, nx), np.int8), h, (float(origin[0]), float(origin[1]), 0.0))
    centres = empty.cell_centres().reshape(-1, 2)
    d = np.sqrt(squared_distance_to_segments(centres, rest.walls)).reshape(ny, nx)
    inside = np.all((empty.cell_centres() > lo) & (empty.cell_centres() < hi), axis=-1)
    cells = np.where(inside, FREE, UNKNOWN).astype(np.int8)
    cells[d <= wr + 0.5 * h + 1e-9] = OCCUPIED
    return OccupancyMap(cells, h, empty.origin)


def _yaml_text(image: str, m: OccupancyMap) -> str:
    return (f"image: {image}\n"
            f"resolution: {m.resolution:.6g}\n"
            f"origin: [{m.origin[0]:.6g}, {m.origin[1]:.6g}, {m.origin[2]:.6g}]\n"
            "negate: 0\n"
            "occupied_thresh: 0.65\n"
            "free_thresh: 0.196\n")


def write_map(m: OccupancyMap, yaml_path) -> None:
    """Write ``m`` as map_saver does: ``yaml_path`` and, beside it, the binary PGM (P5) its
    ``image`` key names (same stem), occupied 0, free 254, unknown 205, top row first."""
    yaml_path = Path(yaml_path)
    pgm = yaml_path.with_suffix(".pgm")
    ny, nx = m.cells.shape
    img = np.full(m.cells.shape, PIXEL[UNKNOWN], np.uint8)
    img[m.cells == FREE] = PIXEL[FREE]
    img[m.cells == OCCUPIED] = PIXEL[OCCUPIED]
    header = f"P5\n# CREATOR: course_pkg.restaurant.map_server {m.resolution:.3f} m/pix\n{nx} {ny}\n255\n"
    pgm.write_bytes(header.encode("ascii") + img[::-1].tobytes())
    yaml_path.write_text(_yaml_text(pgm.name, m), encoding="utf-8")


def generate_map_files(directory=None) -> Path:
    """Rasterize ``models/restaurant_world.json`` and write ``restaurant_map.yaml`` + ``.pgm`` into
    ``directory`` (default: ``models/``, where the committed files live). Returns the YAML path."""
    directory = model_path("restaurant_world.json").parent if directory is None else Path(directory)
    path = directory / f"{MAP_NAME}.yaml"
    write_map(rasterize(), path)
    return path


def _read_pgm(path: Path) -> np.ndarray:
    """A PGM image (P5 binary or P2 text, maxval ≤ 255) as (rows, columns) uint8, top row first."""
    data = path.read_bytes()
    tokens, pos = [], 0
    while len(tokens) < 4:
        while pos < len(data) and data[pos:pos + 1].isspace():
            pos += 1
        if pos >= len(data):
            raise ValueError(f"image {path.name}: truncated PGM header")
        if data[pos:pos + 1] == b"#":
            end = data.find(b"\n", pos)
            pos = len(data) if end < 0 else end + 1
            continue
        end = pos
        while end < len(data) and not data[end:end + 1].isspace():
            end += 1
        tokens.append(data[pos:end])
        pos = end
    magic = tokens[0]
    if magic not in (b"P5", b"P2"):
        raise ValueError(f"image {path.name}: not a PGM (magic {magic!r}, expected P5 or P2)")
    try:
        width, height, maxval = (int(t) for t in tokens[1:])
    except ValueError:
        raise ValueError(f"image {path.name}: malformed PGM header {tokens!r}") from None
    if width <= 0 or height <= 0 or not 0 < maxval <= 255:
        raise ValueError(f"image {path.name}: bad size {width}x{height} or maxval {maxval} (8-bit only)")
    if magic == b"P5":
        body = data[pos + 1:]
        if len(body) != width * height:
            raise ValueError(f"image {path.name}: {len(body)} bytes of pixels, expected {width * height}")
        img = np.frombuffer(body, np.uint8).reshape(height, width)
    else:
        try:
            vals = np.array(data[pos:].split(), dtype=int)
        except ValueError:
            raise ValueError(f"image {path.name}: non-numeric pixel in a P2 PGM") from None
        if vals.size != width * height or vals.min(initial=0) < 0 or vals.max(initial=0) > maxval:
            raise ValueError(f"image {path.name}: {vals.size} pixels, expected {width * height} in 0..{maxval}")
        img = vals.reshape(height, width).astype(np.uint8)
    return (img.astype(float) * (255.0 / maxval)).round().astype(np.uint8) if maxval != 255 else img


def load_map(yaml_path=None) -> OccupancyMap:
    """Read a map_server map: the YAML (keys ``image``, ``resolution``, ``origin`` required;
    ``negate``, ``occupied_thresh``, ``free_thresh`` optional with map_server's defaults 0, 0.65,
    0.196) and the PGM it names (relative to the YAML's folder). ``ValueError`` naming the key or
    the file for anything malformed. Default: the committed ``models/restaurant_map.yaml``."""
    import yaml

    path = model_path(f"{MAP_NAME}.yaml") if yaml_path is None else Path(yaml_path)
    try:
        meta = yaml.safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as e:
        raise ValueError(f"yaml_path: {path.name} is not valid YAML ({e.__class__.__name__})") from None
    if not isinstance(meta, dict):
        raise ValueError(f"yaml_path: {path.name} must hold a mapping, got {type(meta).__name__}")
    for key in ("image", "resolution", "origin"):
        if key not in meta:
            raise ValueError(f"{key}: missing from {path.name}")
    if not isinstance(meta["image"], str) or not meta["image"]:
        raise ValueError(f"image: must be a file name, got {meta['image']!r}")
    try:
        h = positive("resolution", meta["resolution"])
    except (TypeError, ValueError) as e:
        raise ValueError(f"resolution: {e}") from None
    origin = meta["origin"]
    if not isinstance(origin, list) or len(origin) != 3:
        raise ValueError(f"origin: must be [x, y, yaw], got {origin!r}")
    try:
        origin = tuple(float(v) for v in as_float_array("origin", origin, (3,)))
    except (TypeError, ValueError):
        raise ValueError(f"origin: must be three finite numbers, got {meta['origin']!r}") from None
    if origin[2] != 0.0:
        raise ValueError(f"origin: a rotated map (yaw {origin[2]}) is not supported")
    negate = meta.get("negate", 0)
    if negate not in (0, 1):
        raise ValueError(f"negate: must be 0 or 1, got {negate!r}")
    occ_t, free_t = meta.get("occupied_thresh", 0.65), meta.get("free_thresh", 0.196)
    for key, v in (("occupied_thresh", occ_t), ("free_thresh", free_t)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0.0 <= v <= 1.0:
            raise ValueError(f"{key}: must be a number in [0, 1], got {v!r}")
    if not free_t < occ_t:
        raise ValueError(f"free_thresh: must be below occupied_thresh, got {free_t} >= {occ_t}")
    image = path.parent / meta["image"]
    if not image.is_file():
        raise ValueError(f"image: {meta['image']!r} not found beside {path.name}")
    img = _read_pgm(image)
    p = img / 255.0 if negate else (255.0 - img) / 255.0
    cells = np.full(img.shape, UNKNOWN, np.int8)
    cells[p > occ_t] = OCCUPIED
    cells[p < free_t] = FREE
    return OccupancyMap(cells[::-1].copy(), h, origin)


@lru_cache(maxsize=1)
def restaurant_map() -> OccupancyMap:
    """The committed map, loaded once (do not modify its array)."""
    return load_map()


def obstacle_distance(m: OccupancyMap) -> np.ndarray:
    """AMCL's likelihood field: the distance (m) from each cell's centre to the nearest occupied
    cell's centre, (ny, nx), by ``scipy.ndimage.distance_transform_edt`` (exact Euclidean, in cells,
    times the resolution); 0 on occupied cells. Unknown cells are not obstacles (amcl's too)."""
    from scipy.ndimage import distance_transform_edt

    occupied = m.cells == OCCUPIED
    if not occupied.any():
        return np.full(m.cells.shape, np.inf)
    return distance_transform_edt(~occupied) * m.resolution


class GridPlanner:
    """Shortest paths on the map grid (see the module docstring) for a robot disc of ``radius`` (m).

    ``traversable`` (ny, nx) bool: free and more than ``radius`` from every occupied cell;
    ``graph`` the (N, N) ``scipy.sparse.csr_matrix`` of the 8-connected traversable cells, N = ny·nx
    (untraversable cells have no edges); a diagonal step needs both side cells traversable (no corner
    cutting).
    """

    def __init__(self, m: OccupancyMap | None = None, radius: float = 0.105):
        from scipy.sparse import csr_matrix

        self.map = restaurant_map() if m is None else m
        self.radius = non_negative("radius", radius)
        self.distance = obstacle_distance(self.map)
        self.traversable = (self.map.cells == FREE) & (self.distance > self.radius)
        ny, nx = self.map.cells.shape
        idx = np.arange(ny * nx).reshape(ny, nx)
        ok = self.traversable
        h = self.map.resolution
        rows, cols, w = [], [], []
        for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
            r0, r1 = max(0, -dr), ny - max(0, dr)
            c0, c1 = max(0, -dc), nx - max(0, dc)
            a = ok[r0:r1, c0:c1] & ok[r0 + dr:r1 + dr, c0 + dc:c1 + dc]
            if dr and dc:   # both cells beside a diagonal step must be open too
                a &= ok[r0 + dr:r1 + dr, c0:c1] & ok[r0:r1, c0 + dc:c1 + dc]
            u = idx[r0:r1, c0:c1][a]
            v = idx[r0 + dr:r1 + dr, c0 + dc:c1 + dc][a]
            length = h * (math.sqrt(2.0) if dr and dc else 1.0)
            rows += [u, v]
            cols += [v, u]
            w += [np.full(len(u), length)] * 2
        self.graph = csr_matrix((np.concatenate(w), (np.concatenate(rows), np.concatenate(cols))),
                                shape=(ny * nx, ny * nx))

    def vertex(self, xy, name: str = "point") -> int:
        """The graph vertex of the cell holding ``xy`` (2,) (m); ``ValueError`` if it is off the map
        or not traversable (inside an obstacle, closer than the radius to one, or unknown)."""
        p = as_float_array(name, xy, (2,))
        rc = self.map.cell_of(p)
        if not self.map.contains(rc):
            raise ValueError(f"{name}: ({p[0]:g}, {p[1]:g}) is off the map")
        if not self.traversable[rc[0], rc[1]]:
            what = {FREE: f"within {self.radius:g} m of an obstacle", OCCUPIED: "inside an obstacle",
                    UNKNOWN: "outside the floor"}[int(self.map.cells[rc[0], rc[1]])]
            raise ValueError(f"{name}: ({p[0]:g}, {p[1]:g}) is {what}")
        return int(rc[0] * self.map.cells.shape[1] + rc[1])

    def distances(self, start) -> np.ndarray:
        """Path lengths (m) from ``start`` (2,) to every cell, (ny, nx), ∞ where unreachable."""
        from scipy.sparse.csgraph import dijkstra

        d = dijkstra(self.graph, directed=False, indices=self.vertex(start, "start"))
        return d.reshape(self.map.cells.shape)

    def plan(self, start, goal) -> tuple[np.ndarray, float]:
        """The shortest 8-connected path from ``start`` (2,) to ``goal`` (2,) (m): (waypoints (K, 2)
        — ``start``, the cell centres between, ``goal`` — and its length along the cells, m).
        ``ValueError`` when either end is not traversable or the goal is unreachable."""
        from scipy.sparse.csgraph import dijkstra

        s, g = self.vertex(start, "start"), self.vertex(goal, "goal")
        dist, pred = dijkstra(self.graph, directed=False, indices=s, return_predecessors=True)
        if not np.isfinite(dist[g]):
            raise ValueError(f"goal: ({goal[0]:g}, {goal[1]:g}) is unreachable from the start")
        chain = [g]
        while chain[-1] != s:
            chain.append(int(pred[chain[-1]]))
        nx = self.map.cells.shape[1]
        rc = np.array([[v // nx, v % nx] for v in chain[::-1]])
        pts = self.map.centre(rc)
        pts[0], pts[-1] = np.asarray(start, float), np.asarray(goal, float)
        return pts, float(dist[g])
