"""Chapter ``vision``: ORB recognition and dual-arm pick-up for automatic shoe sewing (paper 4).

Hsu, Tsai, Tai, *Image Recognition and Pick-up Execution of a Robotic Dual-Arm System for
Automatic Shoe Sewing*. One module per section of the paper:

* :mod:`.orb` — §3.1–3.2: FAST, the intensity-centroid angle (eqs. 1–3), steered and learnt BRIEF
  (eqs. 4–13), in NumPy beside OpenCV
* :mod:`.matching` — §3.3–3.4: Hamming kNN, the ratio test (eq. 14), RANSAC homography (eq. 15)
* :mod:`.marks` — §4.1–4.3: mask, HSV range, 3 x 3 opening, Canny (eqs. 16–19), moments (eqs. 20–21)
* :mod:`.camera` — §4.4: intrinsics, deprojection, depth at a mark, the Table I chain (eqs. 22–23)
* :mod:`.bracket` — the bracket's geometry, reference image and holding points
* :mod:`.detect` — Fig. 1's whole pipeline: :func:`detect_bracket`, :func:`locate_bracket`
* :mod:`.sweep` — §V, first experiment: the waist sweep
* :mod:`.scenes` — generated RGB-D frames with exact ground truth
* :mod:`.reproduce`, :mod:`.bench`, :mod:`.exercises` — the chapter's rows, timings and exercises
"""

from course_pkg.vision.bracket import REFERENCE_MARKS_PX, holding_points_from_marks, reference_image
from course_pkg.vision.camera import K, camera_pose, camera_to_robot, deproject
from course_pkg.vision.detect import Detection, detect_bracket, locate_bracket

__all__ = ["Detection", "K", "REFERENCE_MARKS_PX", "camera_pose", "camera_to_robot", "deproject",
           "detect_bracket", "holding_points_from_marks", "locate_bracket", "reference_image"]
