"""The human-tracker seam: camera frames in, a 3-D hand pose in the cell frame out.

:class:`HumanTracker` is what a camera loop talks to; :class:`LandmarkHandTracker` implements it
around *any* 2-D hand-landmark detector (MediaPipe's in :mod:`.mediapipe_hands`, a synthetic one
in the tests) by adding the geometry — depth image first, the calibrated work plane when there
is no (valid) depth — and a velocity estimate. :func:`to_observation_pose` turns a pose into the
entry of an observation message (:func:`reactask.deploy.schema.encode_observation`), so a camera
can feed a reactask node.

No I/O and no third-party import but numpy: the detector is injected.
"""

from __future__ import annotations

import math
from dataclasses import KW_ONLY, dataclass
from typing import Any, Callable, Literal, Protocol, Sequence, runtime_checkable

import numpy as np

from ..core.trigger import RateEstimator
from .geometry import (N_LANDMARKS, PALM_LANDMARKS, ArrayLike, CameraExtrinsics,
                       CameraIntrinsics, deproject, intersect_plane_many, landmarks_to_pixels,
                       pixel_to_ray, sample_depth)

# The engine's estimator defaults (reactask.core.task.TriggerParams.tau_fast / tau_slow).
TAU_FAST = 0.08
TAU_SLOW = 0.32


@dataclass(frozen=True)
class Frame:
    """One camera frame: ``rgb`` (H, W, 3) uint8 in RGB order (OpenCV gives BGR: convert), an
    optional ``depth`` (H, W) float image in **metres** registered to the colour image (same
    pixels, same intrinsics; 0 or NaN where there is no measurement), and the capture ``time``
    in seconds (the clock the observations use)."""

    rgb: np.ndarray
    depth: np.ndarray | None = None
    _: KW_ONLY
    time: float

    def __post_init__(self) -> None:
        rgb = np.asarray(self.rgb)
        if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
            raise ValueError(f"rgb must be an (H, W, 3) uint8 image, got {rgb.shape} {rgb.dtype}")
        object.__setattr__(self, "rgb", rgb)
        if self.depth is not None:
            depth = np.asarray(self.depth)
            if depth.shape != rgb.shape[:2]:
                raise ValueError(f"depth must be (H, W) = {rgb.shape[:2]}, got {depth.shape}")
            if not np.issubdtype(depth.dtype, np.floating):
                raise TypeError(f"depth must be float metres, got {depth.dtype} (a 16-bit depth "
                                "image is usually millimetres: depth.astype(float) * 0.001, or "
                                "the camera's depth scale)")
            object.__setattr__(self, "depth", depth)
        t = float(self.time)
        if not math.isfinite(t):
            raise ValueError(f"time must be finite, got {self.time!r}")
        object.__setattr__(self, "time", t)


@dataclass(frozen=True)
class Detection:
    """One hand found by a 2-D detector: 21 MediaPipe-ordered ``landmarks`` (21, 3) with x / y
    normalized by the image width / height and MediaPipe's relative z (wrist 0, smaller nearer,
    about x's scale; 0 if the detector has none), ``handedness`` ("Left", "Right" or
    "unknown"), and a ``score`` in [0, 1]. ``world_landmarks`` (21, 3), metres around the hand's
    centre, is passed along when the detector has it."""

    landmarks: np.ndarray
    handedness: str = "unknown"
    score: float = 1.0
    world_landmarks: np.ndarray | None = None

    def __post_init__(self) -> None:
        lm = np.asarray(self.landmarks, dtype=float)
        if lm.shape == (N_LANDMARKS, 2):
            lm = np.column_stack([lm, np.zeros(N_LANDMARKS)])
        if lm.shape != (N_LANDMARKS, 3):
            raise ValueError(f"landmarks must be ({N_LANDMARKS}, 3), got {lm.shape}")
        object.__setattr__(self, "landmarks", lm)
        object.__setattr__(self, "score", float(self.score))
        if self.world_landmarks is not None:
            object.__setattr__(self, "world_landmarks",
                               np.asarray(self.world_landmarks, dtype=float))


Detector = Callable[[np.ndarray, float], Sequence[Detection]]


@dataclass(frozen=True)
class HandPose:
    """A tracked hand at ``time`` (the frame's capture time): ``position`` (3,) of the palm
    centre in the cell frame (metres), ``velocity`` (3,) in m/s (zeros while ``track_age`` is
    0: a (re)acquired hand has no velocity yet, never a stale one), the detector's
    ``confidence``, ``handedness``, the 21 landmarks in the cell frame (or None), ``source``
    ("depth" or "plane": how the third dimension was found) and ``track_age``, the seconds since
    this track was (re)acquired."""

    time: float
    position: np.ndarray
    velocity: np.ndarray
    confidence: float
    handedness: str
    landmarks_cell: np.ndarray | None = None
    source: Literal["depth", "plane"] = "depth"
    track_age: float = 0.0

    @property
    def speed(self) -> float:
        return float(np.linalg.norm(self.velocity))


@runtime_checkable
class HumanTracker(Protocol):
    """The seam a camera loop talks to: one frame in, the tracked hand (or None: no hand this
    frame) out; ``close`` releases the detector."""

    def update(self, frame: Frame) -> HandPose | None: ...

    def close(self) -> None: ...


class VelocityEstimator:
    """Velocity of a 3-D point sampled at irregular times, with restarts after dropouts.

    The choice: the engine's own trigger estimator (:class:`reactask.core.trigger.
    RateEstimator`, here over the 3-vector), the difference of a fast and a slow exponential moving average (time
    constants ``tau_fast`` < ``tau_slow``) divided by the difference of their lags. Each EMA lags
    a ramp by L, updated as L <- k (L + dt) with k = exp(-dt / tau), so the ratio is *exactly*
    the slope of a constant-velocity motion from the second sample on, whatever the frame
    timing (frames are dropped and jittered in practice), while averaging the landmark noise
    over ~tau_slow; an alpha-beta filter would need its gains re-derived per dt for the same.
    The price is a lag of about tau_slow after a change of velocity.

    Robust to dropouts: a sample more than ``max_gap`` seconds after the previous one (or a
    time that goes backwards) restarts the estimate at that sample, with velocity 0 — the
    velocity from before a gap is never reported after it. A sample at the same time as the
    previous one is ignored.
    """

    def __init__(self, *, tau_fast: float = TAU_FAST, tau_slow: float = TAU_SLOW,
                 max_gap: float = 0.3) -> None:
        if not (0.0 < tau_fast < tau_slow):
            raise ValueError("need 0 < tau_fast < tau_slow")
        if not max_gap > 0.0:
            raise ValueError("max_gap must be positive")
        self.tau_fast = float(tau_fast)
        self.tau_slow = float(tau_slow)
        self.max_gap = float(max_gap)
        self.reset()

    def reset(self) -> None:
        self._est: RateEstimator | None = None
        self._t0 = -math.inf
        self.velocity = np.zeros(3)

    @property
    def age(self) -> float:
        """Seconds since the estimate (re)started; 0 before any sample."""
        return 0.0 if self._est is None else self._est.t - self._t0

    @property
    def last_time(self) -> float | None:
        return None if self._est is None else self._est.t

    def update(self, position: ArrayLike, t: float) -> np.ndarray:
        p = np.asarray(position, dtype=float).reshape(3)
        t = float(t)
        est = self._est
        if est is None or t - est.t > self.max_gap or t < est.t:
            self._est = RateEstimator(p.copy(), t, self.tau_fast, self.tau_slow)
            self._t0 = t
            self.velocity = np.zeros(3)
        elif t > est.t:
            v = est.update(p, t)
            self.velocity = v if isinstance(v, np.ndarray) else np.zeros(3)
        return self.velocity.copy()


def _plane(plane: tuple[ArrayLike, ArrayLike] | None) -> tuple[np.ndarray, np.ndarray] | None:
    if plane is None:
        return None
    point, normal = plane
    p = np.asarray(point, dtype=float).reshape(3)
    n = np.asarray(normal, dtype=float).reshape(3)
    nn = float(np.linalg.norm(n))
    if not (np.all(np.isfinite(p)) and math.isfinite(nn) and nn > 1e-12):
        raise ValueError("plane must be (point, nonzero normal) with finite numbers")
    return p, n / nn


class LandmarkHandTracker:
    """A :class:`HumanTracker` around any 2-D hand-landmark ``detector(rgb, time) ->
    list[Detection]``.

    Per frame, for each detection with ``score >= min_score``:

    * **depth** (``frame.depth`` given): each landmark's depth is the median of the valid pixels
      of a ``depth_window`` x ``depth_window`` patch around it (:func:`.geometry.sample_depth`).
      The five palm landmarks (wrist, four MCPs) vote: their median depth is the palm's; a palm
      landmark whose depth is missing or more than ``depth_tolerance`` from it (it fell on the
      background behind the hand) is put at the palm's depth instead. The default, 0.1 m, is
      about a palm's length, so that a palm seen edge-on (its depths spread over its length) is
      not mistaken for an outlier, while the table or floor behind a raised hand is; it also
      bounds what one bad landmark can do to the mean (a fifth of it). The hand point
      is the mean of the five deprojected palm landmarks. At least 3 of the 5 must have a valid
      depth, else the frame falls back to the plane.
    * **work plane** (no depth, or not enough valid depth; ``plane=(point, normal)`` in the cell
      frame): each landmark's ray is intersected with the plane, the hand point is the mean of
      the five palm intersections. This assumes the hand is *on* the plane: a hand h above it,
      seen at an angle θ from the plane's normal, is placed h·tan θ too far along the view
      direction and h too low. Raise the plane by the usual hand height (a palm resting on the
      table is ~2 cm thick) to reduce it.
    * neither: the detection is dropped.

    Of the located hands, the one nearest the last pose is kept while the track is alive (last
    pose less than ``max_gap`` ago; ``select="nearest"``), else the most confident one
    (``select="confident"`` always takes the most confident one). Its velocity comes from a
    :class:`VelocityEstimator` that restarts after a gap of more than ``max_gap`` seconds.
    """

    def __init__(self, detector: Detector, intrinsics: CameraIntrinsics,
                 extrinsics: CameraExtrinsics, *,
                 plane: tuple[ArrayLike, ArrayLike] | None = None, depth_window: int = 5,
                 max_gap: float = 0.3, depth_tolerance: float = 0.1, min_score: float = 0.0,
                 select: Literal["nearest", "confident"] = "nearest",
                 tau_fast: float = TAU_FAST, tau_slow: float = TAU_SLOW) -> None:
        if depth_window < 1 or depth_window % 2 == 0:
            raise ValueError(f"depth_window must be an odd positive number, got {depth_window!r}")
        if not depth_tolerance > 0.0:
            raise ValueError("depth_tolerance must be positive")
        if select not in ("nearest", "confident"):
            raise ValueError(f"select must be 'nearest' or 'confident', got {select!r}")
        self.detector = detector
        self.intrinsics = intrinsics
        self.extrinsics = extrinsics
        self.plane = _plane(plane)
        self.depth_window = int(depth_window)
        self.max_gap = float(max_gap)
        self.depth_tolerance = float(depth_tolerance)
        self.min_score = float(min_score)
        self.select = select
        self.estimator = VelocityEstimator(tau_fast=tau_fast, tau_slow=tau_slow, max_gap=max_gap)
        self.last: HandPose | None = None

    # -- geometry ---------------------------------------------------------------------------

    def locate(self, detection: Detection, depth: np.ndarray | None = None
               ) -> tuple[np.ndarray, np.ndarray, Literal["depth", "plane"]] | None:
        """The palm centre (3,) and the 21 landmarks (21, 3), both in the cell frame, and the
        source, for one detection; None when it cannot be placed in 3-D."""
        intr, extr = self.intrinsics, self.extrinsics
        px = landmarks_to_pixels(detection.landmarks, intr)
        palm = list(PALM_LANDMARKS)
        if depth is not None:
            d = np.array([sample_depth(depth, u, v, self.depth_window) for u, v in px])
            dp = d[palm]
            valid = np.isfinite(dp)
            if int(valid.sum()) >= 3:
                ref = float(np.median(dp[valid]))
                ok = np.isfinite(d) & (np.abs(d - ref) <= self.depth_tolerance)
                # landmarks without a trustworthy depth: at the palm's depth plus MediaPipe's
                # relative z (x-normalized units: metres = z * width * depth / fx)
                rel = detection.landmarks[:, 2]
                guess = ref + (rel - float(np.median(rel[palm]))) * intr.width * ref / intr.fx
                dz = np.where(ok, d, guess)
                dz[palm] = np.where(ok[palm], d[palm], ref)
                pts = deproject(px[:, 0], px[:, 1], dz, intr, extr)
                return pts[palm].mean(axis=0), pts, "depth"
        if self.plane is not None:
            origin, dirs = pixel_to_ray(px[:, 0], px[:, 1], intr, extr)
            pts = intersect_plane_many(origin, dirs, *self.plane)
            if np.all(np.isfinite(pts[palm])):
                return pts[palm].mean(axis=0), pts, "plane"
        return None

    # -- the seam ---------------------------------------------------------------------------

    def update(self, frame: Frame) -> HandPose | None:
        intr = self.intrinsics
        h, w = frame.rgb.shape[:2]
        if (w, h) != (intr.width, intr.height):
            raise ValueError(f"frame is {w}x{h} but the intrinsics are for "
                             f"{intr.width}x{intr.height}: calibrate at this resolution")
        found = []
        for det in self.detector(frame.rgb, frame.time):
            if det.score < self.min_score:
                continue
            loc = self.locate(det, frame.depth)
            if loc is not None:
                found.append((det, *loc))
        if not found:
            return None
        last = self.last
        if (self.select == "nearest" and last is not None
                and 0.0 <= frame.time - last.time <= self.max_gap):
            pred = last.position + last.velocity * (frame.time - last.time)
            det, pos, pts, source = min(found, key=lambda f: float(np.linalg.norm(f[1] - pred)))
        else:
            det, pos, pts, source = max(found, key=lambda f: f[0].score)
        vel = self.estimator.update(pos, frame.time)
        pose = HandPose(time=frame.time, position=pos, velocity=vel, confidence=det.score,
                        handedness=det.handedness, landmarks_cell=pts, source=source,
                        track_age=self.estimator.age)
        self.last = pose
        return pose

    def reset(self) -> None:
        """Forget the track (e.g. after the camera moved)."""
        self.estimator.reset()
        self.last = None

    def close(self) -> None:
        close = getattr(self.detector, "close", None)
        if callable(close):
            close()

    def __enter__(self) -> LandmarkHandTracker:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def to_observation_pose(pose: HandPose) -> dict[str, Any]:
    """The entry of a human in an observation's ``poses`` (see
    :func:`reactask.deploy.schema.encode_observation`): ``{"p": [x, y, z], "stamp": t}``, the
    stamp being the frame's capture time, so the engine ages the pose by the camera's latency
    (``trigger.max_pose_age``)."""
    return {"p": [float(x) for x in pose.position], "stamp": float(pose.time)}
