"""The floor as a map_server map (models/restaurant_map.pgm + .yaml), its likelihood field and the
grid planner (course_pkg.restaurant.map_server)."""

import numpy as np
import pytest
from scipy.sparse.csgraph import dijkstra as scipy_dijkstra

from course_pkg.geometry import distance_to_segments
from course_pkg.paths import model_path
from course_pkg.restaurant.graph import dijkstra
from course_pkg.restaurant.kld import KLDSamplingMCL, LikelihoodField
from course_pkg.restaurant.map_server import (FREE, OCCUPIED, UNKNOWN, GridPlanner, OccupancyMap, generate_map_files,
                                              load_map, obstacle_distance, rasterize, restaurant_map, write_map)
from course_pkg.restaurant.world import load_restaurant


def test_committed_map_is_what_the_world_file_generates(tmp_path):
    yaml_path = generate_map_files(tmp_path)
    for suffix in (".yaml", ".pgm"):
        committed = model_path("restaurant_map" + suffix).read_bytes()
        assert (tmp_path / ("restaurant_map" + suffix)).read_bytes() == committed, \
            f"models/restaurant_map{suffix} is stale: regenerate it with map_server.generate_map_files()"
    assert np.array_equal(load_map(yaml_path).cells, rasterize().cells)


def test_map_matches_the_walls_and_the_map_server_conventions():
    m = restaurant_map()
    assert m.resolution == 0.05 and m.origin == (-0.5, -0.5, 0.0) and m.shape == (160, 188)
    centres = m.cell_centres()
    d = distance_to_segments(centres, load_restaurant().walls)
    # occupied exactly where the 5 cm thick wall reaches into the cell (centre within 2.5 + 2.5 cm)
    assert np.array_equal(m.cells == OCCUPIED, d <= 0.05 + 1e-9)
    inside = np.all((centres > 0) & (centres < [8.4, 7.0]), axis=-1)
    assert np.all(m.cells[inside & (d > 0.05 + 1e-9)] == FREE)
    assert np.all(m.cells[~inside & (d > 0.05 + 1e-9)] == UNKNOWN)
    # row 0 is the bottom of the map: the image's top row (read independently with Pillow) is y = 7.5 m
    from PIL import Image

    img = np.array(Image.open(model_path("restaurant_map.pgm")))
    assert img.shape == m.shape and np.array_equal(img[::-1] == 0, m.cells == OCCUPIED)
    assert m.cells[tuple(m.cell_of((2.1, 5.32)))] == OCCUPIED    # table 1's edge
    assert m.cells[tuple(m.cell_of((2.1, 4.9)))] == FREE


def test_write_and_load_round_trip_and_negate(tmp_path):
    rng = np.random.default_rng(0)
    cells = rng.choice(np.array([FREE, OCCUPIED, UNKNOWN], np.int8), size=(7, 11))
    m = OccupancyMap(cells, 0.1, (1.0, -2.0, 0.0))
    write_map(m, tmp_path / "m.yaml")
    back = load_map(tmp_path / "m.yaml")
    assert np.array_equal(back.cells, cells) and back.resolution == 0.1 and back.origin == (1.0, -2.0, 0.0)
    # negate: 1 reads p = v / 255: white (254) and grey (205, p = 0.80) occupied, black free
    text = (tmp_path / "m.yaml").read_text().replace("negate: 0", "negate: 1")
    (tmp_path / "n.yaml").write_text(text)
    neg = load_map(tmp_path / "n.yaml")
    assert np.array_equal(neg.cells == OCCUPIED, cells != OCCUPIED)
    assert np.array_equal(neg.cells == FREE, cells == OCCUPIED)


@pytest.mark.parametrize("edit, match", [
    (lambda y: y.replace("resolution: 0.1\n", ""), "resolution: missing"),
    (lambda y: y.replace("resolution: 0.1", "resolution: -1"), "resolution"),
    (lambda y: y.replace("origin: [1, -2, 0]", "origin: [1, 2]"), "origin"),
    (lambda y: y.replace("origin: [1, -2, 0]", "origin: [1, -2, 0.5]"), "rotated"),
    (lambda y: y.replace("image: m.pgm", "image: none.pgm"), "image"),
    (lambda y: y.replace("negate: 0", "negate: 2"), "negate"),
    (lambda y: y.replace("free_thresh: 0.196", "free_thresh: 0.9"), "free_thresh"),
    (lambda y: y + "  bad: [\n", "not valid YAML"),
    (lambda y: "- a list\n", "mapping"),
])
def test_malformed_yaml_is_a_value_error(tmp_path, edit, match):
    write_map(OccupancyMap(np.zeros((3, 4), np.int8), 0.1, (1.0, -2.0, 0.0)), tmp_path / "m.yaml")
    (tmp_path / "m.yaml").write_text(edit((tmp_path / "m.yaml").read_text()))
    with pytest.raises(ValueError, match=match):
        load_map(tmp_path / "m.yaml")


@pytest.mark.parametrize("data, match", [
    (b"P6\n4 3\n255\n" + bytes(36), "not a PGM"),
    (b"P5\n4 3\n255\n" + bytes(5), "bytes of pixels"),
    (b"P5\n4\n", "truncated"),
    (b"P5\n4 x\n255\n" + bytes(12), "malformed"),
    (b"P5\n4 3\n65535\n" + bytes(24), "8-bit"),
])
def test_malformed_pgm_is_a_value_error(tmp_path, data, match):
    write_map(OccupancyMap(np.zeros((3, 4), np.int8), 0.1, (1.0, -2.0, 0.0)), tmp_path / "m.yaml")
    (tmp_path / "m.pgm").write_bytes(data)
    with pytest.raises(ValueError, match=match):
        load_map(tmp_path / "m.yaml")


def test_likelihood_field_is_the_distance_to_the_walls():
    m = restaurant_map()
    d = obstacle_distance(m)
    walls = load_restaurant().walls
    centres = m.cell_centres()
    true = distance_to_segments(centres, walls)
    free = m.cells == FREE
    # occupied cell centres lie within 5 cm of a wall's centre line, and the cell holding the line's
    # nearest point is occupied (its centre is within half a diagonal, 3.5 cm, of the line)
    err = d[free] - true[free]
    half_diag = 0.5 * 0.05 * np.sqrt(2)
    assert err.max() <= half_diag + 1e-9 and err.min() >= -0.05 - 1e-9
    f = LikelihoodField.from_map(m, max_distance=2.0)
    pts = np.array([[4.2, 1.75], [2.1, 4.9], [0.3, 0.3], [50.0, 50.0]])
    ref = np.minimum(d[tuple(m.cell_of(pts[:3]).T)], 2.0)
    assert np.allclose(f.distance(pts), np.append(ref, 2.0))
    mcl = KLDSamplingMCL(rng=np.random.default_rng(0))
    assert np.array_equal(mcl.field.grid, f.grid)                     # AMCL uses the map's field


def test_grid_planner_paths_and_ours_against_scipy():
    g = GridPlanner(radius=0.105)
    path, length = g.plan((0.7, 0.84), (1.75, 4.9))                    # reception → table 1
    assert np.allclose(path[0], [0.7, 0.84]) and np.allclose(path[-1], [1.75, 4.9])
    steps = np.linalg.norm(np.diff(path[1:-1], axis=0), axis=1)
    assert np.allclose(steps[(steps > 0.06)], 0.05 * np.sqrt(2)) and np.all(steps > 0.049)   # 8-connected
    walls = load_restaurant().walls
    assert distance_to_segments(path[1:-1], walls).min() - 0.025 > 0.105 - 0.05   # inflated by the radius
    # at least the straight-line distance, and through a doorway: longer than it
    assert length > np.hypot(1.05, 4.06) + 0.3
    # the hand-written Dijkstra of Table II, on the same sparse grid graph, agrees with scipy
    s = g.vertex((0.7, 0.84))
    ours, prev = dijkstra(g.graph, s)
    ref = scipy_dijkstra(g.graph, directed=False, indices=s)
    assert np.array_equal(np.isfinite(ours), np.isfinite(ref))
    assert np.max(np.abs(ours[np.isfinite(ref)] - ref[np.isfinite(ref)])) < 1e-9
    goal = g.vertex((1.75, 4.9))
    assert ours[goal] == pytest.approx(length)
    for bad, match in (((4.9, 1.0), "inside an obstacle"), ((20.0, 1.0), "off the map"),
                       ((-0.2, 1.0), "outside the floor"), ((0.1, 1.0), "within 0.105 m")):
        with pytest.raises(ValueError, match=match):
            g.plan((0.7, 0.84), bad)
