"""Finding the blue marks inside the recognised bracket (paper §4.1–4.3, eqs. 16–21, Figs. 10–14).

Mask everything outside the bracket's projected outline (Fig. 10), keep the pixels whose HSV lies
in the paper's range (Fig. 11), erode then dilate with a 3 x 3 kernel (an opening, Figs. 12–13),
find the marks' edges with Canny (eqs. 16–19, Fig. 14) and their centres from image moments
(eqs. 20–21).

The HSV range is on **OpenCV's scale**: H in 0–179 (degrees halved), S and V in 0–255. H 99–122
is then 198°–244°: blue. (Read on the 0–360° scale the paper describes in its text, 99–122° would
be yellow-green.) The S and V upper caps (244, 208) reject the brightest pixels: under brighter
light a mark's V rises above 208 and the mark drops out of the mask — see the marks page.
"""

from __future__ import annotations

import cv2
import numpy as np

from course_pkg.validation import as_float_array

#: The paper's HSV range (OpenCV scale: H 0–179, S 0–255, V 0–255).
HSV_LOWER = (99, 52, 43)
HSV_UPPER = (122, 244, 208)
#: The 3 x 3 structuring element of §4.2.
KERNEL_3x3 = np.ones((3, 3), np.uint8)
#: Eq. (16): the 5 x 5 Gaussian of Canny's first step, sum 159.
GAUSS_159 = np.array([[2, 4, 5, 4, 2], [4, 9, 12, 9, 4], [5, 12, 15, 12, 5],
                      [4, 9, 12, 9, 4], [2, 4, 5, 4, 2]], dtype=float) / 159.0
#: Eq. (17): the Sobel kernels.
SOBEL_X = np.array([[-1, 0, 1], [-2, 0, 2], [-1, 0, 1]], dtype=float)
SOBEL_Y = SOBEL_X.T.copy()


def mask_outside(image: np.ndarray, polygon_px) -> np.ndarray:
    """Fig. 10: a copy of ``image`` with every pixel outside ``polygon_px`` ((N, 2) px) set to 0."""
    poly = as_float_array("polygon_px", polygon_px, (None, 2))
    inside = np.zeros(image.shape[:2], np.uint8)
    cv2.fillPoly(inside, [np.round(poly).astype(np.int32)], 1)
    return cv2.bitwise_and(image, image, mask=inside)  # 30x faster than boolean indexing


def hsv_mask(rgb: np.ndarray, lower=HSV_LOWER, upper=HSV_UPPER) -> np.ndarray:
    """Fig. 11: 255 where the pixel's HSV (OpenCV scale) is inside [lower, upper], else 0 (uint8)."""
    hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)
    return cv2.inRange(hsv, tuple(int(v) for v in lower), tuple(int(v) for v in upper))


def open_3x3(mask: np.ndarray) -> np.ndarray:
    """Figs. 12–13: erosion (local minimum over 3 x 3) then dilation (local maximum): speckles of
    one or two pixels vanish, the marks come back to their size."""
    return cv2.dilate(cv2.erode(mask, KERNEL_3x3), KERNEL_3x3)


def erode_numpy(mask) -> np.ndarray:
    """§4.2's erosion written out: each pixel becomes the minimum of its 3 x 3 neighbourhood
    (pixels beyond the border count as the maximum, as OpenCV's default border does)."""
    m = np.asarray(mask)
    big = np.pad(m, 1, constant_values=np.iinfo(m.dtype).max if m.dtype.kind in "ui" else np.inf)
    h, w = m.shape
    return np.min([big[i:i + h, j:j + w] for i in range(3) for j in range(3)], axis=0)


def dilate_numpy(mask) -> np.ndarray:
    """§4.2's dilation: the maximum of the 3 x 3 neighbourhood (border counts as the minimum)."""
    m = np.asarray(mask)
    big = np.pad(m, 1, constant_values=np.iinfo(m.dtype).min if m.dtype.kind in "ui" else -np.inf)
    h, w = m.shape
    return np.max([big[i:i + h, j:j + w] for i in range(3) for j in range(3)], axis=0)


def canny(mask: np.ndarray, low: int = 50, high: int = 150) -> np.ndarray:
    """Fig. 14: Canny edges (OpenCV: Sobel gradients, non-maximum suppression, hysteresis)
    after the Gaussian of eq. (16)."""
    smooth = cv2.filter2D(mask, -1, GAUSS_159, borderType=cv2.BORDER_REPLICATE)
    return cv2.Canny(smooth, low, high)


def gradient(image) -> tuple[np.ndarray, np.ndarray]:
    """Eqs. (17)–(19): g = √(g_x² + g_y²) and θ = atan2(g_y, g_x) with the Sobel kernels.

    (Eq. (18) writes a convolution I * G; OpenCV's filter2D correlates, which for these kernels
    only flips the sign of g_x and g_y — g is the same.) The printed arctan(g_y/g_x) loses the
    quadrant; atan2 keeps it, which non-maximum suppression needs only modulo π.
    """
    I = np.asarray(image, dtype=np.float64)
    gx = cv2.filter2D(I, -1, SOBEL_X, borderType=cv2.BORDER_REPLICATE)
    gy = cv2.filter2D(I, -1, SOBEL_Y, borderType=cv2.BORDER_REPLICATE)
    return np.hypot(gx, gy), np.arctan2(gy, gx)


def image_moment(image, j: int, i: int) -> float:
    """Eq. (20): m_ji = Σ_{x,y} I(x, y) x^j y^i (x = column, y = row, pixel centres at integers)."""
    I = as_float_array("image", image)
    if I.ndim != 2:
        raise ValueError(f"image must be a 2-D (H, W) array, got shape {I.shape}")
    if np.any(I < 0):
        raise ValueError("image must be non-negative (intensities or a mask)")
    y, x = np.mgrid[0:I.shape[0], 0:I.shape[1]]
    return float(np.sum(I * x**j * y**i))


def centroid(image) -> np.ndarray:
    """Eq. (21), corrected: (cen_x, cen_y) = (m10/m00, m01/m00) px. The paper prints m10/m10 = 1."""
    m00 = image_moment(image, 0, 0)
    if m00 == 0:
        raise ValueError("image must have some non-zero pixels (m00 = 0)")
    return np.array([image_moment(image, 1, 0) / m00, image_moment(image, 0, 1) / m00])


def blob_centroids(mask: np.ndarray, min_area: float = 6.0):
    """Centroids of the marks: Canny edges of the mask (Fig. 14), their outer contours, and each
    contour's moments (eqs. 20–21; cv2.moments of a contour integrates over the region it encloses,
    by Green's theorem). Returns (M, 2) centroids (x, y) px and (M,) enclosed areas (px²)."""
    contours, _ = cv2.findContours(canny(mask), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    cents, areas = [], []
    for c in contours:
        m = cv2.moments(c)
        if m["m00"] < min_area:
            continue
        cents.append((m["m10"] / m["m00"], m["m01"] / m["m00"]))
        areas.append(m["m00"])
    return np.array(cents, float).reshape(-1, 2), np.array(areas, float)
