"""``python -m course_pkg bench vision``: the recognition pipeline beside scikit-image, one IK solve.

* ``pipeline.640x480`` — :func:`course_pkg.vision.detect.detect_bracket` on one generated 640 x 480
  frame, OpenCV on one thread (``cv2.setNumThreads(1)``): ORB (2000 features), kNN + ratio test,
  RANSAC homography, and the marks (mask, HSV, opening, Canny, moments). Peer: the same
  detect–describe–match–RANSAC with scikit-image (``feature.ORB`` with 2000 keypoints,
  ``feature.match_descriptors`` with the 0.8 ratio, ``measure.ransac`` of a
  ``ProjectiveTransform``), the reference's features computed beforehand for both (ours: its 600 strongest, the peer: 2000,
  which its ORB needs). The peer does
  less (no marks); both homographies are checked to agree on the frame before timing.
  ``n`` = 1 frame. Goals (the issue): ≥ 30 frames/s, ≥ 10x faster than the peer.
* ``ik.solve`` — one damped-least-squares solve of the left arm from its home pose to the nominal
  holding point (:func:`course_pkg.vision.ik.bench_ik`); no peer. Goal ≤ 5 ms.
"""

from __future__ import annotations

import cv2
import numpy as np

from course_pkg.report import BenchRow, best_time
from course_pkg.vision import bracket as br
from course_pkg.vision import detect, matching, scenes


def skimage_pipeline(n_keypoints: int = 2000):
    """The peer: a callable frame (RGB uint8) → (H (3, 3) reference → frame, inlier count), by
    scikit-image, with the reference's ORB features computed once here."""
    from skimage.color import rgb2gray
    from skimage.feature import ORB, match_descriptors
    from skimage.measure import ransac
    from skimage.transform import ProjectiveTransform

    # scikit-image's ORB (Harris-ranked, its own pyramid) needs its reference's 2000 keypoints to
    # find the bracket; 600 leave a handful of ratio-test matches
    ref = ORB(n_keypoints=n_keypoints)
    ref.detect_and_extract(rgb2gray(br.reference_image()))
    ref_xy = ref.keypoints[:, ::-1]  # scikit-image keypoints are (row, col)

    def run(frame):
        orb = ORB(n_keypoints=n_keypoints)
        orb.detect_and_extract(rgb2gray(frame))
        pairs = match_descriptors(ref.descriptors, orb.descriptors, metric="hamming", max_ratio=0.8,
                                  cross_check=False)
        src, dst = ref_xy[pairs[:, 0]], orb.keypoints[pairs[:, 1], ::-1]
        if len(src) < 4:
            return None, 0
        model, inliers = ransac((src, dst), ProjectiveTransform, min_samples=4, residual_threshold=4.0,
                                max_trials=2000, rng=0)
        return (None, 0) if model is None else (model.params, int(inliers.sum()))

    return run


def run(quick: bool = False) -> list[BenchRow]:
    """Every benchmark row; ``quick``: fewer repetitions."""
    threads = cv2.getNumThreads()
    cv2.setNumThreads(1)
    try:
        scene = scenes.make_scene(np.random.default_rng([10, 0]))
        frame = scene.image
        detect.reference_features()  # computed once, outside the timing, as for the peer
        det = detect.detect_bracket(frame)
        peer = skimage_pipeline()
        H_peer, _ = peer(frame)
        if not det.found or H_peer is None:
            raise RuntimeError("the benchmark frame must be recognised by both pipelines")
        centre = np.array([[w / 2 for w in br.REFERENCE_SIZE]])
        gap = np.linalg.norm(matching.apply_homography(det.homography, centre) - matching.apply_homography(H_peer, centre))
        if gap > 3.0:
            raise RuntimeError(f"the two homographies disagree by {gap:.1f} px: not the same job")
        t_ours = best_time(lambda: detect.detect_bracket(frame), repeat=3 if quick else 10)
        t_peer = best_time(lambda: peer(frame), repeat=1 if quick else 3)
        rows = [BenchRow("pipeline.640x480", t_ours, "scikit-image ORB+match_descriptors+ransac", t_peer, 1)]
    finally:
        cv2.setNumThreads(threads)
    try:
        from course_pkg.vision import ik
    except ImportError:  # the arms' module is not in this tree
        return rows
    solve = ik.bench_ik()
    rows.append(BenchRow("ik.solve", best_time(solve, repeat=5 if quick else 20), None, None, 1))
    return rows
