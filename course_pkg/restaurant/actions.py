"""Section IV.2, Figs. 5-6: the action protocol between the Boss node and the robots (ROS actionlib).

A goal sent to an action server lives in one of actionlib's server-side states
(``actionlib_msgs/GoalStatus``; the codes below are that message's constants):

    PENDING 0, ACTIVE 1, PREEMPTED 2, SUCCEEDED 3, ABORTED 4, REJECTED 5,
    PREEMPTING 6, RECALLING 7, RECALLED 8            (LOST 9 is client-side only: left out)

and moves between them on six events, each one a method of actionlib's ``ServerGoalHandle``
(``actionlib/src/actionlib/server_goal_handle.py`` and the C++
``actionlib/include/actionlib/server/server_goal_handle_imp.h``, ros/actionlib at commit 3558eb3;
a new goal starts PENDING, ``status_tracker.py`` / ``status_tracker_imp.h``):

==================  =======================  ==========================================
event               ServerGoalHandle method  transitions it makes
==================  =======================  ==========================================
``accept``          ``set_accepted``         PENDING → ACTIVE, RECALLING → PREEMPTING
``reject``          ``set_rejected``         PENDING → REJECTED, RECALLING → REJECTED
``cancel_request``  ``set_cancel_requested`` PENDING → RECALLING, ACTIVE → PREEMPTING
``cancel``          ``set_canceled``         PENDING → RECALLED, RECALLING → RECALLED,
                                             ACTIVE → PREEMPTED, PREEMPTING → PREEMPTED
``succeed``         ``set_succeeded``        ACTIVE → SUCCEEDED, PREEMPTING → SUCCEEDED
``abort``           ``set_aborted``          ACTIVE → ABORTED, PREEMPTING → ABORTED
==================  =======================  ==========================================

Fourteen legal (state, event) pairs out of 9 × 6 = 54. Every other pair is illegal. actionlib
logs an error for an illegal ``set_*`` call and leaves the state alone (and
``set_cancel_requested`` quietly returns False); here :func:`next_state` raises ``ValueError``
naming the state and the event, so a caller cannot mistake "nothing happened" for a transition.
Two consequences of the table that readers often get wrong: a PENDING goal may be cancelled
directly (``set_canceled`` on PENDING recalls it), and a goal whose cancel was requested may still
succeed or abort (PREEMPTING → SUCCEEDED: the robot got there first).

The five terminal states are PREEMPTED, SUCCEEDED, ABORTED, REJECTED and RECALLED: no event leaves
them.

A :class:`GoalHandle` is one goal as the Boss node tracks it: its id, its state, the latest
:class:`Feedback` (which robot, its pose, the distance left to go) and, once terminal, its result.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntEnum

from course_pkg.validation import as_float, as_float_array


class GoalState(IntEnum):
    """actionlib's server goal states, with ``actionlib_msgs/GoalStatus`` codes as values."""

    PENDING = 0
    ACTIVE = 1
    PREEMPTED = 2
    SUCCEEDED = 3
    ABORTED = 4
    REJECTED = 5
    PREEMPTING = 6
    RECALLING = 7
    RECALLED = 8

    @property
    def terminal(self) -> bool:
        """No event leaves a terminal state (the goal has its result)."""
        return self in TERMINAL


#: The events, in the order of the table in the module docstring.
EVENTS = ("accept", "reject", "cancel_request", "cancel", "succeed", "abort")

_S = GoalState
#: (state, event) → next state, transcribed from ``ServerGoalHandle`` (module docstring).
TRANSITIONS: dict[tuple[GoalState, str], GoalState] = {
    (_S.PENDING, "accept"): _S.ACTIVE,               # set_accepted
    (_S.RECALLING, "accept"): _S.PREEMPTING,
    (_S.PENDING, "reject"): _S.REJECTED,             # set_rejected
    (_S.RECALLING, "reject"): _S.REJECTED,
    (_S.PENDING, "cancel_request"): _S.RECALLING,    # set_cancel_requested
    (_S.ACTIVE, "cancel_request"): _S.PREEMPTING,
    (_S.PENDING, "cancel"): _S.RECALLED,             # set_canceled
    (_S.RECALLING, "cancel"): _S.RECALLED,
    (_S.ACTIVE, "cancel"): _S.PREEMPTED,
    (_S.PREEMPTING, "cancel"): _S.PREEMPTED,
    (_S.ACTIVE, "succeed"): _S.SUCCEEDED,            # set_succeeded
    (_S.PREEMPTING, "succeed"): _S.SUCCEEDED,
    (_S.ACTIVE, "abort"): _S.ABORTED,                # set_aborted
    (_S.PREEMPTING, "abort"): _S.ABORTED,
}

#: States no event leaves.
TERMINAL = frozenset({_S.PREEMPTED, _S.SUCCEEDED, _S.ABORTED, _S.REJECTED, _S.RECALLED})


def as_state(name: str, value) -> GoalState:
    """``value`` (a :class:`GoalState` or its name, e.g. ``"ACTIVE"``) as a GoalState; ValueError
    naming ``name`` otherwise."""
    if isinstance(value, GoalState):
        return value
    if isinstance(value, str) and value in GoalState.__members__:
        return GoalState[value]
    raise ValueError(f"{name} must be one of {', '.join(GoalState.__members__)}, got {value!r}")


def next_state(state, event: str) -> GoalState:
    """The state after ``event`` in ``state`` (the table of the module docstring).

    ``state``: a :class:`GoalState` or its name; ``event``: one of :data:`EVENTS`. Raises
    ValueError for an unknown state or event, and for an illegal transition (naming both)."""
    s = as_state("state", state)
    if event not in EVENTS:
        raise ValueError(f"event must be one of {', '.join(EVENTS)}, got {event!r}")
    try:
        return TRANSITIONS[(s, event)]
    except KeyError:
        legal = [e for e in EVENTS if (s, e) in TRANSITIONS]
        raise ValueError(f"illegal transition: event {event!r} in state {s.name} "
                         f"(legal there: {', '.join(legal) or 'none, it is terminal'})") from None


@dataclass(frozen=True)
class Feedback:
    """actionlib's periodic feedback of a running goal: ``robot`` (its name), ``pose`` (3,)
    [x, y, θ] (m, rad) and ``distance_left`` (m) along its route."""

    robot: str
    pose: tuple
    distance_left: float

    def __post_init__(self):
        pose = as_float_array("pose", self.pose, (3,))
        object.__setattr__(self, "pose", tuple(float(v) for v in pose))
        d = as_float("distance_left", self.distance_left)
        if d < 0:
            raise ValueError(f"distance_left must be >= 0 m, got {d}")
        object.__setattr__(self, "distance_left", d)

    def as_dict(self) -> dict:
        return {"robot": self.robot, "pose": list(self.pose), "distance_left": self.distance_left}


@dataclass
class GoalHandle:
    """One goal: ``id``, ``state`` (starts PENDING), ``feedback`` (the latest, or None),
    ``result`` (a dict once the goal is terminal: its final state and the reason ``text``),
    ``history`` (the events it went through, in order)."""

    id: str
    state: GoalState = GoalState.PENDING
    feedback: Feedback | None = None
    result: dict | None = None
    history: list = field(default_factory=list)

    def apply(self, event: str, text: str = "") -> GoalState:
        """Make the transition ``event`` (ValueError if illegal, the handle unchanged); on reaching
        a terminal state, set ``result``."""
        new = next_state(self.state, event)
        self.state = new
        self.history.append(event)
        if new.terminal:
            self.result = {"state": new.name, "text": text}
        return new

    def publish_feedback(self, feedback: Feedback) -> None:
        """Record ``feedback``; only a goal a robot is working on (ACTIVE or PREEMPTING) has any,
        as ``ServerGoalHandle.publish_feedback`` is called from the execute loop."""
        if not isinstance(feedback, Feedback):
            raise ValueError(f"feedback must be a Feedback, got {type(feedback).__name__}")
        if self.state not in (GoalState.ACTIVE, GoalState.PREEMPTING):
            raise ValueError(f"feedback for goal {self.id!r} in state {self.state.name}: "
                             "only an ACTIVE or PREEMPTING goal has feedback")
        self.feedback = feedback
