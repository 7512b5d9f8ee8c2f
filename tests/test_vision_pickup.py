"""The DART pick-up: lifts the bracket on nominal and scene poses, misses when the marks are off,
and the arms do not move when detection failed."""

import numpy as np
import pytest

from course_pkg.vision import bracket as br
from course_pkg.vision import pickup, robot, scenes


def _marks(T):
    return br.transform_points(T, br.MARKS_BRACKET)


@pytest.fixture(scope="module")
def nominal():
    T = br.bracket_pose(*br.NOMINAL_POSITION, br.NOMINAL_YAW)
    return T, pickup.pick_up(T, _marks(T))


def test_nominal_pick_up_lifts_the_bracket(nominal):
    T, r = nominal
    assert r.detected and r.reason == ""
    assert r.grasped and r.lifted
    assert r.bracket_rise_m == pytest.approx(pickup.LIFT_HEIGHT, abs=0.005)
    assert r.bracket_tilt_deg < 1.0
    assert np.max(r.gripper_error_mm) <= 2.0
    assert r.ik_position_error_mm <= 1.0
    assert r.line_deviation_mm <= 1.0  # the descent and the lift are straight lines
    # the fingers stop on the faces of the 10 mm tab, 5 mm from the centre plane (pickup.md says so)
    s = pickup._robot_template()
    fingers = [d for side in robot.SIDES for d in robot.finger_dofs(s, side)]
    np.testing.assert_allclose(r.q[-1, fingers], br.TAB_SIZE[0] / 2, atol=5e-4)


def test_both_arms_move_and_the_phases_come_in_the_papers_order(nominal):
    T, r = nominal
    s = pickup._robot_template()
    for side in robot.SIDES:
        d = robot.arm_dofs(s, side)
        assert np.max(np.abs(r.q[:, d] - r.q[0, d])) > 0.3
    order = [p for i, p in enumerate(r.phase) if i == 0 or p != r.phase[i - 1]]
    assert order == ["start", "approach", "descend", "close", "lift", "hold"]
    # each arm takes the tab on its own side
    assert r.targets[0, 1] > 0 > r.targets[1, 1]


@pytest.mark.parametrize("marks", [None, np.zeros((4, 3)) + [0.5, 0, -0.2]])
def test_arms_do_not_move_when_detection_failed(marks):
    T = br.bracket_pose(*br.NOMINAL_POSITION, br.NOMINAL_YAW)
    r = pickup.pick_up(T, marks)
    assert not r.detected and r.reason
    assert not r.lifted and r.targets is None
    assert len(r.q) >= 2
    np.testing.assert_array_equal(r.q, np.repeat(r.q[:1], len(r.q), axis=0))
    assert abs(r.bracket_rise_m) < 1e-4


def test_marks_off_by_30_mm_miss_the_tab():
    # the fingers (20 mm wide) come down beside the 30 mm-long tab: nothing to close on
    T = br.bracket_pose(*br.NOMINAL_POSITION, br.NOMINAL_YAW)
    shifted = T.copy()
    shifted[:3, 3] += 0.03 * T[:3, 1]
    r = pickup.pick_up(T, _marks(shifted), record=False)
    assert r.detected and not r.grasped and not r.lifted
    assert np.max(r.gripper_error_mm) == pytest.approx(30.0, abs=0.5)


def test_weld_holds_a_heavy_bracket_that_contact_alone_lets_tilt():
    T = br.bracket_pose(*br.NOMINAL_POSITION, br.NOMINAL_YAW)
    welded = pickup.pick_up(T, _marks(T), mass=1.0, record=False)
    contact = pickup.pick_up(T, _marks(T), mass=1.0, weld=False, record=False)
    assert welded.lifted and welded.bracket_tilt_deg < 1.0
    assert contact.grasped and contact.bracket_tilt_deg > 3.0
    # at the bracket's own 0.2 kg the contact grip alone lifts it (pickup.md's table)
    light = pickup.pick_up(T, _marks(T), weld=False, record=False)
    assert light.lifted


def test_arm_rows_on_scene_poses_and_a_failed_detection():
    items = []
    for i in range(3):
        T = scenes.random_bracket_pose(np.random.default_rng([7, i]))
        items.append(dict(T_robot_bracket=T, waist_angle=0.0, detected_marks_robot=_marks(T)))
    items.append(dict(T_robot_bracket=items[0]["T_robot_bracket"], waist_angle=0.0, detected_marks_robot=None))
    rows = pickup.arm_rows(items, quick=True)
    assert [r.id for r in rows] == list(pickup.ARM_CRITERIA)
    assert all(r.ok for r in rows), rows
    assert rows[1].ours == 1.0


def test_pick_up_with_the_waist_turned():
    waist = 0.4
    T = scenes.random_bracket_pose(np.random.default_rng(5), waist)
    r = pickup.pick_up(T, _marks(T), waist, record=False)
    assert r.lifted and np.max(r.gripper_error_mm) <= 2.0


def test_criteria_reject_the_wrong_values():
    for key, (value, why) in pickup.ARM_WRONG.items():
        assert not pickup.ARM_CRITERIA[key](value), (key, why)
    assert set(pickup.ARM_WRONG) == set(pickup.ARM_CRITERIA)


def test_bad_input():
    T = br.bracket_pose(*br.NOMINAL_POSITION, br.NOMINAL_YAW)
    with pytest.raises(ValueError, match="T_robot_bracket"):
        pickup.pick_up(np.eye(3), None)
    with pytest.raises(ValueError, match="marks_robot"):
        pickup.pick_up(T, np.zeros((3, 3)))
    with pytest.raises(ValueError, match="mass"):
        pickup.pick_up(T, None, mass=-1.0)
    with pytest.raises(ValueError, match="scenes"):
        pickup.arm_rows([])
    with pytest.raises(ValueError, match="scenes"):
        pickup.arm_rows([dict(T_robot_bracket=T, detected_marks_robot=None)])


def test_frustum_corners_lie_on_the_table_and_project_to_the_image_corners():
    from course_pkg.vision import camera, view

    for waist in (0.0, 0.5):
        o, corners = view.frustum_corners(waist)
        np.testing.assert_allclose(corners[:, 2], br.TABLE_TOP_Z, atol=1e-12)
        np.testing.assert_allclose(o, camera.camera_pose(waist)[:3, 3])
        px = camera.project(camera.robot_to_camera(corners, waist))
        w, h = camera.IMAGE_SIZE
        np.testing.assert_allclose(px, [[-0.5, -0.5], [w - 0.5, -0.5], [w - 0.5, h - 0.5], [-0.5, h - 0.5]], atol=1e-9)


def test_view_draws_the_animated_pick_up(nominal):
    from course_pkg.vision import view

    T, r = nominal
    scene = view.pickup_scene(r, _marks(T), max_frames=20)
    html = scene.html(400)
    assert "iframe" in html and len(scene._window.commands) > 20
    with pytest.raises(ValueError, match="result"):
        view.pickup_scene(pickup.PickupResult(detected=False, reason="x"))


def test_the_wrong_implementations_of_arm_wrong_give_what_they_say(monkeypatch):
    # ARM_WRONG's descriptions, run: holding points at the top surface (no z_offset) put the
    # grippers 15 mm low; holding points at the bottom marks lift nothing
    T = br.bracket_pose(*br.NOMINAL_POSITION, br.NOMINAL_YAW)
    right = br.holding_points_from_marks
    monkeypatch.setattr(pickup.br, "holding_points_from_marks", lambda m: right(m) - [0, 0, 0.015])
    low = pickup.pick_up(T, _marks(T), record=False)
    assert np.max(low.gripper_error_mm) == pytest.approx(pickup.ARM_WRONG["pickup.gripper_error_mm_max"][0], abs=0.5)
    assert not low.lifted
    monkeypatch.setattr(pickup.br, "holding_points_from_marks", lambda m: np.asarray(m)[[3, 2]])
    at_marks = pickup.pick_up(T, _marks(T), record=False)
    assert not at_marks.grasped and not at_marks.lifted


@pytest.mark.parametrize("dx, dy, dyaw", [(sx * 0.06, sy * 0.06, sa * 0.35)
                                          for sx in (-1, 1) for sy in (-1, 1) for sa in (-1, 1)])
def test_the_corners_of_the_scenes_pose_range_are_picked_up(dx, dy, dyaw):
    # scenes.random_bracket_pose draws +-6 cm and +-20 deg round the nominal: the arms reach all of it
    T = br.bracket_pose(br.NOMINAL_POSITION[0] + dx, br.NOMINAL_POSITION[1] + dy, br.NOMINAL_YAW + dyaw)
    r = pickup.pick_up(T, _marks(T), record=False)
    assert r.lifted and np.max(r.gripper_error_mm) <= 0.2
