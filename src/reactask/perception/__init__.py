"""Perception: camera frames → 3-D hand poses in the cell frame, to feed a reactask node.

``geometry`` (pure numpy): intrinsics, the camera's pose in the cell frame, rays, deprojection,
the work plane, the palm-centre reference point. ``tracker``: the :class:`HumanTracker` seam,
:class:`LandmarkHandTracker` around any landmark detector, velocity estimation,
:func:`to_observation_pose`. ``mediapipe_hands``: MediaPipe's HandLandmarker (the user supplies
``hand_landmarker.task``) and an OpenCV frame source; mediapipe and cv2 are imported lazily.
See docs/perception.md.
"""

from .geometry import (CameraExtrinsics, CameraIntrinsics, deproject, intersect_plane,
                       landmarks_to_pixels, palm_centre, pixel_to_ray, project, sample_depth)
from .mediapipe_hands import (MODEL_URL, MediaPipeHandDetector, MediaPipeHandTracker,
                              ModelMissing, find_hand_model, iter_frames, track_video)
from .tracker import (Detection, Frame, HandPose, HumanTracker, LandmarkHandTracker,
                      VelocityEstimator, to_observation_pose)

__all__ = [
    "CameraExtrinsics", "CameraIntrinsics", "Detection", "Frame", "HandPose", "HumanTracker",
    "LandmarkHandTracker", "MODEL_URL", "MediaPipeHandDetector", "MediaPipeHandTracker",
    "ModelMissing", "VelocityEstimator", "deproject", "find_hand_model", "intersect_plane",
    "iter_frames", "landmarks_to_pixels", "palm_centre", "pixel_to_ray", "project",
    "sample_depth", "to_observation_pose", "track_video",
]
