"""Paper 6, section V: the six-task service with three robots (Table IV) in pymunk."""

import numpy as np
import pytest

from course_pkg.restaurant.simulation import pursuit_command, run_service, table4_tasks
from course_pkg.restaurant.world import load_restaurant


@pytest.fixture(scope="module")
def service():
    return run_service("dwa")


def test_every_task_is_served_in_priority_order(service):
    rec = {r.task.name: r for r in service.records}
    assert set(rec) == {t.name for t in table4_tasks()} and not service.extra["unserved"]
    assert all(np.isfinite(r.finished) and r.finished > r.allocated for r in rec.values())
    # the receptions are sold first, at t = 0, then meal delivery 1 to the third robot
    assert rec["Reception 1"].allocated == rec["Reception 2"].allocated == rec["Meal delivery 1"].allocated == 0.0
    assert len({rec[n].robot for n in ("Reception 1", "Reception 2", "Meal delivery 1")}) == 3
    later = [rec[n].allocated for n in ("Meal delivery 2", "Plate retrieval 1", "Plate retrieval 2")]
    assert min(later) > 0
    # a robot is never given a new task before it finished its previous one
    for k in range(3):
        mine = sorted((r.allocated, r.finished) for r in rec.values() if r.robot == k)
        assert all(a[1] <= b[0] for a, b in zip(mine, mine[1:]))


def test_no_contact_and_everyone_home(service):
    assert not service.collided and service.min_separation > 0.21
    homes = np.array(load_restaurant().data["robots"]["start"])[:, :2]
    assert np.allclose(service.poses[-1, :, :2], homes, atol=0.2)


def test_robots_that_ignore_each_other_get_stuck():
    blind = run_service("pursuit", max_time=300.0, localize=False)
    assert blind.collided and blind.min_separation < 0.21          # they drive into each other


def test_pursuit_command_and_bad_arguments():
    v, w = pursuit_command(np.array([0.0, 0.0, 0.0]), np.array([1.0, 0.0]), 0.22, 2.84)
    assert v == pytest.approx(0.22) and w == 0.0
    v, w = pursuit_command(np.array([0.0, 0.0, 0.0]), np.array([-1.0, 0.0]), 0.22, 2.84)
    assert v == 0.0 and abs(w) == pytest.approx(2.84)
    with pytest.raises(ValueError, match="planner"):
        run_service("teleport")
    with pytest.raises(ValueError, match="max_time"):
        run_service("pursuit", max_time=0.0)


# --------------------------------------------------------------------------- the step-wise service

from course_pkg.restaurant import simulation as sim_mod  # noqa: E402
from course_pkg.geometry import distance_to_segments  # noqa: E402
from course_pkg.restaurant.global_localization import lds_scan  # noqa: E402
from course_pkg.restaurant.simulation import Event, Service  # noqa: E402


@pytest.mark.parametrize("kind, point, reason", [
    ("reception", "table 9", "unknown point"),
    ("pizza", "table 1", "kind must be one of"),
    ("meal", "20,3", "outside the floor"),
    ("meal", (-1.0, 4.0), "outside the floor"),
    ("meal", "4.9,1.0", "inside an obstacle"),         # on the kitchen wall
    ("meal", "1.75,5.32", "inside an obstacle"),       # on table 1
    ("meal", "nan,3", "finite"),
    ("reception", "reception", "goes nowhere"),
    ("meal", "standby", "not a place to serve"),
])
def test_submit_rejects_bad_orders_with_the_reason(kind, point, reason):
    s = Service(localize=False)
    with pytest.raises(ValueError, match=reason):
        s.submit("o1", kind, point)
    assert not s.goals and not s.waiting
    s.submit("o1", "meal", "table 2")                   # the service goes on
    with pytest.raises(ValueError, match="already taken"):
        s.submit("o1", "meal", "table 3")


def _run(s, limit=4000, hook=None):
    events = []
    for k in range(limit):
        if hook:
            hook(s, k)
        events += s.step(0.1)
        if s.quiescent:
            break
    return events


def test_orders_by_name_and_coordinates_are_served_and_one_is_preempted():
    s = Service(localize=False)
    s.submit("o1", "reception", "table 1")
    s.submit("o2", "meal", "6.3,4.55")                 # a goal given by coordinates, in the dining room
    s.submit("o3", "plate", "table 3")
    s.submit("o4", "plate", "table 2")                 # waits: three robots, four orders
    cancelled = {}

    def hook(s, k):
        if k == 200:
            cancelled["o3"] = s.cancel("o3")           # running: preempted
            cancelled["o4"] = s.cancel("o4")           # waiting: recalled
            cancelled["again"] = s.cancel("o3")
            cancelled["unknown"] = s.cancel("zz")

    events = _run(s, hook=hook)
    assert cancelled == {"o3": True, "o4": True, "again": False, "unknown": False}
    assert all(isinstance(e, Event) for e in events)
    by_goal = {}
    for e in events:
        by_goal.setdefault(e.goal_id, []).append(e.name)
    assert by_goal == {"o1": ["accept", "succeed"], "o2": ["accept", "succeed"], "o3": ["accept", "cancel"],
                       "o4": ["cancel"]}
    acc = next(e for e in events if e.name == "accept")
    assert set(acc.feedback) == {"robot", "pose", "distance_left"} and acc.feedback["distance_left"] > 5
    # the preempted robot drove back home, and every robot is home at the end
    homes = np.array(s.restaurant.data["robots"]["start"])[:, :2]
    assert np.allclose([r.pose[:2] for r in s.robots], homes, atol=0.2)
    assert s.status == {"o1": "done", "o2": "done", "o3": "done", "o4": "done"}


def test_a_stuck_goal_is_aborted_and_the_service_goes_on(monkeypatch):
    s = Service(localize=False)
    s.submit("o1", "meal", "table 1")
    monkeypatch.setattr(sim_mod, "PATIENCE", 0.05)     # no progress tolerated: the goal aborts at once
    events = [e for _ in range(5) for e in s.step(0.1)]
    abort = [e for e in events if e.name == "abort"]
    assert [e.goal_id for e in abort] == ["o1"] and "no progress" in abort[0].reason
    robot = s.robots[s.records["o1"].robot]
    assert robot.task is None and robot.state in ("to standby", "idle")   # released, back to its spot
    monkeypatch.setattr(sim_mod, "PATIENCE", 60.0)
    s.submit("o2", "reception", "table 2")
    names = [(e.goal_id, e.name) for e in _run(s)]
    assert names == [("o2", "accept"), ("o2", "succeed")]


def test_every_robot_localises_with_its_own_amcl_and_plans_from_it(service):
    err = service.extra["localization_error"]
    assert err.ndim == 2 and err.shape[1] == 3 and len(err) > 1000
    assert np.percentile(err, 95) < 0.2
    assert err.mean() > 0.005                      # the estimate is not the true pose in disguise
    sim = service.extra["service"]
    assert all(r.localizer is not None and r.localizer.updates > 50 for r in sim.robots)
    # the planner's obstacles are the scan's end points: on a wall or on another robot's disc
    walls = load_restaurant().walls
    for r in sim.robots:
        pts = r.localizer.obstacles
        # placed through the estimate, so within the estimate's error of a surface
        d_wall = distance_to_segments(pts, walls) - 0.025 if len(pts) else np.zeros(0)
        others = np.array([o.pose[:2] for o in sim.robots if o is not r])
        d_robot = np.min(np.linalg.norm(pts[:, None] - others[None], axis=-1), axis=1) - 0.105 if len(pts) \
            else np.zeros(0)
        assert np.all(np.minimum(d_wall, d_robot) < 0.3)


def test_other_robots_appear_in_a_robots_scan():
    s = Service(localize=True)
    a, b = s.robots[0], s.robots[1]
    b.body.position = (float(a.pose[0]) + 0.6, float(a.pose[1]))     # 0.6 m ahead of robot 0
    s.space.reindex_shapes_for_body(b.body)
    r, ang = lds_scan(s.space, a.pose, np.random.default_rng(0), group=a.shape.filter.group)
    ahead = np.abs(np.angle(np.exp(1j * (a.pose[2] + ang)))) < 0.05
    assert np.all(np.abs(r[ahead] - (0.6 - 0.105)) < 0.08)          # it sees robot 1's near side
    own, _ = lds_scan(s.space, a.pose, np.random.default_rng(0), group=a.shape.filter.group)
    assert own.min() > 0.12                                           # and never itself


def test_service_without_amcl_is_the_true_pose_run():
    s = Service(localize=False)
    assert all(r.localizer is None and np.array_equal(r.believed, r.pose) for r in s.robots)
    s.submit("o1", "meal", "table 3")
    s.step(0.1)
    assert s.localization_error == []
