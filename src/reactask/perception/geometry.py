"""Camera geometry for hand tracking: pinhole intrinsics, the camera's pose in the cell frame,
rays, deprojection with depth, the calibrated work plane, and the hand reference point.

Conventions (those of OpenCV, so that ``cv2.calibrateCamera`` / ``cv2.solvePnP`` results drop in):

* Pixels: ``u`` to the right, ``v`` down, in pixels of the full image; the centre of the
  top-left pixel is (0, 0).
* Camera frame: x right, y down, z forward along the optical axis (into the scene).
* :class:`CameraExtrinsics` is the camera's *pose in the cell frame*: ``p_cell = R @ p_cam + t``;
  ``t`` is the camera centre in the cell frame and the columns of ``R`` are the camera's axes.
  (``solvePnP`` returns the inverse, cell → camera: use :meth:`CameraExtrinsics.from_rvec_tvec`.)
* Depth is **z-depth**: the distance along the optical axis (the camera's z), which is what
  RGB-D cameras (RealSense, Azure Kinect, OAK-D, ...) put in a depth image registered to colour.
  A *range* (the Euclidean distance from the camera centre, what some ToF / lidar drivers give)
  is converted with ``z = range * ray_z`` where ``ray_z`` is the z of the unit ray through the
  pixel; :func:`deproject` does it with ``kind="range"``.

Lens distortion is not modelled: undistort images first (``cv2.undistort``) or landmarks
(``cv2.undistortPoints``) and use the resulting (new) camera matrix here.

Pure numpy; no I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal, Sequence

import numpy as np

# MediaPipe's 21 hand landmarks: 0 wrist; 1-4 thumb (CMC, MCP, IP, tip); 5-8 index (MCP, PIP,
# DIP, tip); 9-12 middle; 13-16 ring; 17-20 pinky.
N_LANDMARKS = 21
WRIST = 0
PALM_LANDMARKS = (0, 5, 9, 13, 17)  # wrist and the four finger MCP joints: the palm's rim

ArrayLike = Sequence[float] | np.ndarray


def _finite_positive(name: str, x: float) -> float:
    x = float(x)
    if not math.isfinite(x) or x <= 0.0:
        raise ValueError(f"{name} must be a finite positive number, got {x!r}")
    return x


def _vec3(name: str, v: ArrayLike) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be 3 finite numbers, got {v!r}")
    return a


def _unit(name: str, v: ArrayLike) -> np.ndarray:
    a = _vec3(name, v)
    n = float(np.linalg.norm(a))
    if n < 1e-12:
        raise ValueError(f"{name} must not be the zero vector")
    return a / n


@dataclass(frozen=True)
class CameraIntrinsics:
    """A pinhole camera: focal lengths and principal point in pixels, image size in pixels.

    The camera matrix is ``K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]`` (OpenCV's ``cameraMatrix``).
    """

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    def __post_init__(self) -> None:
        for name in ("fx", "fy"):
            object.__setattr__(self, name, _finite_positive(name, getattr(self, name)))
        for name in ("cx", "cy"):
            x = float(getattr(self, name))
            if not math.isfinite(x):
                raise ValueError(f"{name} must be finite, got {x!r}")
            object.__setattr__(self, name, x)
        for name in ("width", "height"):
            x = getattr(self, name)
            if isinstance(x, bool) or int(x) != x or int(x) <= 0:
                raise ValueError(f"{name} must be a positive whole number of pixels, got {x!r}")
            object.__setattr__(self, name, int(x))

    @classmethod
    def from_fov(cls, width: int, height: int, fov_x_deg: float,
                 fov_y_deg: float | None = None) -> CameraIntrinsics:
        """An ideal camera with the given horizontal (and optionally vertical) field of view in
        degrees and the principal point at the image centre; square pixels when ``fov_y_deg``
        is None."""
        fov_x = float(fov_x_deg)
        if not 0.0 < fov_x < 180.0:
            raise ValueError(f"fov_x_deg must be in (0, 180), got {fov_x_deg!r}")
        fx = 0.5 * width / math.tan(math.radians(fov_x) / 2.0)
        if fov_y_deg is None:
            fy = fx
        else:
            fov_y = float(fov_y_deg)
            if not 0.0 < fov_y < 180.0:
                raise ValueError(f"fov_y_deg must be in (0, 180), got {fov_y_deg!r}")
            fy = 0.5 * height / math.tan(math.radians(fov_y) / 2.0)
        return cls(fx, fy, (width - 1) / 2.0, (height - 1) / 2.0, width, height)

    @classmethod
    def from_matrix(cls, K: ArrayLike, width: int, height: int) -> CameraIntrinsics:
        """From a 3x3 camera matrix (e.g. ``cv2.calibrateCamera``'s ``cameraMatrix``)."""
        K = np.asarray(K, dtype=float)
        if K.shape != (3, 3):
            raise ValueError(f"K must be 3x3, got shape {K.shape}")
        return cls(K[0, 0], K[1, 1], K[0, 2], K[1, 2], width, height)

    @property
    def matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])


def _rodrigues(rvec: ArrayLike) -> np.ndarray:
    r = np.asarray(rvec, dtype=float).reshape(3)
    theta = float(np.linalg.norm(r))
    if theta < 1e-15:
        return np.eye(3)
    k = r / theta
    Kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(theta) * Kx + (1.0 - math.cos(theta)) * (Kx @ Kx)


@dataclass(frozen=True)
class CameraExtrinsics:
    """The camera's pose in the cell frame: ``p_cell = R @ p_cam + t``.

    ``R`` must be a rotation (orthonormal, determinant +1, checked to 1e-6); ``t`` is the camera
    centre in the cell frame, in metres.
    """

    R: np.ndarray = field(default_factory=lambda: np.eye(3))
    t: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        R = np.array(self.R, dtype=float)
        if R.shape != (3, 3) or not np.all(np.isfinite(R)):
            raise ValueError(f"R must be a finite 3x3 matrix, got {self.R!r}")
        if not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0.0:
            raise ValueError("R must be a rotation matrix (orthonormal with determinant +1)")
        t = _vec3("t", self.t)
        R.setflags(write=False)
        t.setflags(write=False)
        object.__setattr__(self, "R", R)
        object.__setattr__(self, "t", t)

    @classmethod
    def look_at(cls, eye: ArrayLike, target: ArrayLike,
                up: ArrayLike = (0.0, 0.0, 1.0)) -> CameraExtrinsics:
        """A camera at ``eye`` looking at ``target``, the image's "up" (−v) as close to ``up``
        as possible. Raises ValueError when the view direction is parallel to ``up`` (looking
        straight down at a table with ``up=(0, 0, 1)``: give the direction the top of the image
        should face instead, e.g. ``up=(0, 1, 0)``)."""
        eye = _vec3("eye", eye)
        z = _unit("target - eye", _vec3("target", target) - eye)
        up = _unit("up", up)
        x = np.cross(z, up)
        nx = float(np.linalg.norm(x))
        if nx < 1e-9:
            raise ValueError("look_at: the view direction is parallel to `up`; choose another up")
        x /= nx
        y = np.cross(z, x)
        return cls(np.column_stack([x, y, z]), eye)

    @classmethod
    def from_rvec_tvec(cls, rvec: ArrayLike, tvec: ArrayLike) -> CameraExtrinsics:
        """From OpenCV's cell → camera transform (``cv2.solvePnP`` / ``calibrateCamera`` with
        the cell frame as the object frame): ``p_cam = Rodrigues(rvec) @ p_cell + tvec``."""
        Rcw = _rodrigues(rvec)
        tcw = np.asarray(tvec, dtype=float).reshape(3)
        return cls(Rcw.T, -Rcw.T @ tcw)

    @property
    def position(self) -> np.ndarray:
        """The camera centre in the cell frame."""
        return self.t

    def to_cell(self, p_cam: ArrayLike) -> np.ndarray:
        """Points (..., 3) from the camera frame to the cell frame."""
        return np.asarray(p_cam, dtype=float) @ self.R.T + self.t

    def to_camera(self, p_cell: ArrayLike) -> np.ndarray:
        """Points (..., 3) from the cell frame to the camera frame."""
        return (np.asarray(p_cell, dtype=float) - self.t) @ self.R


IDENTITY = CameraExtrinsics()


def project(p_cell: ArrayLike, intr: CameraIntrinsics,
            extr: CameraExtrinsics = IDENTITY) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cell-frame points (..., 3) → pixels ``(u, v)`` and their z-depth. Points behind the
    camera (depth <= 0) give NaN pixels."""
    pc = extr.to_camera(p_cell)
    z = pc[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        zz = np.where(z > 0.0, z, np.nan)
        u = intr.fx * pc[..., 0] / zz + intr.cx
        v = intr.fy * pc[..., 1] / zz + intr.cy
    return u, v, z


def pixel_to_ray(u: ArrayLike | float, v: ArrayLike | float, intr: CameraIntrinsics,
                 extr: CameraExtrinsics | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The ray through pixel(s) (u, v): ``(origin, unit direction)``, shapes (3,) and (..., 3).
    In the camera frame when ``extr`` is None (origin 0), else in the cell frame."""
    u = np.asarray(u, dtype=float)
    v = np.asarray(v, dtype=float)
    d = np.stack(np.broadcast_arrays((u - intr.cx) / intr.fx, (v - intr.cy) / intr.fy,
                                     np.ones(np.broadcast(u, v).shape)), axis=-1)
    d = d / np.linalg.norm(d, axis=-1, keepdims=True)
    if extr is None:
        return np.zeros(3), d
    return extr.t.copy(), d @ extr.R.T


def deproject(u: ArrayLike | float, v: ArrayLike | float, depth: ArrayLike | float,
              intr: CameraIntrinsics, extr: CameraExtrinsics | None = None, *,
              kind: Literal["z", "range"] = "z") -> np.ndarray:
    """The 3-D point(s) (..., 3) seen at pixel (u, v) at ``depth`` metres.

    ``kind="z"`` (default): depth along the optical axis, as in an RGB-D depth image:
    ``p_cam = depth * ((u - cx)/fx, (v - cy)/fy, 1)``. ``kind="range"``: Euclidean distance from
    the camera centre, ``p_cam = depth * unit_ray``. In the camera frame when ``extr`` is None,
    else in the cell frame.
    """
    u = np.asarray(u, dtype=float)
    v = np.asarray(v, dtype=float)
    depth = np.asarray(depth, dtype=float)
    x = (u - intr.cx) / intr.fx
    y = (v - intr.cy) / intr.fy
    x, y, depth = np.broadcast_arrays(x, y, depth)
    p = np.stack([x, y, np.ones_like(x)], axis=-1)
    if kind == "z":
        p = p * depth[..., None]
    elif kind == "range":
        p = p * (depth / np.linalg.norm(p, axis=-1))[..., None]
    else:
        raise ValueError(f"kind must be 'z' or 'range', got {kind!r}")
    return p if extr is None else extr.to_cell(p)


def intersect_plane(ray_origin: ArrayLike, ray_dir: ArrayLike, plane_point: ArrayLike,
                    plane_normal: ArrayLike, *, eps: float = 1e-9) -> np.ndarray | None:
    """Where the ray ``origin + s * dir`` (s >= 0) meets the plane through ``plane_point`` with
    normal ``plane_normal``; None when the ray is parallel to the plane (|n·d| < eps·|n||d|) or
    the plane is behind the origin. All in the same frame (the cell frame for the work plane)."""
    o = np.asarray(ray_origin, dtype=float)
    d = np.asarray(ray_dir, dtype=float)
    p0 = np.asarray(plane_point, dtype=float)
    n = np.asarray(plane_normal, dtype=float)
    denom = float(n @ d)
    if abs(denom) < eps * float(np.linalg.norm(n) * np.linalg.norm(d)) or denom == 0.0:
        return None
    s = float(n @ (p0 - o)) / denom
    if s < 0.0:
        return None
    return o + s * d


def intersect_plane_many(ray_origin: ArrayLike, ray_dirs: ArrayLike, plane_point: ArrayLike,
                         plane_normal: ArrayLike, *, eps: float = 1e-9) -> np.ndarray:
    """:func:`intersect_plane` for rays (N, 3) from one origin: points (N, 3), NaN rows where
    a ray misses (parallel or behind)."""
    o = np.asarray(ray_origin, dtype=float)
    d = np.asarray(ray_dirs, dtype=float).reshape(-1, 3)
    p0 = np.asarray(plane_point, dtype=float)
    n = np.asarray(plane_normal, dtype=float)
    denom = d @ n
    ok = np.abs(denom) >= eps * np.linalg.norm(n) * np.linalg.norm(d, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(ok, float(n @ (p0 - o)) / np.where(ok, denom, 1.0), np.nan)
    s = np.where(s >= 0.0, s, np.nan)
    return o + s[:, None] * d


def landmarks_to_pixels(normalized: ArrayLike, intr: CameraIntrinsics) -> np.ndarray:
    """MediaPipe normalized landmarks (N, 2 or 3) → pixels (N, 2).

    MediaPipe normalizes x by the image *width* and y by the image *height* (so a non-square
    image has different scales on the two axes), with 0 and 1 at the image's outer edges (its
    drawing utilities take ``floor(x * width)`` as the pixel index). In OpenCV's convention,
    where pixel centres are whole numbers, that is ``u = x * width - 0.5``,
    ``v = y * height - 0.5``. The third column (MediaPipe's relative z: wrist = 0, smaller is
    nearer, roughly x's scale) is ignored here.
    """
    a = np.asarray(normalized, dtype=float)
    if a.ndim != 2 or a.shape[1] < 2:
        raise ValueError(f"landmarks must be (N, 2) or (N, 3), got shape {a.shape}")
    return np.column_stack([a[:, 0] * intr.width - 0.5, a[:, 1] * intr.height - 0.5])


def pixels_to_landmarks(pixels: ArrayLike, intr: CameraIntrinsics,
                        z: ArrayLike | None = None) -> np.ndarray:
    """The inverse of :func:`landmarks_to_pixels` (for synthetic landmarks): (N, 3)."""
    px = np.asarray(pixels, dtype=float)
    zz = np.zeros(len(px)) if z is None else np.asarray(z, dtype=float)
    return np.column_stack([(px[:, 0] + 0.5) / intr.width, (px[:, 1] + 0.5) / intr.height, zz])


def palm_centre(points: ArrayLike) -> np.ndarray:
    """The hand reference point from 21 landmarks (21, k): the mean of the wrist (0) and the four
    finger MCP joints (5, 9, 13, 17).

    Why these: they lie on the rigid palm, so the point does not move when the fingers curl or
    point (fingertips are also the landmarks MediaPipe gets most wrong and the ones most often
    occluded by the object in the hand); the mean of five averages their noise; and it is inside
    the palm, where the depth camera sees the hand rather than the background behind a finger.
    Use it on 3-D points (the mean of the deprojected landmarks, exact for a rigid hand) rather
    than on pixels (the mean of projections is not the projection of the mean).
    """
    a = np.asarray(points, dtype=float)
    if a.ndim != 2 or a.shape[0] != N_LANDMARKS:
        raise ValueError(f"expected {N_LANDMARKS} landmarks, got shape {a.shape}")
    return a[list(PALM_LANDMARKS)].mean(axis=0)


def _patch_median(depth: np.ndarray, iu: int, iv: int, r: int) -> float:
    patch = np.asarray(depth[max(iv - r, 0):iv + r + 1, max(iu - r, 0):iu + r + 1], dtype=float)
    vals = patch[np.isfinite(patch) & (patch > 0.0)]
    return float(np.median(vals)) if vals.size else math.nan


def sample_depth(depth: np.ndarray, u: float, v: float, window: int = 5) -> float:
    """The depth (metres) at pixel (u, v): the median of the valid pixels of a ``window`` x
    ``window`` patch (default 5 x 5, clipped to the image); NaN when (u, v) is outside the image
    or no patch pixel is valid.

    Valid means finite and > 0: depth cameras write 0 (or NaN) where they have no measurement —
    at depth edges, on dark or shiny surfaces, in the projector's shadow — and those holes
    cluster exactly at a hand's silhouette. The median over a small patch drops the holes,
    rejects "flying pixels" (mixtures of hand and background at an edge) as long as they are
    fewer than half the patch, and absorbs the few pixels of landmark jitter; 5 x 5 is small
    enough to stay on the palm (a palm 8 cm wide spans ~50 px at 1 m with fx ≈ 600).

    Sub-pixel: the patch medians centred on the four pixels around (u, v) are interpolated
    bilinearly (patches with no valid pixel drop out, the weights renormalized), so on a slanted
    surface the depth belongs to (u, v) itself rather than to the nearest pixel centre — on a
    table seen at 45° from 1 m, one pixel is ~2 mm of depth.
    """
    if window < 1 or window % 2 == 0:
        raise ValueError(f"window must be an odd positive number of pixels, got {window!r}")
    u, v = float(u), float(v)
    if not (math.isfinite(u) and math.isfinite(v)):
        return math.nan
    h, w = depth.shape[:2]
    if not (-0.5 <= u <= w - 0.5 and -0.5 <= v <= h - 0.5):
        return math.nan
    r = window // 2
    u0, v0 = math.floor(u), math.floor(v)
    a, b = u - u0, v - v0
    total = 0.0
    weight = 0.0
    for du, dv, wt in ((0, 0, (1 - a) * (1 - b)), (1, 0, a * (1 - b)), (0, 1, (1 - a) * b),
                       (1, 1, a * b)):
        iu, iv = u0 + du, v0 + dv
        if wt <= 0.0 or not (0 <= iu < w and 0 <= iv < h):
            continue
        m = _patch_median(depth, iu, iv, r)
        if math.isfinite(m):
            total += wt * m
            weight += wt
    return total / weight if weight > 0.0 else math.nan
