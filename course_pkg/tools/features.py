"""ORB features matched with Lowe's ratio test: the image shift they agree on."""

from __future__ import annotations

import numpy as np

#: Lowe's ratio: a match is kept when its Hamming distance is below this share of the second best's.
LOWE_RATIO = 0.75
#: Fewer kept matches than this cannot vote for a shift.
MIN_MATCHES = 5


def _grey_image(name: str, image) -> np.ndarray:
    arr = np.asarray(image)
    if arr.ndim != 2 or arr.dtype != np.uint8:
        raise ValueError(f"{name} must be a grey-level uint8 image of shape (H, W), got dtype {arr.dtype}, shape {arr.shape}")
    if min(arr.shape) < 64:
        raise ValueError(f"{name} must be at least 64 x 64 pixels for ORB, got shape {arr.shape}")
    return np.ascontiguousarray(arr)


def orb_ratio_shift(image, moved_image) -> np.ndarray:
    """The translation (dx, dy) in pixels that takes ``image`` to ``moved_image``.

    Both are grey-level uint8 images of the same shape (H, W), H, W >= 64. ORB keypoints and
    descriptors are found in each (``cv2.ORB_create(nfeatures=500)``), each descriptor of the first
    image is matched to its two nearest of the second in Hamming distance
    (``BFMatcher(NORM_HAMMING).knnMatch(k=2)``), and a match is kept only when
    :math:`d_1 < 0.75\\,d_2` (Lowe's ratio test). The shift is the median over the kept matches of
    :math:`p_2 - p_1` (x to the right, y down, pixels): robust to the few wrong matches left.
    Raises ValueError when fewer than 5 matches survive (a blank or featureless image).

    Returns shape (2,): [dx, dy] (px).
    """
    import cv2

    a, b = _grey_image("image", image), _grey_image("moved_image", moved_image)
    if a.shape != b.shape:
        raise ValueError(f"image and moved_image must have the same shape, got {a.shape} and {b.shape}")
    orb = cv2.ORB_create(nfeatures=500)
    kp1, des1 = orb.detectAndCompute(a, None)
    kp2, des2 = orb.detectAndCompute(b, None)
    if des1 is None or des2 is None or len(kp1) < 2 or len(kp2) < 2:
        raise ValueError("image or moved_image has too few ORB features to match (a blank image?)")
    pairs = cv2.BFMatcher(cv2.NORM_HAMMING).knnMatch(des1, des2, k=2)
    kept = [p[0] for p in pairs if len(p) == 2 and p[0].distance < LOWE_RATIO * p[1].distance]
    if len(kept) < MIN_MATCHES:
        raise ValueError(f"only {len(kept)} matches pass the ratio test (at least {MIN_MATCHES} needed)")
    shifts = np.array([np.subtract(kp2[m.trainIdx].pt, kp1[m.queryIdx].pt) for m in kept])
    return np.median(shifts, axis=0)
