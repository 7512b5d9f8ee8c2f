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


def orb_ratio_shift(image, moved_image) -> tuple:
    """The translation (dx, dy) in pixels that takes ``image`` to ``moved_image``, and the number of
    matches it rests on.

    Both are grey-level uint8 images of the same shape (H, W), H, W >= 64. ORB keypoints and
    descriptors are found in each (``cv2.ORB_create(nfeatures=500)``), each descriptor of the first
    image is matched to its two nearest of the second in Hamming distance
    (``BFMatcher(NORM_HAMMING).knnMatch(k=2)``), and a match is kept only when
    :math:`d_1 < 0.75\\,d_2` (Lowe's ratio test). The shift is the median over the kept matches of
    :math:`p_2 - p_1` (x to the right, y down, pixels): robust to the few wrong matches left.
    Raises ValueError when fewer than 5 matches survive (a blank or featureless image).

    Returns ``(shift, n_kept)``: the shift, shape (2,), [dx, dy] (px), and the number of matches
    the ratio test kept (an int).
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
    return np.median(shifts, axis=0), len(kept)


def shifted_scene_pair(rng: np.random.Generator, shift, shape=(180, 240), noise: float = 0.0):
    """Two grey-level views (uint8, ``shape`` (H, W)) of one synthetic scene, the second moved by
    ``shift`` = (dx, dy) whole pixels: ``moved[y, x] = image[y - dy, x - dx]`` where both are seen.

    The scene is a smooth random background with 40 filled rectangles and discs of random grey
    levels (corners for ORB to find); ``noise`` (grey levels, >= 0) adds Gaussian sensor noise to the
    moved view. Both views are cut from one larger canvas, so nothing wraps round.
    """
    import cv2

    dx, dy = (int(v) for v in shift)
    h, w = (int(v) for v in shape)
    pad = max(abs(dx), abs(dy)) + 1
    H, W = h + 2 * pad, w + 2 * pad
    canvas = cv2.resize(rng.standard_normal((H // 8 + 1, W // 8 + 1)) * 30 + 128, (W, H),
                        interpolation=cv2.INTER_CUBIC)
    for _ in range(40):
        x, y, grey = int(rng.integers(0, W)), int(rng.integers(0, H)), int(rng.integers(0, 256))
        if rng.random() < 0.5:
            cv2.rectangle(canvas, (x, y), (x + int(rng.integers(8, 40)), y + int(rng.integers(8, 40))), grey, -1)
        else:
            cv2.circle(canvas, (x, y), int(rng.integers(4, 20)), grey, -1)
    canvas = np.clip(canvas, 0, 255)
    image = canvas[pad:pad + h, pad:pad + w]
    moved = canvas[pad - dy:pad - dy + h, pad - dx:pad - dx + w]
    if noise > 0:
        moved = moved + rng.normal(0.0, noise, moved.shape)
    return np.round(image).astype(np.uint8), np.clip(np.round(moved), 0, 255).astype(np.uint8)
