"""MediaPipe Hands (the Tasks API's HandLandmarker) behind the :class:`.tracker.HumanTracker`
seam, and a small OpenCV frame source.

MediaPipe's wheel carries no model: the user downloads ``hand_landmarker.task`` from MediaPipe's
model page (:data:`MODEL_URL`) and passes its path — nothing is ever downloaded here. ``mediapipe``
and ``cv2`` are imported only when a detector or a video source is made, so the rest of the
package (the geometry, the tracker, the tests on synthetic landmarks) needs neither.
"""

from __future__ import annotations

import math
import os
import time as _time
from pathlib import Path
from typing import Any, Callable, Iterator, Literal

import numpy as np

from .geometry import CameraExtrinsics, CameraIntrinsics
from .tracker import Detection, Frame, HandPose, HumanTracker, LandmarkHandTracker

MODEL_URL = "https://ai.google.dev/edge/mediapipe/solutions/vision/hand_landmarker#models"
MODEL_ENV = "REACTASK_HAND_MODEL"
DEFAULT_MODEL = Path("models") / "hand_landmarker.task"


class ModelMissing(FileNotFoundError):
    """The ``hand_landmarker.task`` model file is not where it was said to be."""

    def __init__(self, path: str | os.PathLike[str] | None) -> None:
        self.path = None if path is None else Path(path)
        where = ("no model path was given and $" + MODEL_ENV + " is not set"
                 if path is None else f"no MediaPipe hand model at {str(path)!r}")
        super().__init__(
            f"{where}. MediaPipe ships no models: download hand_landmarker.task yourself from "
            f"{MODEL_URL} and pass its path (or set ${MODEL_ENV}, or put it at {DEFAULT_MODEL}); "
            "reactask never downloads it.")


def find_hand_model(path: str | os.PathLike[str] | None = None) -> Path | None:
    """The model file to use: ``path`` if given, else ``$REACTASK_HAND_MODEL``, else
    ``models/hand_landmarker.task`` (relative to the working folder); None when that file does
    not exist."""
    if path is None:
        env = os.environ.get(MODEL_ENV)
        path = env if env else DEFAULT_MODEL
    p = Path(path).expanduser()
    return p if p.is_file() else None


def video_timestamp_ms(t: float, last_ms: int | None) -> int:
    """A frame time in seconds as the strictly increasing whole milliseconds MediaPipe's VIDEO
    mode demands: rounded, and 1 ms after ``last_ms`` when it would not be later."""
    ms = int(math.floor(float(t) * 1000.0 + 0.5))
    return last_ms + 1 if last_ms is not None and ms <= last_ms else ms


def _import_mediapipe() -> Any:
    try:
        import mediapipe as mp
    except ImportError as e:  # pragma: no cover - depends on the install
        raise ImportError("MediaPipe is not installed: pip install 'reactask[perception]' "
                          f"(mediapipe >= 1.2): {e}") from e
    return mp


def detections_from_result(result: Any) -> list[Detection]:
    """A MediaPipe ``HandLandmarkerResult`` as :class:`Detection` objects, one per hand: the
    normalized ``hand_landmarks``, the best ``handedness`` category and its score, and the
    ``hand_world_landmarks`` (metres, hand-centred)."""
    out = []
    for i, lms in enumerate(result.hand_landmarks):
        cats = result.handedness[i] if i < len(result.handedness) else []
        best = max(cats, key=lambda c: c.score or 0.0) if cats else None
        world = None
        if i < len(result.hand_world_landmarks):
            world = np.array([[p.x, p.y, p.z] for p in result.hand_world_landmarks[i]],
                             dtype=float)
        out.append(Detection(
            landmarks=np.array([[p.x, p.y, p.z or 0.0] for p in lms], dtype=float),
            handedness=(best.category_name or "unknown") if best is not None else "unknown",
            score=float(best.score) if best is not None and best.score is not None else 1.0,
            world_landmarks=world))
    return out


class MediaPipeHandDetector:
    """A detector ``(rgb, time) -> list[Detection]`` on MediaPipe's HandLandmarker (Tasks API).

    ``model_path``: the user's ``hand_landmarker.task`` (None: ``$REACTASK_HAND_MODEL``, then
    ``models/hand_landmarker.task``); raises :class:`ModelMissing` (a FileNotFoundError that says
    where to get it) when absent. ``running_mode``: ``"video"`` (default: tracks hands between
    frames, which is faster and steadier; timestamps must increase — the frame time in whole ms,
    bumped by 1 ms when two frames round to the same ms) or ``"image"`` (every frame
    independent). MediaPipe's ``LIVE_STREAM`` mode is not offered: it answers asynchronously,
    later, from another thread, while the tracker needs the frame's own landmarks; to drop
    frames under load, run the tracker in its own thread on the newest frame instead.

    ``handedness`` is passed on as MediaPipe reports it (its docs: the subject's hand, not the
    viewer's; a horizontally mirrored image swaps them): check it once on your camera.
    ``score`` is the handedness classification's score, the per-hand confidence MediaPipe gives.
    """

    def __init__(self, model_path: str | os.PathLike[str] | None = None, *, num_hands: int = 2,
                 min_detection_confidence: float = 0.5, min_presence_confidence: float = 0.5,
                 min_tracking_confidence: float = 0.5,
                 running_mode: Literal["video", "image"] = "video") -> None:
        if running_mode not in ("video", "image"):
            raise ValueError(f"running_mode must be 'video' or 'image', got {running_mode!r} "
                             "(live_stream answers asynchronously; see the class docstring)")
        found = find_hand_model(model_path)
        if found is None:
            raise ModelMissing(model_path if model_path is not None
                               else os.environ.get(MODEL_ENV) or DEFAULT_MODEL)
        mp = _import_mediapipe()
        self._mp = mp
        self.model_path = found
        self.running_mode = running_mode
        vision = mp.tasks.vision
        mode = vision.RunningMode.VIDEO if running_mode == "video" else vision.RunningMode.IMAGE
        options = vision.HandLandmarkerOptions(
            base_options=mp.tasks.BaseOptions(model_asset_path=str(found)),
            running_mode=mode, num_hands=int(num_hands),
            min_hand_detection_confidence=float(min_detection_confidence),
            min_hand_presence_confidence=float(min_presence_confidence),
            min_tracking_confidence=float(min_tracking_confidence))
        try:
            self._landmarker = vision.HandLandmarker.create_from_options(options)
        except (RuntimeError, ValueError) as e:
            raise RuntimeError(f"MediaPipe could not load {str(found)!r} as a hand landmarker "
                               f"model (get hand_landmarker.task from {MODEL_URL}): {e}") from e
        self._last_ms: int | None = None

    def _timestamp_ms(self, t: float) -> int:
        self._last_ms = video_timestamp_ms(t, self._last_ms)
        return self._last_ms

    def __call__(self, rgb: np.ndarray, time: float) -> list[Detection]:
        if self._landmarker is None:
            raise RuntimeError("MediaPipeHandDetector is closed")
        mp = self._mp
        image = mp.Image(image_format=mp.ImageFormat.SRGB, data=np.ascontiguousarray(rgb))
        if self.running_mode == "video":
            result = self._landmarker.detect_for_video(image, self._timestamp_ms(time))
        else:
            result = self._landmarker.detect(image)
        return detections_from_result(result)

    def close(self) -> None:
        if self._landmarker is not None:
            self._landmarker.close()
            self._landmarker = None

    def __enter__(self) -> MediaPipeHandDetector:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


class MediaPipeHandTracker(LandmarkHandTracker):
    """:class:`LandmarkHandTracker` on :class:`MediaPipeHandDetector`. The detector's keywords
    (``num_hands``, ``min_detection_confidence``, ``min_presence_confidence``,
    ``min_tracking_confidence``, ``running_mode``) go to MediaPipe, the rest to the tracker."""

    def __init__(self, model_path: str | os.PathLike[str] | None,
                 intrinsics: CameraIntrinsics, extrinsics: CameraExtrinsics, *,
                 num_hands: int = 2, min_detection_confidence: float = 0.5,
                 min_presence_confidence: float = 0.5, min_tracking_confidence: float = 0.5,
                 running_mode: Literal["video", "image"] = "video", **tracker_kw: Any) -> None:
        detector = MediaPipeHandDetector(
            model_path, num_hands=num_hands, min_detection_confidence=min_detection_confidence,
            min_presence_confidence=min_presence_confidence,
            min_tracking_confidence=min_tracking_confidence, running_mode=running_mode)
        super().__init__(detector, intrinsics, extrinsics, **tracker_kw)


def iter_frames(source: str | os.PathLike[str] | int, *,
                clock: Callable[[], float] | None = None,
                max_frames: int | None = None) -> Iterator[Frame]:
    """Frames (RGB, no depth) from a video file or a camera index through ``cv2.VideoCapture``.

    Times: ``clock()`` at capture when given; else, for a camera, ``time.monotonic()``; for a
    file, the file's own timestamps (``CAP_PROP_POS_MSEC``, or frame index / fps when the
    container has none), so a recording replays with its real timing however fast it is read.
    Times are forced strictly increasing. An RGB-D camera needs its own SDK (depth aligned to
    colour): build :class:`Frame` objects from it directly.
    """
    try:
        import cv2
    except ImportError as e:  # pragma: no cover - depends on the install
        raise ImportError("OpenCV is needed to read video: pip install opencv-python "
                          f"(it comes with mediapipe): {e}") from e
    is_camera = isinstance(source, int)
    cap = cv2.VideoCapture(source if is_camera else str(source))
    if not cap.isOpened():
        raise OSError(f"cv2.VideoCapture could not open {source!r}")
    fps = cap.get(cv2.CAP_PROP_FPS) or 0.0
    last = -math.inf
    n = 0
    try:
        while max_frames is None or n < max_frames:
            ok, bgr = cap.read()
            if not ok:
                break
            if clock is not None:
                t = float(clock())
            elif is_camera:
                t = _time.monotonic()
            else:
                ms = cap.get(cv2.CAP_PROP_POS_MSEC)
                t = ms / 1000.0 if ms > 0.0 else (n / fps if fps > 0.0 else n / 30.0)
            if not math.isfinite(t) or t <= last:  # a stalled clock or a bad container stamp
                t = last + 1e-6 if math.isfinite(last) else 0.0
            last = t
            n += 1
            yield Frame(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), time=t)
    finally:
        cap.release()


def track_video(source: str | os.PathLike[str] | int, tracker: HumanTracker, *,
                clock: Callable[[], float] | None = None,
                max_frames: int | None = None) -> Iterator[HandPose]:
    """The hand poses ``tracker`` finds in a video file or camera (see :func:`iter_frames`);
    frames without a hand yield nothing — use ``iter_frames`` and ``tracker.update`` directly to
    act on those too (publish the last pose with its old stamp, or the human as unknown: a
    frame without a hand is no evidence that the person has left, docs/perception.md)."""
    for frame in iter_frames(source, clock=clock, max_frames=max_frames):
        pose = tracker.update(frame)
        if pose is not None:
            yield pose
