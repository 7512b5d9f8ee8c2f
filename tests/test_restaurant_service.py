"""Paper 6, section V: the six-task service with three robots (Table IV) in pymunk."""

import numpy as np
import pytest

from course_pkg.restaurant.simulation import pursuit_command, run_service, table4_tasks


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
    homes = np.array([[5.4, 1.0], [6.0, 1.6], [6.6, 1.0]])
    assert np.allclose(service.poses[-1, :, :2], homes, atol=0.2)


def test_robots_that_ignore_each_other_get_stuck():
    blind = run_service("pursuit", max_time=300.0)
    assert blind.collided or blind.min_separation < 0.21
    assert sum(not np.isfinite(t) for t in blind.processing_times().values()) >= 1


def test_pursuit_command_and_bad_arguments():
    v, w = pursuit_command(np.array([0.0, 0.0, 0.0]), np.array([1.0, 0.0]), 0.22, 2.84)
    assert v == pytest.approx(0.22) and w == 0.0
    v, w = pursuit_command(np.array([0.0, 0.0, 0.0]), np.array([-1.0, 0.0]), 0.22, 2.84)
    assert v == 0.0 and abs(w) == pytest.approx(2.84)
    with pytest.raises(ValueError, match="planner"):
        run_service("teleport")
    with pytest.raises(ValueError, match="max_time"):
        run_service("pursuit", max_time=0.0)
