"""Section III.C / IV.C: side sums (eqs. 7-9), the anti-collision fuzzy steerer, the L-obstacle run."""

import numpy as np
import pytest

from course_pkg.fuzzy import anticollision as AC
from course_pkg.fuzzy.robot import RobotParams

P = RobotParams.from_model()
HALF_WIDTH = P.width / 2


def test_side_sums_hand_example():
    # C..I = 0.1 .. 0.7 m: LS = C+D+E, FS = E+F+G, RS = G+H+I
    ls, fs, rs = AC.side_sums([0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7])
    assert (ls, fs, rs) == pytest.approx((0.6, 1.2, 1.8), abs=1e-12)
    # E and G count twice (front and side); nothing in range reads 3 × 0.8 m everywhere
    assert AC.side_sums(np.full(7, 0.8)) == pytest.approx((2.4, 2.4, 2.4), abs=1e-12)
    assert AC.side_sums(np.eye(7)[2]) == pytest.approx((1.0, 1.0, 0.0), abs=1e-12)


@pytest.mark.parametrize("bad", [np.ones(6), np.ones((7, 1)), [0.3] * 6 + [np.nan], "seven"])
def test_side_sums_bad_input_names_the_argument(bad):
    with pytest.raises(ValueError, match="distances"):
        AC.side_sums(bad)


C = AC.AvoidanceController()
NEAR, MID, FAR = C.fs_centres
RFREE, EVEN, LFREE = C.balance_centres
G_RIGHT, G_AHEAD, G_LEFT = C.heading_centres


@pytest.mark.parametrize("fs, balance, heading, expected, why", [
    (NEAR, LFREE, 0.0, (-1.5, 5.0), "wall dead ahead, left freer: back off, hard left (rule 5)"),
    (NEAR, RFREE, 0.0, (-1.5, -5.0), "wall dead ahead, right freer: back off, hard right (rule 1)"),
    (NEAR, EVEN, G_AHEAD, (-1.5, -5.0), "wall ahead, sides even, goal ahead: pick the right (rule 3)"),
    (NEAR, EVEN, G_LEFT, (-1.5, 5.0), "wall ahead, sides even, goal left: turn toward it (rule 4)"),
    (MID, LFREE, G_RIGHT, (3.0, 5.0), "obstacle in range, left freer: slow, hard left whatever the goal (10)"),
    (0.5 * (NEAR + MID), RFREE, 1.0, (0.75, -5.0), "half NEAR, half MID: V halfway between BACK and SLOW"),
    (FAR, LFREE, 0.0, (6.0, 5.0), "free ahead, something on the right: veer left (rule 15)"),
    (FAR, RFREE, 0.0, (6.0, -5.0), "free ahead, something on the left: veer right (rule 11)"),
    (FAR, EVEN, 0.0, (6.0, 0.0), "free, goal ahead: straight on (rule 13)"),
    (FAR, EVEN, np.pi / 2, (6.0, 1.0), "free, goal far left: saturated gentle left (rule 14)"),
    (FAR, EVEN, G_RIGHT / 2, (6.0, -0.5), "free, goal 11° right: half way to RIGHT"),
])
def test_controller_at_hand_picked_inputs(fs, balance, heading, expected, why):
    v, dv = C(fs, balance, heading)
    assert (v, dv) == pytest.approx(expected, abs=1e-12), why


def test_controller_is_vectorised_and_its_strengths_partition_unity():
    rng = np.random.default_rng(3)
    fs, b, h = rng.uniform(0.2, 2.6, 200), rng.uniform(-2.2, 2.2, 200), rng.uniform(-4, 4, 200)
    w = C.firing_strengths(fs, b, h)
    assert w.shape == (200, len(AC.RULES))
    assert np.allclose(w.sum(axis=-1), 1.0, atol=1e-12)
    v, dv = C(fs, b, h)
    assert v.shape == dv.shape == (200,)
    for k in (0, 57, 199):
        assert (v[k], dv[k]) == pytest.approx(C(fs[k], b[k], h[k]), abs=1e-12)
    # broadcasting: a grid of FS against one balance and heading
    V, DV = C(np.linspace(0.3, 2.4, 5)[:, None], np.array([-0.3, 0.3]), 0.0)
    assert V.shape == (5, 2) and np.all(DV[:, 0] < 0) and np.all(DV[:, 1] > 0)
    # outputs stay inside the singletons' hull
    assert v.min() >= -1.5 - 1e-12 and v.max() <= 6.0 + 1e-12 and np.abs(dv).max() <= 5.0 + 1e-12


def test_controller_validation():
    with pytest.raises(ValueError, match="fs"):
        C(np.nan, 0.0, 0.0)
    with pytest.raises(ValueError, match="heading_centres"):
        AC.AvoidanceController(heading_centres=(0.0, 0.0, 1.0))
    with pytest.raises(ValueError, match="balance_centres"):
        AC.AvoidanceController(balance_centres=(-1.0, 1.0))
    with pytest.raises(ValueError, match="cover"):
        AC.AvoidanceController(rules=AC.RULES[:-1])                    # (FAR, LFREE, ·) uncovered
    with pytest.raises(ValueError, match="cover"):
        AC.AvoidanceController(rules=AC.RULES + (AC.RULES[0],))        # covered twice
    with pytest.raises(ValueError, match="rules"):
        AC.AvoidanceController(rules=(("NEAR", "EVEN", "ANY", "BACK", "SIDEWAYS"),) + AC.RULES[1:])


def test_goal_seeking_rules_ignore_the_rangers():
    naive = AC.AvoidanceController(rules=AC.goal_seeking_rules())
    h = np.linspace(-1, 1, 7)
    for fs, b in ((NEAR, LFREE), (MID, RFREE), (FAR, EVEN)):
        assert np.allclose(np.stack(naive(fs, b, h)), np.stack(C(FAR, EVEN, h)), atol=1e-12)


def test_wheel_voltages():
    ur, ul = AC.wheel_voltages(3.0, 1.0)
    assert (ur, ul) == (4.0, 2.0)


def test_clearance_hand_example():
    # body centre at the origin, heading +x: front at x = 0.19 m, sides at y = ±0.215 m
    c = AC.clearance([[0.0, 0.0, 0.0], [1.5, 0.0, 0.0], [1.85, 0.0, 0.0], [1.5, 0.1, np.pi / 2]],
                     AC.OBSTACLE, P.length, P.width)
    assert c[0] == pytest.approx(np.hypot(1.4 - 0.19, 0.5 - 0.215), abs=1e-12)   # to the leg's end
    assert c[1] == pytest.approx(0.5 - 0.215, abs=1e-12)                          # under the leg
    assert c[2] == 0.0                                                            # overlapping the bar
    assert c[3] == pytest.approx(0.5 - 0.1 - 0.19, abs=1e-12)                     # turned to face the leg
    assert AC.clearance([[0.0, 0.0, 0.0]], AC.OBSTACLE, P.length, P.width, 0.01)[0] == pytest.approx(c[0] - 0.01)
    with pytest.raises(ValueError, match="pose"):
        AC.clearance([0.0, 0.0], AC.OBSTACLE, P.length, P.width)


@pytest.fixture(scope="module")
def runs():
    return {seed: AC.run_anticollision(seed) for seed in range(10)}


@pytest.mark.parametrize("seed", range(10))
def test_goes_round_the_L_to_the_goal(runs, seed):
    r = runs[seed]
    assert r.reached_goal and not r.collided
    assert r.min_clearance > 0.05
    assert np.hypot(*(r.pose[-1, :2] - AC.GOAL)) <= AC.GOAL_TOLERANCE
    assert r.time_to_goal < 20.0                     # 4 m at ≈ 0.36 m/s is 11 s; the detour ≈ 3 s more
    K = len(r.t)
    assert r.pose.shape == (K, 3) and r.u.shape == (K, 2) and r.ir_distances.shape == (K, 7)
    assert r.t[-1] == pytest.approx(r.time_to_goal)
    # it saw the obstacle and went round the bar's free (right) end, clear of the leg's pocket
    assert r.ir_distances.min() < 0.65               # noise alone reads ≥ 0.74 m with nothing in range
    assert r.pose[:, 1].min() < -0.5 - HALF_WIDTH and r.pose[:, 1].max() < 0.5 - HALF_WIDTH


def test_the_L_blocks_the_naive_path():
    """Without rules 1-11 and 15 (goal seeking only) the robot drives into the bar; with the L
    taken away the same naive controller gets there, so it is the obstacle that is in the way."""
    naive = AC.AvoidanceController(rules=AC.goal_seeking_rules())
    for seed in range(10):
        blocked = AC.run_anticollision(seed, max_time=20.0, controller=naive)
        assert blocked.collided and not (blocked.reached_goal and not blocked.collided)
        assert blocked.min_clearance == 0.0
    free = AC.run_anticollision(0, max_time=20.0, controller=naive, obstacle=np.zeros((0, 2, 2)))
    assert free.reached_goal and not free.collided and free.time_to_goal < 15.0


def test_mirrored_L_is_passed_on_the_left():
    """The leg decides the side: mirror the L (leg at y = −0.5) and the robot goes round the left."""
    mirrored = AC.OBSTACLE * np.array([1.0, -1.0])
    r = AC.run_anticollision(0, obstacle=mirrored)
    assert r.reached_goal and not r.collided and r.min_clearance > 0.05
    assert r.pose[:, 1].max() > 0.5 + HALF_WIDTH and r.pose[:, 1].min() > -0.5 + HALF_WIDTH


def test_run_validation():
    with pytest.raises(ValueError, match="max_time"):
        AC.run_anticollision(0, max_time=0.0)
    with pytest.raises(ValueError, match="obstacle"):
        AC.run_anticollision(0, obstacle=[[0.0, 1.0], [1.0, 1.0]])
    with pytest.raises(ValueError, match="start_scatter"):
        AC.run_anticollision(0, start_scatter=(0.0, -0.1, 0.0))


def test_animation_is_self_contained_html():
    from course_pkg.fuzzy.anticollision import run_anticollision
    from course_pkg.fuzzy.plots import avoidance_animation

    html = avoidance_animation(run_anticollision(0, max_time=3.0), every=10)
    assert "<script" in html and "http://" not in html and "https://" not in html
    assert html.count('"iVBOR') >= 3  # at least three PNG frames in the player
