"""Generated camera frames with exact ground truth: the bracket on the table, seen by the head camera.

Each :class:`Scene` is what the RealSense would give (an RGB frame and an aligned depth frame) plus
what it would not (the truth): the bracket's pose, the marks' true pixels and robot-frame
positions, the holding points. The frame is rendered through the same intrinsics and Table I chain
the pipeline uses (:mod:`course_pkg.vision.camera`), so any error the pipeline makes is its own.

What makes a frame realistic: the table is textured with one of scikit-image's shipped photographs
(real pixels nobody here drew), the light changes (a gain and a gradient across the frame), the lens
blurs, the sensor adds noise, the frame is JPEG-compressed; the depth frame has 1 % noise, 1 mm
quantisation and missing pixels (0), more of them along depth edges, as a D435's stereo matcher gives.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from course_pkg.vision import bracket as br
from course_pkg.vision import camera as cam

#: scikit-image photographs used as table textures (all shipped inside its wheel).
BACKGROUNDS = ("astronaut", "coffee", "chelsea", "rocket", "camera", "brick", "grass", "gravel")
PLATE_RGB = (150, 150, 146)  # grey ABS of the plate ends and sides
TAB_RGB = (120, 122, 128)


@dataclass
class Scene:
    """One generated RGB-D frame and its ground truth.

    ``image``: RGB uint8 (480, 640, 3). ``depth``: float32 (480, 640), m along the optical axis,
    0 where missing. ``waist_angle``: rad. ``T_robot_bracket``: (4, 4) or None when the bracket is
    absent. ``marks_px``: (4, 2) true mark centres in the image (TL, TR, BR, BL), ``marks_robot``
    (4, 3) m, ``holding_robot`` (2, 3) m (None without a bracket). ``hidden_mark``: index of a mark
    covered by an occluder, or None. ``params``: how the frame was made.
    """

    image: np.ndarray
    depth: np.ndarray
    waist_angle: float
    T_robot_bracket: np.ndarray | None
    marks_px: np.ndarray | None
    marks_robot: np.ndarray | None
    holding_robot: np.ndarray | None
    hidden_mark: int | None = None
    params: dict = field(default_factory=dict)

    @property
    def has_bracket(self) -> bool:
        return self.T_robot_bracket is not None


def background(name: str, size=cam.IMAGE_SIZE) -> np.ndarray:
    """The scikit-image photograph ``name`` as an RGB uint8 table texture of ``size`` (w, h)."""
    from skimage import data

    if name not in BACKGROUNDS:
        raise ValueError(f"name must be one of {BACKGROUNDS}, got {name!r}")
    img = getattr(data, name)()
    if img.ndim == 2:
        img = np.stack([img] * 3, axis=-1)
    return cv2.resize(img[..., :3], size, interpolation=cv2.INTER_AREA)


#: The table's print: one photograph covers this many metres of table (mirrored beyond).
TEXTURE_WIDTH_M = 0.6


def table_texture(name: str, table_depth: np.ndarray, T_robot_camera: np.ndarray, shift_px=(0, 0)) -> np.ndarray:
    """The table top as the camera sees it: the photograph ``name`` laid on the table in the
    robot frame (fixed to the world, so it turns in the frame as the waist turns), mirrored beyond
    its edges, sampled at every pixel's ray–table hit. Returns float32 (h, w, 3)."""
    from skimage import data

    if name not in BACKGROUNDS:
        raise ValueError(f"name must be one of {BACKGROUNDS}, got {name!r}")
    tex = getattr(data, name)()
    if tex.ndim == 2:
        tex = np.stack([tex] * 3, axis=-1)
    tex = np.ascontiguousarray(tex[..., :3])
    rays = _pixel_rays()
    z = np.where(np.isfinite(table_depth), table_depth, 0.0)
    P = (rays * z[..., None]) @ T_robot_camera[:3, :3].T + T_robot_camera[:3, 3]
    ppm = tex.shape[1] / TEXTURE_WIDTH_M
    # texture u along the robot's -y, v along -x (far side up), centred 0.5 m in front
    map_u = (-P[..., 1] * ppm + tex.shape[1] / 2 + shift_px[0]).astype(np.float32)
    map_v = ((0.5 - P[..., 0]) * ppm + tex.shape[0] / 2 + shift_px[1]).astype(np.float32)
    return cv2.remap(tex, map_u, map_v, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT_101).astype(np.float32)


def _pixel_rays(size=cam.IMAGE_SIZE, K=cam.K) -> np.ndarray:
    """Camera-frame rays K⁻¹[u v 1]ᵀ (z = 1) of every pixel centre, (h, w, 3)."""
    return _pixel_rays_cached(tuple(size), tuple(np.asarray(K, float).ravel()))


@functools.lru_cache(maxsize=4)
def _pixel_rays_cached(size, K_flat) -> np.ndarray:
    K = np.array(K_flat).reshape(3, 3)
    w, h = size
    u, v = np.meshgrid(np.arange(w, dtype=float), np.arange(h, dtype=float))
    return np.stack([u, v, np.ones_like(u)], axis=-1) @ np.linalg.inv(K).T


def _plane_depth(rays, T_cam_plane, normal_local, point_local) -> np.ndarray:
    """Depth z of every ray's hit on a plane given in a local frame (inf where behind or parallel)."""
    n = T_cam_plane[:3, :3] @ normal_local
    p = T_cam_plane[:3, :3] @ point_local + T_cam_plane[:3, 3]
    denom = rays @ n
    with np.errstate(divide="ignore", invalid="ignore"):
        z = (p @ n) / denom
    z[~np.isfinite(z) | (z <= 0)] = np.inf
    return z


def _box_faces(size, centre):
    """The 6 faces of an axis-aligned box (bracket frame) as (4, 3) corner arrays and outward normals."""
    hx, hy, hz = np.asarray(size) / 2
    c = np.asarray(centre)
    faces = []
    for axis in range(3):
        for sign in (-1, 1):
            n = np.zeros(3); n[axis] = sign
            a, b = [i for i in range(3) if i != axis]
            h = np.array([hx, hy, hz])
            corners = []
            for da, db in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                q = np.zeros(3); q[axis] = sign * h[axis]; q[a] = da * h[a]; q[b] = db * h[b]
                corners.append(c + q)
            faces.append((np.array(corners), n))
    return faces


def reference_homography(T_cam_bracket: np.ndarray, K=cam.K) -> np.ndarray:
    """The exact homography reference pixels → image pixels for a bracket at ``T_cam_bracket``.

    The printed area is a plane, so the map is eq. (15)'s H exactly: four reference corners carried
    through bracket frame → camera frame → pinhole give it (cv2.getPerspectiveTransform).
    """
    W, H = br.REFERENCE_SIZE
    ref = np.array([[-0.5, -0.5], [W - 0.5, -0.5], [W - 0.5, H - 0.5], [-0.5, H - 0.5]])
    pts = br.transform_points(T_cam_bracket, br.reference_px_to_bracket(ref))
    img = cam.project(pts, K)
    return cv2.getPerspectiveTransform(ref.astype(np.float32), img.astype(np.float32)).astype(float)


def render(T_robot_bracket, waist_angle: float, rng: np.random.Generator, *, background_name="coffee",
           gain=1.0, gradient=0.0, blur_sigma=0.0, noise_sigma=0.0, jpeg_quality=None,
           depth_noise=0.01, depth_dropout=0.01, hidden_mark=None, bg_shift=(0, 0)) -> Scene:
    """Render one RGB-D frame of the bracket (or the empty table when ``T_robot_bracket`` is None).

    ``gain``: light level (1 = the reference's); ``gradient``: relative change of light across the
    frame, left to right; ``blur_sigma`` px (Gaussian); ``noise_sigma``: sensor noise (grey levels);
    ``jpeg_quality``: 0–100 or None; ``depth_noise``: relative σ of depth (0.01 = the D435's ~1 %);
    ``depth_dropout``: fraction of pixels missing (0) at random, plus every depth edge pixel with
    probability 0.5; ``hidden_mark``: cover mark 0..3 with a grey occluder.
    """
    w, h = cam.IMAGE_SIZE
    T_rc = cam.camera_pose(waist_angle)
    T_cr = np.linalg.inv(T_rc)
    rays = _pixel_rays()

    # the table plane z = TABLE_TOP_Z in the robot frame
    depth = _plane_depth(rays, T_cr, np.array([0.0, 0, 1]), np.array([0.0, 0, br.TABLE_TOP_Z]))
    img = table_texture(background_name, depth, T_rc, bg_shift)
    marks_px = marks_robot = holding = None

    if T_robot_bracket is not None:
        T_cb = T_cr @ T_robot_bracket
        # plate top: a grey polygon, then the print warped onto it, its depth the top plane
        faces = [(c, n, PLATE_RGB) for c, n in _box_faces(br.PLATE_SIZE, [0, 0, br.TOP_Z / 2])]
        for tab_centre in br.HOLDING_POINTS_BRACKET:
            faces += [(c, n, TAB_RGB) for c, n in _box_faces(br.TAB_SIZE, tab_centre)]
        cam_origin_b = np.linalg.inv(T_cb)[:3, 3]
        colour_layer = img.copy()
        face_id = np.full((h, w), -1)
        for i, (corners, n, rgb) in enumerate(faces):  # faces towards the camera, z-buffered
            centre = corners.mean(axis=0)
            if n @ (cam_origin_b - centre) <= 0:
                continue
            poly = cam.project(br.transform_points(T_cb, corners))
            mask = np.zeros((h, w), np.uint8)
            cv2.fillConvexPoly(mask, np.round(poly * 16).astype(np.int32), 1, cv2.LINE_8, 4)
            inside = mask > 0
            z = np.full((h, w), np.inf)
            z[inside] = _plane_depth(rays[inside], T_cb, n, centre)
            sel = inside & (z < depth + 1e-9)
            depth[sel] = z[sel]
            face_id[sel] = i
            shade = 1.0 if n[2] > 0.5 else 0.7 + 0.2 * abs(n[0])  # sides darker than tops
            colour_layer[sel] = np.array(rgb, np.float32) * shade
        plate_top_sel = face_id == 5  # face 5 of the plate: +z, the printed top
        # the print: exact homography, bilinear, alpha from a warped coverage mask (anti-aliased)
        Hm = reference_homography(T_cb)
        ref = br.reference_image().astype(np.float32)
        warped = cv2.warpPerspective(ref, Hm, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)
        cover = cv2.warpPerspective(np.ones(ref.shape[:2], np.float32), Hm, (w, h), flags=cv2.INTER_LINEAR)
        cover *= plate_top_sel  # the tabs stand in front of the print where they overlap it
        colour_layer = colour_layer * (1 - cover[..., None]) + warped * cover[..., None]
        img = colour_layer
        marks_robot = br.transform_points(T_robot_bracket, br.MARKS_BRACKET)
        marks_px = cam.project(br.transform_points(T_cb, br.MARKS_BRACKET))
        holding = br.transform_points(T_robot_bracket, br.HOLDING_POINTS_BRACKET)
        if hidden_mark is not None:  # a grey rag over one mark (it has depth: it lies on the plate)
            c = marks_px[int(hidden_mark)]
            r = 1.8 * br.MARK_RADIUS * cam.K[0, 0] / float(br.transform_points(T_cb, br.MARKS_BRACKET)[int(hidden_mark), 2])
            cv2.circle(img, (int(round(c[0])), int(round(c[1]))), int(math.ceil(r)), (110, 100, 95), -1, cv2.LINE_AA)

    # light: a gain with a left-to-right gradient, then blur, sensor noise, 8 bits, JPEG
    light = gain * (1 + gradient * (np.linspace(-0.5, 0.5, w, dtype=np.float32)))[None, :, None]
    img = img * light
    if blur_sigma > 0:
        img = cv2.GaussianBlur(img, (0, 0), blur_sigma)
    if noise_sigma > 0:
        img = img + rng.normal(0, noise_sigma, img.shape).astype(np.float32)
    img = np.clip(np.round(img), 0, 255).astype(np.uint8)
    if jpeg_quality is not None:
        ok, buf = cv2.imencode(".jpg", cv2.cvtColor(img, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, int(jpeg_quality)])
        img = cv2.cvtColor(cv2.imdecode(buf, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)

    depth = depth_frame(depth, rng, depth_noise, depth_dropout)
    return Scene(image=img, depth=depth, waist_angle=float(waist_angle), T_robot_bracket=T_robot_bracket,
                 marks_px=marks_px, marks_robot=marks_robot, holding_robot=holding,
                 hidden_mark=hidden_mark,
                 params=dict(background=background_name, gain=gain, gradient=gradient, blur_sigma=blur_sigma,
                             noise_sigma=noise_sigma, jpeg_quality=jpeg_quality))


def depth_frame(true_depth: np.ndarray, rng: np.random.Generator, rel_noise=0.01, dropout=0.01) -> np.ndarray:
    """A D435-like depth frame from the true depth (m): 1 % noise, 1 mm steps, missing pixels = 0.

    Missing: a random ``dropout`` fraction, every pixel outside the sensor's range, and half of the
    pixels along depth discontinuities (the stereo matcher fails where one view sees what the other
    does not).
    """
    z = true_depth.astype(np.float64)
    noisy = z * (1 + rel_noise * rng.standard_normal(z.shape))
    noisy = np.round(noisy * 1000) / 1000
    lo, hi = cam.DEPTH_RANGE_M
    missing = ~np.isfinite(z) | (z < lo) | (z > hi) | (rng.random(z.shape) < dropout)
    zf = np.where(np.isfinite(z), z, 0).astype(np.float32)
    edges = cv2.morphologyEx(zf, cv2.MORPH_GRADIENT, np.ones((3, 3), np.uint8)) > 0.01
    missing |= edges & (rng.random(z.shape) < 0.5)
    return np.where(missing, 0.0, noisy).astype(np.float32)


def bracket_in_view(T_robot_bracket, waist_angle, margin_px=12.0) -> bool:
    """True when the whole plate projects inside the frame with ``margin_px`` to spare."""
    T_cb = np.linalg.inv(cam.camera_pose(waist_angle)) @ T_robot_bracket
    hx, hy = br.PLATE_SIZE[:2] / 2
    corners = np.array([[sx * hx, sy * hy, z] for sx in (-1, 1) for sy in (-1, 1) for z in (0, br.TOP_Z + br.TAB_SIZE[2])])
    pc = br.transform_points(T_cb, corners)
    if np.any(pc[:, 2] <= 0.05):
        return False
    px = cam.project(pc)
    w, h = cam.IMAGE_SIZE
    return bool(np.all((px[:, 0] > margin_px) & (px[:, 0] < w - 1 - margin_px) &
                       (px[:, 1] > margin_px) & (px[:, 1] < h - 1 - margin_px)))


def random_conditions(rng: np.random.Generator) -> dict:
    """Seeded imaging conditions: background, light, blur, noise, JPEG (the ranges the chapter tests)."""
    return dict(background_name=str(rng.choice(BACKGROUNDS)), gain=float(rng.uniform(0.75, 1.2)),
                gradient=float(rng.uniform(-0.3, 0.3)), blur_sigma=float(rng.uniform(0.0, 1.2)),
                noise_sigma=float(rng.uniform(1.0, 4.0)), jpeg_quality=int(rng.integers(60, 96)),
                bg_shift=(int(rng.integers(-100, 101)), int(rng.integers(-100, 101))))


def random_bracket_pose(rng: np.random.Generator, waist_angle=0.0) -> np.ndarray:
    """A bracket pose on the table in view of the camera at ``waist_angle``: position ±6 cm round
    the nominal (turned with the waist), heading ±20° round facing the robot."""
    for _ in range(100):
        c, s = math.cos(waist_angle), math.sin(waist_angle)
        dx, dy = br.NOMINAL_POSITION + rng.uniform(-0.06, 0.06, 2)
        T = br.bracket_pose(c * dx - s * dy, s * dx + c * dy, br.NOMINAL_YAW + waist_angle + rng.uniform(-0.35, 0.35))
        if bracket_in_view(T, waist_angle):
            return T
    raise RuntimeError("no bracket pose in view found")


def make_scene(rng: np.random.Generator, *, with_bracket=True, hidden_mark=None, waist_angle=0.0) -> Scene:
    """One random scene: random conditions and (``with_bracket``) a random bracket pose in view."""
    T = random_bracket_pose(rng, waist_angle) if with_bracket else None
    return render(T, waist_angle, rng, hidden_mark=hidden_mark, **random_conditions(rng))


def make_scenes(n: int, seed: int = 0, with_bracket=True) -> list[Scene]:
    """``n`` seeded scenes (scene i uses the seed sequence (seed, i): any one can be remade alone)."""
    return [make_scene(np.random.default_rng([seed, i]), with_bracket=with_bracket) for i in range(n)]
