"""A MuJoCo scene from a task spec: table, fixtures, arms, objects, people's hands.

:func:`build_scene` writes one MJCF document and compiles it; :class:`SceneModel` holds the
compiled ``mujoco.MjModel`` with index maps by spec name. What is in it:

* **world**: a ground plane (the floor, :data:`FLOOR_Z` = 0.75 m below the table top), two lights,
  cameras ``overview`` (from behind the robots, raised), ``front`` (from the people's side)
  and ``top`` (straight down);
* **table**: a static box from ``workspace.table`` (``center``, full ``size``), with legs;
* **fixtures** (``workspace.fixtures``): static geoms of their ``position``/``size``/``color``.
  A fixture that a subtask target lies inside (the packing box) is an *open box* (four 5 mm walls on
  the table, no lid, no floor) so that things can be put in it; one that floats above the table
  (the assembly frame) stands on two posts; any other is a solid box;
* **robots**: one arm per robot (:func:`.arm.arm_mjcf`, prefix ``"<robot>/"``) at its ``base``,
  yawed to face +y (:func:`.arm.base_yaw_facing`), so it reaches forward into the work area;
* **objects**: one free body each, ``obj/<name>`` (free joint ``obj/<name>/free``, geom
  ``obj/<name>/geom``): a box of the object's ``size`` and colour, mass ``700 kg/m^3 x volume``
  clipped to [0.05, 0.3] kg. ``shape: cable`` objects are plain rigid boxes for now (no flex).
  Objects with ``present: False`` are parked on the floor in a hidden area
  (:data:`PARK_ORIGIN`, x = 2 m + 0.15 m per object, y = 2 m) until someone places them;
* **humans**: a mocap body ``<human>/hand`` each (a 4 cm sphere), at the human's ``start`` (or
  :data:`HAND_DEFAULT`); it collides with objects and robots (not with the table or other
  hands); and mocap capsules ``<human>/torso``, ``/upper_arm``, ``/forearm`` that draw the
  person's body (:data:`BODY_PARTS`, posed by the world from
  :func:`reactask.worlds.bodies.person_body`; they collide with nothing);
* **grasp assist**: a ``weld`` equality ``grasp/<robot>/<object>`` between every robot's
  ``<robot>/gripper`` body and every object body, inactive by default;
  :meth:`SceneModel.attach`/:meth:`SceneModel.detach` switch one on at the current relative pose;
* **keyframe** ``ready``: arms at their ready pose (TCP at ``home``, pointing down), fingers
  open, objects at their spec poses (or parked), hands at their start. :meth:`SceneModel.reset`.

Options: timestep 2 ms, ``implicitfast``, elliptic friction cones with ``impratio`` 10 (sticky
friction for grasps), Newton solver with its default iteration budget (capping it at 50/20
iterations made squeezed grasps with ``impratio`` 10 blow up). Collision bits: static 1,
objects 2, robots 4, hands 8.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Mapping, Sequence

import mujoco
import numpy as np

from ...core.support import table_box
from ...core.task import ObjectSpec, TaskSpec
from ...specs.colors import COLORS
from . import arm as A
from ..bodies import (FOREARM, R_FORE, R_TORSO, R_UPPER, UPPER_ARM, Body, TableTop,
                      person_body)
from .ik import down_quat, solve_pose

FLOOR_Z = -0.75
PARK_ORIGIN = (2.0, 2.0)  # x, y of the first parked object (on the floor)
PARK_STEP = 0.15
HAND_DEFAULT = (0.0, 0.8, 0.25)
HAND_RADIUS = 0.02
DENSITY = 700.0  # kg/m^3 (wood)
MASS_RANGE = (0.05, 0.3)
WALL = 0.005  # m, open-box wall thickness
OBJECT_FRICTION = 0.4  # sliding friction of objects and the table



def color_rgba(name: str) -> tuple[float, float, float, float]:
    """RGBA of a colour name from a spec (unknown names are gray)."""
    return COLORS.get(str(name).lower(), COLORS["gray"])


def object_mass(size: Sequence[float]) -> float:
    vol = float(size[0]) * float(size[1]) * float(size[2])
    return float(min(max(DENSITY * vol, MASS_RANGE[0]), MASS_RANGE[1]))


def weld_name(robot: str, obj: str) -> str:
    """Name of the (inactive) grasp-assist weld between a robot's gripper and an object."""
    return f"grasp/{robot}/{obj}"


# -- index maps ------------------------------------------------------------------------------


@dataclass(frozen=True)
class RobotIndex:
    name: str
    prefix: str
    base: tuple[float, float, float]
    yaw: float
    joint_names: tuple[str, ...]  # the six arm joints, full (prefixed) names
    joint_ids: np.ndarray
    qpos_adr: np.ndarray  # (6,) addresses in qpos of the arm joints
    dof_adr: np.ndarray  # (6,) addresses in qvel
    actuator_ids: np.ndarray  # (6,) joint position servos
    tcp_site_id: int
    flange_site_id: int
    gripper_body_id: int
    finger_joint_ids: np.ndarray  # (2,) left, right
    finger_qpos_adr: np.ndarray
    finger_actuator_ids: np.ndarray  # (2,)
    body_ids: np.ndarray  # every body of the arm (base to fingertips)
    ready_q: np.ndarray  # (6,) TCP at home, pointing down


@dataclass(frozen=True)
class ObjectIndex:
    name: str
    body_id: int
    geom_id: int
    joint_id: int
    qpos_adr: int  # first of the 7 free-joint coordinates (x y z qw qx qy qz)
    dof_adr: int  # first of the 6 free-joint velocities
    present: bool
    position: tuple[float, float, float]  # initial position (spec, or parking spot)
    orientation: tuple[float, float, float, float]
    mass: float


@dataclass(frozen=True)
class HumanIndex:
    name: str
    body_id: int
    mocap_id: int
    start: tuple[float, float, float]
    parts: Mapping[str, int] = None  # type: ignore[assignment]  # body part -> mocap id


@dataclass
class SceneModel:
    model: mujoco.MjModel
    spec: TaskSpec
    xml: str
    robots: dict[str, RobotIndex]
    objects: dict[str, ObjectIndex]
    humans: dict[str, HumanIndex]
    welds: dict[tuple[str, str], int]  # (robot, object) -> equality id
    ready_key: int
    camera: str = "overview"

    # -- state helpers -------------------------------------------------------------------

    def make_data(self) -> mujoco.MjData:
        """A new ``MjData`` in the ready keyframe."""
        data = mujoco.MjData(self.model)
        self.reset(data)
        return data

    def reset(self, data: mujoco.MjData) -> None:
        """The ready keyframe (arms ready, grippers open, objects at their start) + forward."""
        mujoco.mj_resetDataKeyframe(self.model, data, self.ready_key)
        data.eq_active[:] = 0
        mujoco.mj_forward(self.model, data)

    def set_robot_ready(self, data: mujoco.MjData, robot: str) -> None:
        r = self.robots[robot]
        data.qpos[r.qpos_adr] = r.ready_q
        data.qvel[r.dof_adr] = 0.0
        data.ctrl[r.actuator_ids] = r.ready_q
        data.qpos[r.finger_qpos_adr] = 0.0
        data.ctrl[r.finger_actuator_ids] = A.finger_ctrl(A.STROKE)

    def set_ready(self, data: mujoco.MjData) -> None:
        """All arms at their ready configuration (servo targets too), then forward kinematics."""
        for name in self.robots:
            self.set_robot_ready(data, name)
        mujoco.mj_forward(self.model, data)

    def set_gripper(self, data: mujoco.MjData, robot: str, opening: float) -> None:
        """Command the gap between a robot's finger pads (m, 0 = closed, 0.085 = open)."""
        data.ctrl[self.robots[robot].finger_actuator_ids] = A.finger_ctrl(opening)

    def finger_gap(self, data: mujoco.MjData, robot: str) -> float:
        """Measured gap between the pads (m)."""
        return float(A.STROKE - data.qpos[self.robots[robot].finger_qpos_adr].sum())

    def tcp_pose(self, data: mujoco.MjData, robot: str) -> tuple[np.ndarray, np.ndarray]:
        sid = self.robots[robot].tcp_site_id
        return data.site_xpos[sid].copy(), data.site_xmat[sid].reshape(3, 3).copy()

    def object_pose(self, data: mujoco.MjData, name: str) -> tuple[np.ndarray, np.ndarray]:
        """Position and (w, x, y, z) quaternion of an object, from qpos."""
        a = self.objects[name].qpos_adr
        return data.qpos[a:a + 3].copy(), data.qpos[a + 3:a + 7].copy()

    def place_object(self, data: mujoco.MjData, name: str, position: Sequence[float],
                     orientation: Sequence[float] = (1.0, 0.0, 0.0, 0.0)) -> None:
        """Teleport an object (e.g. one a person adds) and zero its velocity; call mj_forward."""
        o = self.objects[name]
        data.qpos[o.qpos_adr:o.qpos_adr + 3] = position
        data.qpos[o.qpos_adr + 3:o.qpos_adr + 7] = orientation
        data.qvel[o.dof_adr:o.dof_adr + 6] = 0.0

    def set_hand(self, data: mujoco.MjData, human: str, position: Sequence[float]) -> None:
        data.mocap_pos[self.humans[human].mocap_id] = position

    def set_body(self, data: mujoco.MjData, human: str, body: Body) -> None:
        """Pose the drawn torso, upper arm and forearm of ``human`` on ``body``'s capsules."""
        for mocap, pos, quat in _part_poses(body, self.humans[human].parts):
            data.mocap_pos[mocap] = pos
            data.mocap_quat[mocap] = quat

    # -- grasp assist ------------------------------------------------------------------

    def attach(self, data: mujoco.MjData, robot: str, obj: str) -> int:
        """Switch on the weld ``grasp/<robot>/<obj>`` at the bodies' current relative pose.

        Weld ``eq_data`` layout: [0:3] anchor in body2 (0 = the object's origin), [3:6] that
        anchor in body1's frame, [6:10] body2's orientation relative to body1, [10] torquescale.
        Needs up-to-date ``xpos``/``xquat`` (mj_forward or a step). The relative pose is written
        into ``model.eq_data``, which every ``MjData`` of the model shares. Returns the id.
        """
        eq = self.welds[(robot, obj)]
        b1 = self.robots[robot].gripper_body_id
        b2 = self.objects[obj].body_id
        p1, q1 = data.xpos[b1], data.xquat[b1]
        p2, q2 = data.xpos[b2], data.xquat[b2]
        R1 = data.xmat[b1].reshape(3, 3)
        rel = np.empty(4)
        q1inv = np.empty(4)
        mujoco.mju_negQuat(q1inv, q1)
        mujoco.mju_mulQuat(rel, q1inv, q2)
        ed = self.model.eq_data[eq]
        ed[0:3] = 0.0
        ed[3:6] = R1.T @ (p2 - p1)
        ed[6:10] = rel
        data.eq_active[eq] = 1
        return eq

    def detach(self, data: mujoco.MjData, robot: str, obj: str | None = None) -> None:
        """Switch off a robot's grasp weld(s) (all of the robot's if ``obj`` is None)."""
        for (r, o), eq in self.welds.items():
            if r == robot and (obj is None or o == obj):
                data.eq_active[eq] = 0


# -- building ---------------------------------------------------------------------------------


def _f(*v: float) -> str:
    return " ".join(f"{float(x):.9g}" for x in v)


def _lookat_xyaxes(pos: Sequence[float], target: Sequence[float]) -> str:
    f = np.asarray(target, float) - np.asarray(pos, float)
    f /= np.linalg.norm(f)
    x = np.cross(f, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(x, f)
    return _f(*x, *y)


def _table(spec: TaskSpec) -> tuple[np.ndarray, np.ndarray]:
    # the same table as the core's (its default was 1.2 m wide here, 1.0 m there)
    center, size = table_box(spec.workspace)
    return np.asarray(center, float), np.asarray(size, float)


def _targets(spec: TaskSpec) -> list[np.ndarray]:
    return [np.asarray(s.target, float) for r in spec.robots for s in r.subtasks
            if s.relative_to is None]


def _fixture_xml(name: str, fx: Mapping, targets: list[np.ndarray]) -> str:
    pos = np.asarray(fx.get("position", (0, 0, 0)), float)
    size = np.asarray(fx.get("size", (0.1, 0.1, 0.1)), float)
    half = size / 2
    rgba = _f(*color_rgba(fx.get("color", "gray")))
    col = f'contype="{A.COL_STATIC}" conaffinity="{A.COL_OBJECT | A.COL_ROBOT}"'
    geoms: list[str] = []
    inside = any(np.all(np.abs(t - pos) < half) for t in targets)
    if inside:  # an open box: four walls, no lid (no floor: it stands on the table)
        hx, hy, hz = half
        for i, (px, py, sx, sy) in enumerate((
                (-hx + WALL / 2, 0, WALL / 2, hy), (hx - WALL / 2, 0, WALL / 2, hy),
                (0, -hy + WALL / 2, hx, WALL / 2), (0, hy - WALL / 2, hx, WALL / 2))):
            geoms.append(f'<geom name="fixture/{name}/wall{i}" type="box" '
                         f'pos="{_f(pos[0] + px, pos[1] + py, pos[2])}" size="{_f(sx, sy, hz)}" '
                         f'rgba="{rgba}" {col}/>')
    else:
        geoms.append(f'<geom name="fixture/{name}" type="box" pos="{_f(*pos)}" '
                     f'size="{_f(*half)}" rgba="{rgba}" {col}/>')
        bottom = pos[2] - half[2]
        if bottom > 0.005:  # floating above the table: two posts under its long ends
            along_x = half[0] >= half[1]
            r = 0.5 * min(half[1] if along_x else half[0], 0.02) + 0.005
            for i, s in enumerate((-1, 1)):
                off = (s * (half[0] - r), 0.0) if along_x else (0.0, s * (half[1] - r))
                x, y = pos[0] + off[0], pos[1] + off[1]
                geoms.append(f'<geom name="fixture/{name}/post{i}" type="cylinder" '
                             f'fromto="{_f(x, y, 0, x, y, bottom)}" '
                             f'size="{r:.6g}" rgba="{rgba}" {col}/>')
    return "\n    ".join(geoms)


def _object_xml(o: ObjectSpec, pos: Sequence[float], quat: Sequence[float]) -> str:
    half = [s / 2 for s in o.size]
    mass = object_mass(o.size)
    col = (f'contype="{A.COL_OBJECT}" '
           f'conaffinity="{A.COL_STATIC | A.COL_OBJECT | A.COL_ROBOT | A.COL_HUMAN}"')
    rgba = _f(*color_rgba(o.color))
    # mu = 0.4 on objects and table: a block pushed near its top slides instead of tipping
    # (it tips when mu > half its length / push height); grasps hold by the pads' mu = 1.5
    # (MuJoCo takes the larger of two geoms' friction).
    common = f'rgba="{rgba}" friction="{OBJECT_FRICTION} 0.005 0.0001" condim="4" {col}'
    if o.shape == "arch":
        # A block with a tunnel along x, open at the bottom: it straddles a bar lying on the
        # table, slides along it, and is lifted with it (the bar's top meets the roof).
        hx, hy, hz = half
        t = min(0.006, hy / 3, hz / 3)
        geoms = (
            f'      <geom name="obj/{o.name}/geom" type="box" size="{_f(hx, hy, t)}" '
            f'pos="{_f(0, 0, hz - t)}" mass="{mass / 2:.6g}" {common}/>\n'
            f'      <geom name="obj/{o.name}/wall1" type="box" size="{_f(hx, t, hz - t)}" '
            f'pos="{_f(0, hy - t, -t)}" mass="{mass / 4:.6g}" {common}/>\n'
            f'      <geom name="obj/{o.name}/wall2" type="box" size="{_f(hx, t, hz - t)}" '
            f'pos="{_f(0, -(hy - t), -t)}" mass="{mass / 4:.6g}" {common}/>\n')
    else:
        geoms = (f'      <geom name="obj/{o.name}/geom" type="box" size="{_f(*half)}" '
                 f'mass="{mass:.6g}" {common}/>\n')
    return (f'<body name="obj/{o.name}" pos="{_f(*pos)}" quat="{_f(*quat)}">\n'
            f'      <freejoint name="obj/{o.name}/free"/>\n'
            + geoms +
            '    </body>')


# The person's body parts drawn beside the mocap hand (reactask.worlds.bodies.person_body), each a
# mocap capsule of the part's length whose pose the world sets every tick: they are for the eye
# (videos, Foxglove) and collide with nothing; the evaluation measures the same capsules.
BODY_PARTS = {"torso": (R_TORSO, 0.20), "upper_arm": (R_UPPER, UPPER_ARM / 2),
              "forearm": (R_FORE, FOREARM / 2)}


def _part_poses(body: Body, parts: Mapping[str, int]):
    """(mocap id, centre, quaternion whose z is the capsule's axis) of each drawn part."""
    for k, part in enumerate(body.parts):
        mocap = parts.get(part)
        if mocap is None:
            continue
        a, b = np.asarray(body.a[k]), np.asarray(body.b[k])
        axis = b - a
        quat = np.array([1.0, 0.0, 0.0, 0.0])
        if float(np.linalg.norm(axis)) > 1e-9:
            mujoco.mju_quatZ2Vec(quat, axis)
        yield mocap, (a + b) / 2, quat


def _human_xml(name: str, start: Sequence[float]) -> str:
    col = f'contype="{A.COL_HUMAN}" conaffinity="{A.COL_OBJECT | A.COL_ROBOT}"'
    skin = "0.92 0.72 0.6 1"
    cloth = "0.35 0.45 0.65 1"
    parts = "".join(
        f'    <body name="{name}/{part}" mocap="true" pos="{_f(*start)}">\n'
        f'      <geom name="{name}/{part}" type="capsule" size="{r:.6g} {half:.6g}" '
        f'rgba="{cloth if part != "forearm" else skin}" contype="0" conaffinity="0" '
        f'group="2"/>\n'
        f'    </body>\n' for part, (r, half) in BODY_PARTS.items())
    return (f'<body name="{name}/hand" mocap="true" pos="{_f(*start)}">\n'
            f'      <geom name="{name}/hand" type="sphere" size="{HAND_RADIUS}" rgba="{skin}" '
            f'{col}/>\n'
            f'    </body>\n' + parts)


def _arm_ready(prefix: str, base: Sequence[float], yaw: float,
               home: Sequence[float]) -> np.ndarray:
    """The arm's ready joints: :data:`.arm.READY_Q` moved (kinematically) until the TCP is at
    ``home``, pointing down, fingers closing along world x. Falls back to READY_Q if unreachable.
    """
    m = mujoco.MjModel.from_xml_string(A.arm_mjcf(prefix, base, yaw))
    names = [prefix + n for n in A.JOINT_NAMES]
    q0 = np.zeros(m.nq)
    adr = [m.jnt_qposadr[m.joint(n).id] for n in names]
    q0[adr] = A.READY_Q
    q = solve_pose(m, names, prefix + "tcp", home, down_quat(0.0), q0)
    d = mujoco.MjData(m)
    d.qpos[:] = q
    mujoco.mj_kinematics(m, d)
    if np.linalg.norm(d.site_xpos[m.site(prefix + "tcp").id] - np.asarray(home)) > 1e-3:
        return np.array(A.READY_Q)
    return q[adr].copy()


def scene_mjcf(spec: TaskSpec) -> tuple[str, dict]:
    """The scene's MJCF document and what :func:`build_scene` needs to index it."""
    center, tsize = _table(spec)
    th = tsize / 2
    top = center[2] + th[2]
    leg_h = top - 2 * th[2] - FLOOR_Z
    legs = []
    for i, (sx, sy) in enumerate(((-1, -1), (1, -1), (-1, 1), (1, 1))):
        x, y = center[0] + sx * (th[0] - 0.05), center[1] + sy * (th[1] - 0.05)
        legs.append(f'<geom name="table/leg{i}" type="box" pos="{_f(x, y, FLOOR_Z + leg_h / 2)}" '
                    f'size="{_f(0.025, 0.025, leg_h / 2)}" rgba="0.35 0.3 0.25 1" contype="0" '
                    f'conaffinity="0"/>')
    targets = _targets(spec)
    fixtures = [_fixture_xml(n, fx, targets)
                for n, fx in dict(spec.workspace.get("fixtures") or {}).items()]
    objects, parked = [], {}
    k = 0
    for o in spec.objects:
        if o.present:
            pos, quat = o.position, o.orientation
        else:
            pos = (PARK_ORIGIN[0] + PARK_STEP * k, PARK_ORIGIN[1], FLOOR_Z + o.size[2] / 2)
            quat = (1.0, 0.0, 0.0, 0.0)
            k += 1
        parked[o.name] = (tuple(float(v) for v in pos), tuple(float(v) for v in quat))
        objects.append(_object_xml(o, pos, quat))
    humans = [_human_xml(h.name, h.start if h.start is not None else HAND_DEFAULT)
              for h in spec.humans]
    welds = [f'<weld name="{weld_name(r.name, o.name)}" body1="{r.name}/gripper" '
             f'body2="obj/{o.name}" active="false" relpose="0 0 0 1 0 0 0" '
             f'solref="0.01 1"/>' for r in spec.robots for o in spec.objects]
    cam_target = (center[0], center[1] + 0.02, 0.0)
    cam_pos = (center[0] + 0.45, center[1] - 1.45, 1.05)  # behind the robots, raised
    front_pos = (center[0] - 0.9, center[1] + 1.3, 0.8)  # the people's side
    top_cam = (center[0], center[1], 1.6)
    doc = f"""<mujoco model="reactask-{spec.name}">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast" cone="elliptic" impratio="10"
          solver="Newton"/>
  <visual>
    <global offwidth="1280" offheight="960"/>
    <quality shadowsize="4096"/>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.3 0.3 0.3" specular="0.05 0.05 0.05"/>
  </visual>
  <asset>
    <texture name="floor" type="2d" builtin="checker" width="256" height="256"
             rgb1="0.42 0.44 0.46" rgb2="0.36 0.38 0.40"/>
    <material name="floor" texture="floor" texrepeat="8 8" reflectance="0.05"/>
    <material name="table" rgba="0.78 0.70 0.58 1" specular="0.1"/>
  </asset>
  <worldbody>
    <light name="key" type="directional" pos="0.6 -0.4 2.5" dir="-0.25 0.2 -1" castshadow="true"
           diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>
    <light name="fill" type="directional" pos="-0.8 1.2 2.0" dir="0.3 -0.4 -1" castshadow="false"
           diffuse="0.2 0.2 0.2" specular="0 0 0"/>
    <camera name="overview" pos="{_f(*cam_pos)}" xyaxes="{_lookat_xyaxes(cam_pos, cam_target)}"
            fovy="50"/>
    <camera name="front" pos="{_f(*front_pos)}" xyaxes="{_lookat_xyaxes(front_pos, cam_target)}"
            fovy="50"/>
    <camera name="top" pos="{_f(*top_cam)}" xyaxes="1 0 0 0 1 0" fovy="45"/>
    <geom name="floor" type="plane" pos="0 0 {FLOOR_Z}" size="5 5 0.05" material="floor"
          contype="{A.COL_STATIC}" conaffinity="{A.COL_OBJECT | A.COL_ROBOT}"/>
    <geom name="table" type="box" pos="{_f(*center)}" size="{_f(*th)}" material="table"
          friction="{OBJECT_FRICTION} 0.005 0.0001" contype="{A.COL_STATIC}"
          conaffinity="{A.COL_OBJECT | A.COL_ROBOT}"/>
    {chr(10).join('    ' + g for g in legs).strip()}
    {chr(10).join('    ' + g for g in fixtures).strip()}
    {chr(10).join('    ' + g for g in objects).strip()}
    {chr(10).join('    ' + g for g in humans).strip()}
  </worldbody>
  <equality>
    {chr(10).join('    ' + w for w in welds).strip()}
  </equality>
  <actuator/>
  <contact/>
  <sensor/>
</mujoco>
"""
    root = ET.fromstring(doc)
    sections = {tag: root.find(tag) for tag in ("worldbody", "actuator", "contact", "sensor")}
    arms = {}
    for r in spec.robots:
        # No base given: mount the arm 18 cm behind its home, so that each robot of a user's
        # spec gets its own place (and its home is comfortably in reach).
        default = (r.home[0], r.home[1] - 0.18, 0.0)
        base = tuple(float(v) for v in (r.base if r.base is not None else default))
        yaw = A.base_yaw_facing((0.0, 1.0))
        prefix = f"{r.name}/"
        arm_root = ET.fromstring(A.arm_mjcf(prefix, base, yaw))
        for tag, dst in sections.items():
            src = arm_root.find(tag)
            if src is not None:
                dst.extend(list(src))
        arms[r.name] = (prefix, base, yaw, _arm_ready(prefix, base, yaw, r.home))
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode"), {"arms": arms, "initial": parked}


def build_scene(spec: TaskSpec) -> SceneModel:
    """Compile the scene of a task spec (see the module docstring)."""
    xml, info = scene_mjcf(spec)
    mspec = mujoco.MjSpec.from_string(xml)
    model = mspec.compile()

    def jid(name: str) -> int:
        return model.joint(name).id

    def aid(name: str) -> int:
        return model.actuator(name).id

    robots: dict[str, RobotIndex] = {}
    for r in spec.robots:
        prefix, base, yaw, ready = info["arms"][r.name]
        names = tuple(prefix + n for n in A.JOINT_NAMES)
        fnames = tuple(prefix + n for n in A.FINGER_JOINTS)
        base_id = model.body(prefix + "base").id
        bodies = [b for b in range(model.nbody)
                  if b == base_id or _is_descendant(model, b, base_id)]
        robots[r.name] = RobotIndex(
            name=r.name, prefix=prefix, base=base, yaw=yaw, joint_names=names,
            joint_ids=np.array([jid(n) for n in names]),
            qpos_adr=np.array([model.jnt_qposadr[jid(n)] for n in names]),
            dof_adr=np.array([model.jnt_dofadr[jid(n)] for n in names]),
            actuator_ids=np.array([aid(n) for n in names]),
            tcp_site_id=model.site(prefix + "tcp").id,
            flange_site_id=model.site(prefix + "flange").id,
            gripper_body_id=model.body(prefix + "gripper").id,
            finger_joint_ids=np.array([jid(n) for n in fnames]),
            finger_qpos_adr=np.array([model.jnt_qposadr[jid(n)] for n in fnames]),
            finger_actuator_ids=np.array([aid(n) for n in fnames]),
            body_ids=np.array(bodies), ready_q=np.asarray(ready, float))
    objects: dict[str, ObjectIndex] = {}
    for o in spec.objects:
        j = jid(f"obj/{o.name}/free")
        pos, quat = info["initial"][o.name]
        objects[o.name] = ObjectIndex(
            name=o.name, body_id=model.body(f"obj/{o.name}").id,
            geom_id=model.geom(f"obj/{o.name}/geom").id, joint_id=j,
            qpos_adr=int(model.jnt_qposadr[j]), dof_adr=int(model.jnt_dofadr[j]),
            present=o.present, position=pos, orientation=quat, mass=object_mass(o.size))
    humans: dict[str, HumanIndex] = {}
    for h in spec.humans:
        b = model.body(f"{h.name}/hand").id
        start = tuple(float(v) for v in (h.start if h.start is not None else HAND_DEFAULT))
        parts = {p: int(model.body_mocapid[model.body(f"{h.name}/{p}").id])
                 for p in BODY_PARTS}
        humans[h.name] = HumanIndex(name=h.name, body_id=b, mocap_id=int(model.body_mocapid[b]),
                                    start=start, parts=parts)
    welds = {(r.name, o.name): model.equality(weld_name(r.name, o.name)).id
             for r in spec.robots for o in spec.objects}

    # The ready keyframe: compile once more with it (keeps the model self-contained).
    qpos = model.qpos0.copy()
    ctrl = np.zeros(model.nu)
    for ri in robots.values():
        qpos[ri.qpos_adr] = ri.ready_q
        ctrl[ri.actuator_ids] = ri.ready_q
        qpos[ri.finger_qpos_adr] = 0.0
        ctrl[ri.finger_actuator_ids] = A.finger_ctrl(A.STROKE)
    mpos = np.zeros((model.nmocap, 3))
    mquat = np.tile([1.0, 0.0, 0.0, 0.0], (model.nmocap, 1))
    table = TableTop.of(spec.workspace)
    for hi in humans.values():
        mpos[hi.mocap_id] = hi.start
        for part, pos, quat in _part_poses(person_body(hi.start, hi.start, table), hi.parts):
            mpos[part] = pos
            mquat[part] = quat
    mspec.add_key(name="ready", qpos=qpos.tolist(), ctrl=ctrl.tolist(),
                  mpos=mpos.ravel().tolist(), mquat=mquat.ravel().tolist())
    model = mspec.compile()
    key = model.key("ready").id
    return SceneModel(model=model, spec=spec, xml=xml, robots=robots, objects=objects,
                      humans=humans, welds=welds, ready_key=key)


def _is_descendant(model: mujoco.MjModel, body: int, ancestor: int) -> bool:
    while body > 0:
        body = int(model.body_parentid[body])
        if body == ancestor:
            return True
    return False
