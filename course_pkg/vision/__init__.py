"""Chapter ``vision``: ORB recognition and dual-arm pick-up for automatic shoe sewing (paper 4).

Hsu, Tsai, Tai, *Image Recognition and Pick-up Execution of a Robotic Dual-Arm System for
Automatic Shoe Sewing*. One module per section of the paper:

* :mod:`.camera` — the RealSense-like intrinsics, deprojection and the Table I DH chain (§4.4)
* :mod:`.bracket` — the bracket's geometry, reference image and holding points
"""

from course_pkg.vision.bracket import REFERENCE_MARKS_PX, holding_points_from_marks, reference_image
from course_pkg.vision.camera import K, camera_pose, camera_to_robot, deproject

__all__ = ["K", "REFERENCE_MARKS_PX", "camera_pose", "camera_to_robot", "deproject",
           "holding_points_from_marks", "reference_image"]
