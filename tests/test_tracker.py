"""Perception: camera geometry with hand-worked numbers, the hand tracker on synthetic landmarks
(a 3-D hand projected through a known camera), velocity and dropouts, and MediaPipe where a
``hand_landmarker.task`` model file is present."""

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reactask.perception import (CameraExtrinsics, CameraIntrinsics, Detection, Frame, HandPose,
                                 HumanTracker, LandmarkHandTracker, VelocityEstimator, deproject,
                                 intersect_plane, landmarks_to_pixels, palm_centre, pixel_to_ray,
                                 project, sample_depth, to_observation_pose)
from reactask.perception.geometry import PALM_LANDMARKS, pixels_to_landmarks

W, H = 640, 480
INTR = CameraIntrinsics(600.0, 600.0, 319.5, 239.5, W, H)
# a camera 0.9 m above the table, in front of and to the side of the work area, looking down
EXTR = CameraExtrinsics.look_at(eye=(0.5, -0.6, 0.9), target=(0.4, 0.1, 0.0))
TABLE = ((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
RGB = np.zeros((H, W, 3), dtype=np.uint8)
FAST = settings(max_examples=100, deadline=None, database=None)


# -- geometry -----------------------------------------------------------------------------------

def test_the_principal_point_deprojects_onto_the_optical_axis():
    assert np.allclose(deproject(INTR.cx, INTR.cy, 2.0, INTR), [0.0, 0.0, 2.0], atol=1e-15)
    p = deproject(INTR.cx, INTR.cy, 2.0, INTR, EXTR)
    assert np.allclose(p, EXTR.t + 2.0 * EXTR.R[:, 2], atol=1e-12)
    origin, d = pixel_to_ray(INTR.cx, INTR.cy, INTR, EXTR)
    assert np.allclose(origin, EXTR.t) and np.allclose(d, EXTR.R[:, 2])


def test_deproject_by_hand():
    # 60 px right of and 30 px below the principal point at z = 1.5 m: x = 60/600 * 1.5
    assert np.allclose(deproject(379.5, 269.5, 1.5, INTR), [0.15, 0.075, 1.5], atol=1e-12)
    # the same point by its range sqrt(0.15² + 0.075² + 1.5²)
    rng = math.sqrt(0.15 ** 2 + 0.075 ** 2 + 1.5 ** 2)
    assert np.allclose(deproject(379.5, 269.5, rng, INTR, kind="range"), [0.15, 0.075, 1.5],
                       atol=1e-12)
    with pytest.raises(ValueError):
        deproject(0, 0, 1.0, INTR, kind="disparity")


def test_a_known_point_projects_and_deprojects_back():
    p = np.array([0.37, 0.05, 0.12])
    u, v, z = project(p, INTR, EXTR)
    assert 0 <= u < W and 0 <= v < H and z > 0
    assert np.linalg.norm(deproject(u, v, z, INTR, EXTR) - p) < 1e-9


def test_a_camera_looking_down_at_a_table_meets_it_at_a_known_point():
    cam = CameraExtrinsics.look_at(eye=(0.0, 0.0, 1.2), target=(0.0, 0.0, 0.0), up=(0, 1, 0))
    # looking straight down with the image's top towards +y: camera x = cell +x, y = cell -y
    assert np.allclose(cam.R, [[1, 0, 0], [0, -1, 0], [0, 0, -1]])
    table = ((0.0, 0.0, 0.75), (0.0, 0.0, 1.0))  # a table top 0.75 m high, 0.45 m below
    o, d = pixel_to_ray(INTR.cx, INTR.cy, INTR, cam)
    assert np.allclose(intersect_plane(o, d, *table), [0.0, 0.0, 0.75])
    o, d = pixel_to_ray(INTR.cx + 100.0, INTR.cy - 60.0, INTR, cam)
    # 100 px right: +x by 100/600 * 0.45; 60 px up: +y by 60/600 * 0.45
    assert np.allclose(intersect_plane(o, d, *table), [0.075, 0.045, 0.75], atol=1e-12)
    # a ray parallel to the table, and a table above the camera looking down: no point
    assert intersect_plane(o, (1.0, 0.0, 0.0), *table) is None
    assert intersect_plane(o, d, (0.0, 0.0, 2.0), (0.0, 0.0, 1.0)) is None


def test_look_at_is_a_rotation_pointing_at_the_target():
    R = EXTR.R
    assert np.allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert math.isclose(np.linalg.det(R), 1.0, abs_tol=1e-12)
    to_target = np.array([0.4, 0.1, 0.0]) - EXTR.t
    assert np.allclose(R[:, 2], to_target / np.linalg.norm(to_target))
    assert R[2, 1] < 0.0  # image down (camera +y) points down in the cell
    with pytest.raises(ValueError, match="parallel"):
        CameraExtrinsics.look_at(eye=(0, 0, 1), target=(0, 0, 0), up=(0, 0, 1))
    with pytest.raises(ValueError, match="rotation"):
        CameraExtrinsics(np.diag([1.0, 1.0, -1.0]), np.zeros(3))
    with pytest.raises(ValueError, match="rotation"):
        CameraExtrinsics(2.0 * np.eye(3), np.zeros(3))


def test_extrinsics_from_opencv_rvec_tvec():
    # solvePnP's tvec is the cell origin in the camera frame: no rotation, 1 m ahead
    cam = CameraExtrinsics.from_rvec_tvec([0.0, 0.0, 0.0], [0.0, 0.0, 1.0])
    assert np.allclose(cam.t, [0.0, 0.0, -1.0]) and np.allclose(cam.R, np.eye(3))
    # a quarter turn about z: R_cw maps cell x to camera y
    cam = CameraExtrinsics.from_rvec_tvec([0.0, 0.0, math.pi / 2], [0.0, 0.0, 0.0])
    assert np.allclose(cam.to_camera([1.0, 0.0, 0.0]), [0.0, 1.0, 0.0], atol=1e-12)
    assert np.allclose(cam.to_cell(cam.to_camera([0.3, -0.2, 0.7])), [0.3, -0.2, 0.7])


def test_intrinsics_are_validated_and_from_fov_is_the_pinhole():
    k = CameraIntrinsics.from_fov(640, 480, 90.0)
    assert math.isclose(k.fx, 320.0) and k.fy == k.fx and (k.cx, k.cy) == (319.5, 239.5)
    assert np.allclose(k.matrix, [[320, 0, 319.5], [0, 320, 239.5], [0, 0, 1]])
    assert CameraIntrinsics.from_matrix(k.matrix, 640, 480) == k
    for bad in (dict(fx=0.0), dict(fy=-1.0), dict(cx=math.nan), dict(width=0),
                dict(height=2.5)):
        kw = dict(fx=600.0, fy=600.0, cx=319.5, cy=239.5, width=640, height=480) | bad
        with pytest.raises(ValueError):
            CameraIntrinsics(**kw)
    with pytest.raises(ValueError):
        CameraIntrinsics.from_fov(640, 480, 180.0)


def test_mediapipe_coordinates_are_width_and_height_normalized():
    k = CameraIntrinsics(500.0, 500.0, 639.5, 359.5, 1280, 720)
    px = landmarks_to_pixels(np.array([[0.5, 0.5, 0.0], [0.0, 0.0, 0.0], [1.0, 1.0, 0.3]]), k)
    # the image centre is the principal point; the outer edges are -0.5 and W - 0.5
    assert np.allclose(px, [[639.5, 359.5], [-0.5, -0.5], [1279.5, 719.5]])
    assert np.allclose(landmarks_to_pixels(pixels_to_landmarks(px, k), k), px)


def test_palm_centre_is_the_mean_of_wrist_and_mcps():
    pts = np.zeros((21, 3))
    pts[list(PALM_LANDMARKS)] = [[0, 0, 0], [1, 2, 0], [2, 2, 0], [3, 2, 0], [4, 2, 0]]
    pts[[4, 8, 12, 16, 20]] = 100.0  # fingertips do not count
    assert np.allclose(palm_centre(pts), [2.0, 1.6, 0.0])
    with pytest.raises(ValueError):
        palm_centre(np.zeros((20, 3)))


@st.composite
def cameras_and_points(draw):
    f = st.floats(-2.0, 2.0, allow_nan=False)
    eye = np.array([draw(f), draw(f), draw(st.floats(0.2, 3.0))])
    target = np.array([draw(f), draw(f), draw(st.floats(-0.5, 0.5))])
    if np.linalg.norm(target - eye) < 0.1 or np.linalg.norm(np.cross(target - eye,
                                                                     [0, 0, 1])) < 1e-3:
        target = eye + np.array([0.3, 0.2, -1.0])
    cam = CameraExtrinsics.look_at(eye, target)
    z = draw(st.floats(0.05, 8.0))
    xy = np.array([draw(st.floats(-1.0, 1.0)), draw(st.floats(-1.0, 1.0))]) * z
    intr = CameraIntrinsics(draw(st.floats(100.0, 2000.0)), draw(st.floats(100.0, 2000.0)),
                            draw(st.floats(0.0, 1920.0)), draw(st.floats(0.0, 1080.0)),
                            1920, 1080)
    return intr, cam, cam.to_cell([xy[0], xy[1], z])


@FAST
@given(cameras_and_points())
def test_projection_round_trip_for_points_in_front_of_any_camera(case):
    intr, cam, p = case
    u, v, z = project(p, intr, cam)
    assert z > 0
    assert np.linalg.norm(deproject(u, v, z, intr, cam) - p) < 1e-9
    rng = float(np.linalg.norm(p - cam.t))
    assert np.linalg.norm(deproject(u, v, rng, intr, cam, kind="range") - p) < 1e-9
    o, d = pixel_to_ray(u, v, intr, cam)
    assert np.linalg.norm(o + rng * d - p) < 1e-9


def test_depth_median_ignores_holes():
    d = np.full((20, 20), 1.25)
    d[8:13, 8:13] = 0.0          # the whole 5x5 window around (10, 10) ...
    d[10, 10] = 1.25             # ... but three pixels are holes: zeros and NaN
    d[9, 9] = 1.25
    d[11, 12] = np.nan
    d[12, 8] = 1.30
    assert math.isclose(sample_depth(d, 10, 10, 5), float(np.median([1.25, 1.25, 1.30])))
    d = np.full((20, 20), 1.25)
    d[8:13, 8:11] = 0.0          # 15 of 25 pixels are holes
    d[9, 12] = np.inf            # and one is garbage
    assert sample_depth(d, 10, 10, 5) == 1.25
    assert math.isnan(sample_depth(np.zeros((20, 20)), 10, 10))
    assert math.isnan(sample_depth(d, -3.0, 10.0)) and math.isnan(sample_depth(d, 10, 25))
    assert sample_depth(d, 0, 0, 5) == 1.25  # clipped at the corner
    with pytest.raises(ValueError):
        sample_depth(d, 10, 10, 4)


def test_depth_is_interpolated_between_pixels_on_a_slope():
    ramp = np.tile(1.0 + 0.002 * np.arange(40.0), (30, 1))  # 2 mm a pixel along u
    assert math.isclose(sample_depth(ramp, 10.25, 12.0), 1.0 + 0.002 * 10.25, rel_tol=1e-12)
    assert math.isclose(sample_depth(ramp, 17.5, 3.7), 1.0 + 0.002 * 17.5, rel_tol=1e-12)


# -- synthetic hands ----------------------------------------------------------------------------

def flat_hand() -> np.ndarray:
    """21 landmarks (metres) of a flat, spread right hand in its own x-y plane, the palm centre
    (mean of wrist and MCPs) at the origin."""
    pts = np.zeros((21, 3))
    pts[0] = (0.0, 0.0, 0.0)
    for k, a in enumerate((0.4, 0.6, 0.75, 0.9)):  # thumb CMC..tip
        pts[1 + k] = (-0.02 - 0.022 * (k + 1) * math.cos(a), 0.02 + 0.02 * (k + 1) * math.sin(a),
                      0.0)
    for f, x in enumerate((-0.03, -0.01, 0.01, 0.03)):  # index, middle, ring, pinky
        base = 5 + 4 * f
        for j in range(4):
            pts[base + j] = (x * (1 + 0.1 * j), 0.085 + 0.028 * j, 0.0)
    return pts - pts[list(PALM_LANDMARKS)].mean(axis=0)


def rot(axis, angle) -> np.ndarray:
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def hand_at(centre, R=np.eye(3)) -> np.ndarray:
    return np.asarray(centre, float) + flat_hand() @ np.asarray(R).T


def detect(points_cell, intr=INTR, extr=EXTR, score=0.9, handedness="Right") -> Detection:
    """What a perfect 2-D detector would report for a 3-D hand: normalized landmarks."""
    u, v, z = project(points_cell, intr, extr)
    zrel = (z - z[0]) * intr.fx / (intr.width * z[0])  # MediaPipe's relative z, x's scale
    return Detection(pixels_to_landmarks(np.column_stack([u, v]), intr, zrel), handedness, score)


def plane_depth(point, normal, intr=INTR, extr=EXTR) -> np.ndarray:
    """The z-depth image of the plane (point, normal) given in the cell frame."""
    n = extr.R.T @ np.asarray(normal, float)       # normal in the camera frame
    c = float(n @ extr.to_camera(point))            # plane: n . p_cam = c
    uu, vv = np.meshgrid(np.arange(intr.width, dtype=float), np.arange(intr.height, dtype=float))
    denom = n[0] * (uu - intr.cx) / intr.fx + n[1] * (vv - intr.cy) / intr.fy + n[2]
    with np.errstate(divide="ignore"):
        z = c / denom
    return np.where(z > 0, z, 0.0)


class Scripted:
    """A detector that replays what it is told to see."""

    def __init__(self):
        self.next: list[Detection] = []
        self.closed = False

    def __call__(self, rgb, time):
        assert rgb.shape == (H, W, 3)
        return list(self.next)

    def close(self):
        self.closed = True


def test_the_palm_centre_is_recovered_from_a_depth_image():
    det = Scripted()
    tracker = LandmarkHandTracker(det, INTR, EXTR)
    assert isinstance(tracker, HumanTracker)
    # on the table (a slanted surface for this camera), turned 30° about the vertical
    centre = np.array([0.42, 0.08, 0.0])
    pts = hand_at(centre, rot((0, 0, 1), math.radians(30)))
    det.next = [detect(pts)]
    pose = tracker.update(Frame(RGB, plane_depth(*TABLE), time=0.0))
    assert pose is not None and pose.source == "depth"
    assert np.linalg.norm(pose.position - centre) < 1e-3
    assert np.abs(pose.landmarks_cell - pts).max() < 2e-3
    assert pose.handedness == "Right" and pose.confidence == 0.9
    assert np.all(pose.velocity == 0.0) and pose.track_age == 0.0
    # held up in the air facing the camera at an angle: the depth image is the palm's plane
    centre = np.array([0.30, -0.05, 0.25])
    R = rot((1, 0.3, 0), math.radians(70))
    normal = R[:, 2]
    tracker.reset()
    det.next = [detect(hand_at(centre, R))]
    pose = tracker.update(Frame(RGB, plane_depth(centre, normal), time=1.0))
    assert pose.source == "depth" and np.linalg.norm(pose.position - centre) < 1e-3


def test_the_palm_centre_is_recovered_from_the_work_plane_alone():
    det = Scripted()
    tracker = LandmarkHandTracker(det, INTR, EXTR, plane=TABLE)
    centre = np.array([0.35, 0.15, 0.0])
    det.next = [detect(hand_at(centre, rot((0, 0, 1), -0.4)))]
    pose = tracker.update(Frame(RGB, time=0.0))
    assert pose.source == "plane" and np.linalg.norm(pose.position - centre) < 1e-3
    # a raised work plane (a hand resting 2 cm above the table top)
    tracker = LandmarkHandTracker(det, INTR, EXTR, plane=((0, 0, 0.02), (0, 0, 2.0)))
    det.next = [detect(hand_at(centre + [0, 0, 0.02]))]
    pose = tracker.update(Frame(RGB, time=0.0))
    assert np.linalg.norm(pose.position - (centre + [0, 0, 0.02])) < 1e-3
    # no depth and no plane: the hand cannot be placed
    assert LandmarkHandTracker(det, INTR, EXTR).update(Frame(RGB, time=0.0)) is None


def test_invalid_depth_falls_back_to_the_plane_and_holes_are_ignored():
    det = Scripted()
    tracker = LandmarkHandTracker(det, INTR, EXTR, plane=TABLE)
    centre = np.array([0.40, 0.10, 0.0])
    pts = hand_at(centre)
    det.next = [detect(pts)]
    pose = tracker.update(Frame(RGB, np.zeros((H, W)), time=0.0))
    assert pose.source == "plane" and np.linalg.norm(pose.position - centre) < 1e-3
    # a hand facing the camera (constant depth); most of the pixels around each palm landmark
    # are holes (zeros) and NaN, one palm landmark falls entirely on a hole
    tracker = LandmarkHandTracker(det, INTR, EXTR)
    cam = CameraExtrinsics.look_at(eye=(0.3, 0.0, 1.0), target=(0.3, 0.0, 0.0), up=(0, 1, 0))
    tracker.extrinsics = cam
    centre = np.array([0.32, 0.03, 0.35])
    det.next = [detect(hand_at(centre), extr=cam)]
    depth = plane_depth(centre, (0, 0, 1), extr=cam)
    rng = np.random.default_rng(3)
    depth[rng.random(depth.shape) < 0.45] = 0.0
    depth[rng.random(depth.shape) < 0.05] = np.nan
    u, v, _ = project(hand_at(centre)[5], INTR, cam)
    depth[int(v) - 4:int(v) + 5, int(u) - 4:int(u) + 5] = 0.0
    pose = tracker.update(Frame(RGB, depth, time=0.0))
    assert pose.source == "depth" and np.linalg.norm(pose.position - centre) < 1e-3


def test_a_palm_landmark_on_the_background_is_outvoted():
    det = Scripted()
    tracker = LandmarkHandTracker(det, INTR, EXTR)
    centre = np.array([0.40, 0.10, 0.15])      # a hand held 15 cm above the table
    R = np.eye(3)
    det.next = [detect(hand_at(centre, R))]
    depth = plane_depth(centre, (0, 0, 1))     # its plane (parallel to the table) ...
    u, v, _ = project(hand_at(centre, R)[17], INTR, EXTR)
    table = plane_depth(*TABLE)
    sl = np.s_[int(v) - 6:int(v) + 7, int(u) - 6:int(u) + 7]
    depth[sl] = table[sl]                      # ... but the pinky MCP sees the table behind
    pose = tracker.update(Frame(RGB, depth, time=0.0))
    # the pinky MCP is put at the palm's median depth: under 2 mm off, where taking the table's
    # depth (no outlier test) would be 4 cm off
    assert np.linalg.norm(pose.position - centre) < 0.002
    naive = LandmarkHandTracker(det, INTR, EXTR, depth_tolerance=10.0)
    assert np.linalg.norm(naive.update(Frame(RGB, depth, time=0.0)).position - centre) > 0.03


def test_velocity_converges_for_a_hand_moving_at_constant_velocity():
    rng = np.random.default_rng(0)
    vel = np.array([0.25, -0.12, 0.0])
    det = Scripted()
    on_table = LandmarkHandTracker(det, INTR, EXTR, plane=TABLE)
    t, poses = 0.0, []
    while t < 1.0:
        p = np.array([0.3, 0.15, 0.0]) + vel * t
        det.next = [detect(hand_at(p))]
        poses.append(on_table.update(Frame(RGB, time=t)))
        t += 1 / 30 + rng.uniform(-0.008, 0.008)  # jittered frame times
    assert np.linalg.norm(poses[-1].velocity - vel) < 0.05 * np.linalg.norm(vel)
    assert poses[-1].track_age > 0.9
    # in 3-D with a depth image, the hand rising as it moves
    vel = np.array([-0.1, 0.2, 0.15])
    tracker = LandmarkHandTracker(det, INTR, EXTR)
    for k in range(20):
        t = k / 15
        p = np.array([0.45, 0.0, 0.1]) + vel * t
        det.next = [detect(hand_at(p))]
        pose = tracker.update(Frame(RGB, plane_depth(p, (0, 0, 1)), time=t))
    assert pose.source == "depth"
    assert np.linalg.norm(pose.velocity - vel) < 0.05 * np.linalg.norm(vel)


def test_velocity_estimator_averages_noise():
    rng = np.random.default_rng(1)
    est = VelocityEstimator()
    vel = np.array([0.2, 0.0, -0.1])
    out = []
    for k in range(90):
        t = k / 30
        v = est.update(vel * t + rng.normal(0, 0.001, 3), t)
        if t > 2.0:
            out.append(v)
    assert np.linalg.norm(np.mean(out, axis=0) - vel) < 0.05 * np.linalg.norm(vel)
    # a finite difference of the same positions would be ~60 mm/s noisy; this is a few mm/s
    assert np.std(np.array(out)[:, 0]) < 0.02


def test_a_dropout_longer_than_max_gap_leaves_no_stale_velocity():
    det = Scripted()
    tracker = LandmarkHandTracker(det, INTR, EXTR, plane=TABLE, max_gap=0.3)
    vel = np.array([0.3, 0.0, 0.0])
    for k in range(30):
        t = k / 30
        det.next = [detect(hand_at(np.array([0.2, 0.1, 0.0]) + vel * t))]
        pose = tracker.update(Frame(RGB, time=t))
    assert pose.speed > 0.25
    # the hand is lost for 0.5 s (no detection: no pose) ...
    det.next = []
    for k in range(15):
        assert tracker.update(Frame(RGB, time=1.0 + k / 30)) is None
    # ... and comes back still, elsewhere: no velocity carried over the gap
    still = np.array([0.45, 0.2, 0.0])
    det.next = [detect(hand_at(still))]
    pose = tracker.update(Frame(RGB, time=1.5))
    assert np.all(pose.velocity == 0.0) and pose.track_age == 0.0
    pose = tracker.update(Frame(RGB, time=1.5 + 1 / 30))
    assert pose.speed < 1e-6 and pose.track_age > 0
    # a short gap (< max_gap) keeps the track and its estimate
    est = VelocityEstimator(max_gap=0.3)
    for k in range(30):
        est.update([0.1 * k / 30, 0, 0], k / 30)
    assert np.allclose(est.update([0.1 * 1.2, 0, 0], 1.2), [0.1, 0, 0], atol=1e-9)
    assert est.age > 1.0
    # time going backwards restarts too
    assert np.all(est.update([0.0, 0, 0], 0.5) == 0.0) and est.age == 0.0


def test_the_most_confident_hand_is_picked_then_the_nearest_to_the_last():
    det = Scripted()
    tracker = LandmarkHandTracker(det, INTR, EXTR, plane=TABLE, min_score=0.3)
    a, b = np.array([0.30, 0.05, 0.0]), np.array([0.50, 0.20, 0.0])
    det.next = [detect(hand_at(a), score=0.6, handedness="Left"),
                detect(hand_at(b), score=0.8), detect(hand_at(a + [0.1, 0.1, 0.0]), score=0.2)]
    assert np.linalg.norm(tracker.update(Frame(RGB, time=0.0)).position - b) < 1e-3
    # now the other hand is more confident, but the tracked one is still there
    det.next = [detect(hand_at(a), score=0.95, handedness="Left"),
                detect(hand_at(b + [0.01, 0.01, 0.0]), score=0.7)]
    pose = tracker.update(Frame(RGB, time=0.05))
    assert np.linalg.norm(pose.position - (b + [0.01, 0.01, 0.0])) < 1e-3
    assert pose.handedness == "Right"
    # after a gap the most confident wins again; select="confident" always takes it
    assert tracker.update(Frame(RGB, time=1.0)).handedness == "Left"
    conf = LandmarkHandTracker(det, INTR, EXTR, plane=TABLE, select="confident")
    conf.update(Frame(RGB, time=0.0))
    assert conf.update(Frame(RGB, time=0.01)).handedness == "Left"
    tracker.close()
    assert det.closed


def test_frames_and_detections_are_validated():
    with pytest.raises(ValueError, match="uint8"):
        Frame(np.zeros((H, W, 3)), time=0.0)
    with pytest.raises(TypeError, match="metres"):
        Frame(RGB, np.zeros((H, W), dtype=np.uint16), time=0.0)
    with pytest.raises(ValueError, match="depth"):
        Frame(RGB, np.zeros((H, W - 1)), time=0.0)
    with pytest.raises(ValueError):
        Frame(RGB, time=math.nan)
    with pytest.raises(ValueError):
        Detection(np.zeros((20, 3)))
    assert Detection(np.zeros((21, 2))).landmarks.shape == (21, 3)
    tracker = LandmarkHandTracker(Scripted(), INTR, EXTR, plane=TABLE)
    with pytest.raises(ValueError, match="calibrate"):
        tracker.update(Frame(np.zeros((240, 320, 3), np.uint8), time=0.0))
    with pytest.raises(ValueError):
        LandmarkHandTracker(Scripted(), INTR, EXTR, depth_window=4)


def test_a_pose_becomes_an_observation_entry():
    from reactask.deploy.schema import encode_observation

    pose = HandPose(time=12.31, position=np.array([0.1, 0.2, 0.03]), velocity=np.zeros(3),
                    confidence=0.9, handedness="Right")
    entry = to_observation_pose(pose)
    assert entry == {"p": [0.1, 0.2, 0.03], "stamp": 12.31}
    payload = encode_observation(12.34, {"A1": [0.0, -0.2, 0.3], "H": entry},
                                 humans={"H": "tracked"})
    assert json.loads(payload)["poses"]["H"] == {"p": [0.1, 0.2, 0.03], "stamp": 12.31}
    # and a node's engine reads it with the measurement's time
    from reactask.core import Engine, HumanSpec, ObjectSpec, RobotSpec, SubtaskSpec, TaskSpec
    from reactask.deploy.schema import decode_observation

    engine = Engine(TaskSpec(name="cam", humans=(HumanSpec("H"),),
                             robots=(RobotSpec("A1", home=(0.0, -0.2, 0.3), subtasks=(
                                 SubtaskSpec("B", target=(0.2, 0.0, 0.02)),)),),
                             objects=(ObjectSpec("B", (0.0, 0.2, 0.02)),)))
    obs, _ = decode_observation(payload, engine)
    k = engine.model.index["H"]
    assert np.allclose(obs.positions[k], [0.1, 0.2, 0.03]) and obs.stamps[k] == 12.31


# -- MediaPipe and OpenCV -----------------------------------------------------------------------

def test_video_timestamps_strictly_increase():
    from reactask.perception.mediapipe_hands import video_timestamp_ms

    assert video_timestamp_ms(1.2344, None) == 1234
    assert video_timestamp_ms(1.2341, 1234) == 1235
    assert video_timestamp_ms(1.5, 1235) == 1500


def test_mediapipe_results_become_detections():
    mp = pytest.importorskip("mediapipe", reason="mediapipe is not installed")
    from mediapipe.tasks.python.components.containers import category, landmark

    from reactask.perception.mediapipe_hands import detections_from_result

    lms = detect(hand_at([0.4, 0.1, 0.0])).landmarks
    result = mp.tasks.vision.HandLandmarkerResult(
        handedness=[[category.Category(index=1, score=0.3, category_name="Left"),
                     category.Category(index=0, score=0.97, category_name="Right")]],
        hand_landmarks=[[landmark.NormalizedLandmark(x=x, y=y, z=z) for x, y, z in lms]],
        hand_world_landmarks=[[landmark.Landmark(x=0.01 * k, y=0.0, z=0.0)
                               for k in range(21)]])
    (d,) = detections_from_result(result)
    assert np.allclose(d.landmarks, lms) and d.handedness == "Right" and d.score == 0.97
    assert d.world_landmarks.shape == (21, 3) and d.world_landmarks[20, 0] == 0.2
    empty = mp.tasks.vision.HandLandmarkerResult(handedness=[], hand_landmarks=[],
                                                 hand_world_landmarks=[])
    assert detections_from_result(empty) == []


def test_a_missing_model_file_says_where_to_get_it(tmp_path):
    pytest.importorskip("mediapipe", reason="mediapipe is not installed")
    from reactask.perception import MODEL_URL, MediaPipeHandDetector, MediaPipeHandTracker
    from reactask.perception.mediapipe_hands import ModelMissing

    missing = tmp_path / "hand_landmarker.task"
    with pytest.raises(ModelMissing) as err:
        MediaPipeHandDetector(missing)
    assert isinstance(err.value, FileNotFoundError)
    assert str(missing) in str(err.value) and MODEL_URL in str(err.value)
    with pytest.raises(FileNotFoundError, match="hand_landmarker.task"):
        MediaPipeHandTracker(missing, INTR, EXTR, plane=TABLE)
    bad = tmp_path / "not_a_model.task"
    bad.write_bytes(b"not a model")
    with pytest.raises(RuntimeError, match="hand landmarker"):
        MediaPipeHandDetector(bad)


def test_mediapipe_runs_on_a_synthetic_image_when_a_model_file_is_present():
    from reactask.perception import find_hand_model

    model = find_hand_model()
    if model is None:
        pytest.skip("no hand_landmarker.task model file (set REACTASK_HAND_MODEL); "
                    "MediaPipe itself not exercised")
    pytest.importorskip("mediapipe", reason="mediapipe is not installed")
    from reactask.perception import MediaPipeHandDetector, MediaPipeHandTracker

    rng = np.random.default_rng(0)
    img = rng.integers(0, 255, (H, W, 3), dtype=np.uint8)
    img[150:330, 250:390] = (224, 172, 140)  # a skin-coloured blob: it may or may not be a hand
    with MediaPipeHandDetector(model, num_hands=2) as det:
        for k in range(3):
            out = det(img, k / 30)
            assert isinstance(out, list)
            assert all(d.landmarks.shape == (21, 3) and 0.0 <= d.score <= 1.0 for d in out)
    with MediaPipeHandTracker(model, INTR, EXTR, plane=TABLE) as tracker:
        pose = tracker.update(Frame(img, time=0.0))
        assert pose is None or pose.position.shape == (3,)


def test_frames_from_a_video_file(tmp_path):
    cv2 = pytest.importorskip("cv2", reason="opencv is not installed")
    from reactask.perception import iter_frames, track_video

    path = tmp_path / "clip.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, (W, H))
    if not writer.isOpened():
        pytest.skip("this OpenCV build cannot write MJPG video")
    for k in range(6):
        bgr = np.zeros((H, W, 3), np.uint8)
        bgr[..., 0] = 200  # blue in BGR
        writer.write(bgr)
    writer.release()
    frames = list(iter_frames(path))
    assert len(frames) == 6
    assert frames[0].rgb.shape == (H, W, 3) and frames[0].rgb[..., 2].mean() > 150  # now RGB
    times = [f.time for f in frames]
    assert all(b > a for a, b in zip(times, times[1:]))
    assert math.isclose(times[-1] - times[0], 5 / 30, abs_tol=2e-3)
    det = Scripted()
    det.next = [detect(hand_at([0.4, 0.1, 0.0]))]
    poses = list(track_video(path, LandmarkHandTracker(det, INTR, EXTR, plane=TABLE),
                             max_frames=4))
    assert len(poses) == 4 and np.linalg.norm(poses[-1].position - [0.4, 0.1, 0.0]) < 1e-3
    with pytest.raises(OSError):
        list(iter_frames(tmp_path / "nothing.avi"))
