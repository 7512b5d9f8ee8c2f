"""The action protocol: every legal transition and every illegal one, against actionlib's
ServerGoalHandle, transcribed here independently of course_pkg.restaurant.actions.TRANSITIONS.

Source: ros/actionlib, actionlib/src/actionlib/server_goal_handle.py (and the C++
server_goal_handle_imp.h, which has the same branches). Each method's ``if status == ...`` lines,
copied as text: the state names that method accepts and what it sets."""

import itertools

import pytest

from course_pkg.restaurant.actions import EVENTS, TERMINAL, Feedback, GoalHandle, GoalState, next_state

# method: ("<states it checks for>" -> "<state it sets>"; ...), as written in server_goal_handle.py
SOURCE = {
    "accept": "PENDING -> ACTIVE; RECALLING -> PREEMPTING",                  # set_accepted
    "cancel": "PENDING RECALLING -> RECALLED; ACTIVE PREEMPTING -> PREEMPTED",  # set_canceled
    "reject": "PENDING RECALLING -> REJECTED",                                # set_rejected
    "abort": "PREEMPTING ACTIVE -> ABORTED",                                  # set_aborted
    "succeed": "PREEMPTING ACTIVE -> SUCCEEDED",                              # set_succeeded
    "cancel_request": "PENDING -> RECALLING; ACTIVE -> PREEMPTING",           # set_cancel_requested
}
# actionlib_msgs/msg/GoalStatus.msg (ros/common_msgs)
CODES = {"PENDING": 0, "ACTIVE": 1, "PREEMPTED": 2, "SUCCEEDED": 3, "ABORTED": 4, "REJECTED": 5,
         "PREEMPTING": 6, "RECALLING": 7, "RECALLED": 8}


def _table():
    out = {}
    for event, text in SOURCE.items():
        for branch in text.split(";"):
            froms, to = branch.split("->")
            for s in froms.split():
                out[(s, event)] = to.strip()
    return out


LEGAL = _table()
ILLEGAL = [(s, e) for s, e in itertools.product(CODES, EVENTS) if (s, e) not in LEGAL]


def test_the_transcribed_table_has_fourteen_legal_pairs_and_forty_illegal():
    assert len(LEGAL) == 14 and len(ILLEGAL) == 40
    assert set(EVENTS) == set(SOURCE)


def test_states_carry_the_goal_status_codes():
    assert {s.name: int(s) for s in GoalState} == CODES


@pytest.mark.parametrize("state,event", sorted(LEGAL))
def test_legal_transition(state, event):
    assert next_state(GoalState[state], event) is GoalState[LEGAL[(state, event)]]
    assert next_state(state, event) is GoalState[LEGAL[(state, event)]]      # by name too


@pytest.mark.parametrize("state,event", ILLEGAL)
def test_illegal_transition_raises_naming_state_and_event(state, event):
    with pytest.raises(ValueError) as err:
        next_state(GoalState[state], event)
    assert state in str(err.value) and repr(event) in str(err.value)


def test_terminal_states_are_those_no_event_leaves():
    left = {s for s, _ in LEGAL}
    assert {s.name for s in TERMINAL} == set(CODES) - left
    assert all(GoalState[s].terminal == (s not in left) for s in CODES)


@pytest.mark.parametrize("state,event", [("LOST", "accept"), ("ACTIVE", "preempt"), (1, "accept"),
                                         ("active", "accept"), ("ACTIVE", None)])
def test_unknown_state_or_event_raises(state, event):
    with pytest.raises(ValueError, match="state|event"):
        next_state(state, event)


def test_goal_handle_runs_a_preemption_and_keeps_its_history():
    g = GoalHandle("7")
    with pytest.raises(ValueError, match="PENDING"):
        g.publish_feedback(Feedback("R1", (1.0, 2.0, 0.0), 3.0))
    g.apply("accept")
    g.publish_feedback(Feedback("R1", (1.0, 2.0, 0.0), 3.0))
    assert g.feedback.as_dict() == {"robot": "R1", "pose": [1.0, 2.0, 0.0], "distance_left": 3.0}
    g.apply("cancel_request")
    assert g.state is GoalState.PREEMPTING and g.result is None
    g.apply("cancel", "cancelled by the client")
    assert g.state is GoalState.PREEMPTED
    assert g.result == {"state": "PREEMPTED", "text": "cancelled by the client"}
    assert g.history == ["accept", "cancel_request", "cancel"]
    with pytest.raises(ValueError, match="PREEMPTED"):
        g.apply("succeed")
    assert g.state is GoalState.PREEMPTED and len(g.history) == 3        # unchanged by the refusal


@pytest.mark.parametrize("kwargs,name", [(dict(pose=(0.0, 1.0)), "pose"), (dict(distance_left=-1.0), "distance_left"),
                                         (dict(pose=(0.0, float("nan"), 0.0)), "pose")])
def test_feedback_validates(kwargs, name):
    args = dict(robot="R1", pose=(0.0, 0.0, 0.0), distance_left=1.0) | kwargs
    with pytest.raises(ValueError, match=name):
        Feedback(**args)
