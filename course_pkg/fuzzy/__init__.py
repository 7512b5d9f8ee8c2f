"""Chapter ``fuzzy``: Yu & Chiu, "Intelligent Control of a Wheeled Mobile Robot for Path Tracking
and Anti-Collision System" — a differential-drive robot, a 25-rule Sugeno controller, a PID.

Modules, in the paper's order: :mod:`~course_pkg.fuzzy.robot` (section II: the I90, kinematics
eqs. 1-5, motors, encoders, ultrasonic and infrared rangers), :mod:`~course_pkg.fuzzy.sugeno`
(section III.A: memberships, Table II, zero-order Sugeno inference), :mod:`~course_pkg.fuzzy.pid`
(section III.B, eq. 6), :mod:`~course_pkg.fuzzy.anticollision` (section III.C, eqs. 7-9),
:mod:`~course_pkg.fuzzy.experiments` (section IV: the straight line and the target cases), and
``reproduce``, ``bench``, ``exercises``.
"""

from course_pkg.fuzzy.pid import PAPER_GAINS, PID, SpeedLoopPID
from course_pkg.fuzzy.robot import I90Robot, Infrared, RobotParams, Ultrasonic, kinematics_step
from course_pkg.fuzzy.sugeno import TABLE_II, TERMS, SugenoController, triangle_memberships

__all__ = ["PAPER_GAINS", "PID", "SpeedLoopPID", "I90Robot", "Infrared", "RobotParams", "Ultrasonic", "kinematics_step",
           "TABLE_II", "TERMS", "SugenoController", "triangle_memberships"]
