"""A UR5e-class 6-DoF arm with a parallel gripper, in our own MJCF (no downloaded assets).

Kinematics
    The bodies follow the published UR5e *standard* Denavit-Hartenberg parameters
    (``d1=0.1625, a2=-0.425, a3=-0.3922, d4=0.1333, d5=0.0997, d6=0.0996``;
    ``alpha = (pi/2, 0, 0, pi/2, -pi/2, 0)``). Body ``link{i}`` carries DH frame ``i-1``; its hinge
    joint turns about its local z axis (so ``theta_i`` is the joint angle, no offsets), and the next
    body sits at ``pos=(a_i, 0, d_i)``, ``quat=Rx(alpha_i)`` -- exactly
    ``T_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``. :func:`dh_forward` is the same chain in
    numpy; the tests check that the compiled model's flange matches it. The collision capsules and
    cylinders are placed where a real UR5e has its links (shoulder offset 0.138 m, elbow -0.131 m,
    which the DH table lumps into ``d4``), so they do not change the kinematics.

Gripper
    A flange-mounted parallel gripper (Robotiq 2F-85-like): a housing, two fingers on slide joints
    along the gripper's x axis (``finger_left``/``finger_right``, 0 = open, 0.0425 m = closed, i.e.
    an 0.085 m stroke), box finger pads with high friction (mu = 1.5, condim 4 for torsional
    friction) and a ``tcp`` site at the centre of the pads. TCP frame: z = approach direction (out
    of the flange), x = the direction the fingers close along. ``flange`` site: the DH tool frame.
    Measured (tests): a 4 cm cube of 0.05, 0.3 or 0.5 kg squeezed with ~20 N per pad lifts 10 cm
    by friction alone with < 1 mm slip. Limit seen: with a payload of about 1 kg at the gripper
    (held by friction *or* by the grasp weld) the ``implicitfast`` integrator the scene uses
    develops a period-2 rotational chatter of the object and diverges; Euler and implicit do not.

Actuation
    Every joint has a ``position`` actuator (``kp``, ``kv``; force limited to UR5e torques
    150/150/150/28/28/28 N m); the fingers have one position actuator each (kp 1000 N/m, kv 100,
    no force clamp: the squeeze is kp times the remaining closing travel, at most 42.5 N, e.g.
    22.5 N per finger on a 4 cm cube). A clamped servo with a large kv is unstable under
    ``implicitfast`` (the clamp drops the implicit damping: the fingers chatter at the clamp), so
    the grip force is bounded by the gain instead. Joints have armature (reflected rotor
    inertia) so that the servo loops stay well damped at a 2 ms step.

Gravity compensation
    Every arm and gripper body has ``gravcomp="1"`` and the joints ``actuatorgravcomp="true"``:
    MuJoCo cancels the links' own weight and books that torque as actuator force (so it counts
    against the torque limits, as on a real arm). A grasped object's weight is *not* compensated
    (it shows up as a small servo error, < 1 mrad).

Naming
    :func:`arm_mjcf` writes a standalone MJCF document whose every name starts with ``prefix``
    (``"A1/"`` -> ``A1/base``, ``A1/shoulder_pan``, ``A1/tcp``, ``A1/gripper``, ...). The scene
    (:mod:`.scene`) merges its ``worldbody``/``actuator``/``contact``/``sensor`` sections into one
    document with ``xml.etree`` (no ``MjSpec.attach``: with names already prefixed it would need an
    empty prefix, which MuJoCo warns about). Two arms with different prefixes coexist.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

# --- the UR5e DH table ------------------------------------------------------------------------
D1, A2, A3, D4, D5, D6 = 0.1625, -0.425, -0.3922, 0.1333, 0.0997, 0.0996
DH_A = (0.0, A2, A3, 0.0, 0.0, 0.0)
DH_D = (D1, 0.0, 0.0, D4, D5, D6)
DH_ALPHA = (math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0)

JOINT_NAMES = ("shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3")
FINGER_JOINTS = ("finger_left", "finger_right")
JOINT_LIMITS = tuple((-math.pi, math.pi) if n == "elbow" else (-2 * math.pi, 2 * math.pi)
                     for n in JOINT_NAMES)
TORQUE_LIMITS = (150.0, 150.0, 150.0, 28.0, 28.0, 28.0)  # N m (UR5e data sheet)
# Servo gains. Effective inertias (link + armature) about 2.5-3.5 kg m^2 for the first three
# joints and 0.1-0.2 kg m^2 for the wrist: natural frequencies ~35-40 rad/s and ~70-90 rad/s,
# damping ratio ~1 in a typical pose (see the module docstring for why these numbers).
KP = (4000.0, 4000.0, 3000.0, 800.0, 800.0, 800.0)  # N m / rad
KV = (220.0, 220.0, 150.0, 20.0, 20.0, 16.0)  # N m s / rad
ARMATURE = (0.3, 0.3, 0.2, 0.1, 0.1, 0.1)  # kg m^2
JOINT_DAMPING = (1.0, 1.0, 1.0, 0.5, 0.5, 0.5)  # N m s / rad
LINK_MASS = (3.761, 8.058, 2.846, 1.37, 1.3, 0.365)  # kg, UR5e URDF

# --- gripper ----------------------------------------------------------------------------------
FINGER_TRAVEL = 0.0425  # m per finger: the gap goes from 0.085 (open) to 0 (closed)
STROKE = 2 * FINGER_TRAVEL
FINGER_KP = 1000.0  # N / m
FINGER_KV = 100.0  # N s / m: overdamped; an open finger starts closing at about 0.4 m/s
FINGER_ARMATURE = 0.05  # kg (reflected drive inertia)
HOUSING_LEN = 0.08  # flange to the finger roots (m)
PAD_HALF = (0.004, 0.011, 0.008)  # finger pad box half sizes (m): thickness, width, height
PAD_DEPTH = 0.05  # finger root to the pad centre, along the approach axis (m)
TCP_OFFSET = HOUSING_LEN + PAD_DEPTH  # flange to TCP along the approach axis: 0.13 m
GRIPPER_MASS = 0.8
FINGER_MASS = 0.06

# A ready pose: elbow up, the TCP pointing straight down 0.31 m in front of the base and 0.28 m
# above it (0.13 m to the side: the wrist offset d4), the fingers closing across the reach
# direction (wrist_2 = -pi/2). `build_scene` refines it per robot (a few hundred kinematic
# IK iterations, no physics) so that the TCP sits exactly at the robot's `home`.
READY_Q = (0.0, -2.0, 2.1, -1.6708, -1.5708, 0.0)

# Collision bits shared with the scene (contype/conaffinity).
COL_STATIC, COL_OBJECT, COL_ROBOT, COL_HUMAN = 1, 2, 4, 8
ROBOT_CONAFF = COL_STATIC | COL_OBJECT | COL_ROBOT | COL_HUMAN

_LINK_RGBA = "0.78 0.80 0.82 1"
_CAP_RGBA = "0.23 0.36 0.55 1"
_GRIP_RGBA = "0.18 0.18 0.20 1"
_PAD_RGBA = "0.05 0.05 0.05 1"


def _f(*v: float) -> str:
    return " ".join(f"{x:.9g}" for x in v)


def _quat_rx(angle: float) -> tuple[float, float, float, float]:
    return (math.cos(angle / 2), math.sin(angle / 2), 0.0, 0.0)


def yaw_quat(yaw: float) -> tuple[float, float, float, float]:
    """The (w, x, y, z) quaternion of a rotation by ``yaw`` about the world z axis."""
    return (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))


def base_yaw_facing(direction_xy: Sequence[float] = (0.0, 1.0)) -> float:
    """The base yaw that makes the arm face ``direction_xy`` (default +y, into the work area).

    In the DH zero pose the arm stretches along its base's -x axis: "facing" means that this
    axis (shoulder pan = 0) points along ``direction_xy``; the pan joint then swings the arm to
    either side of it. For +y the yaw is -pi/2.
    """
    return math.atan2(direction_xy[1], direction_xy[0]) - math.pi


def dh_forward(q: Sequence[float]) -> np.ndarray:
    """4x4 pose of the flange (DH frame 6) in the base frame, by the standard DH chain."""
    T = np.eye(4)
    for th, d, a, al in zip(q, DH_D, DH_A, DH_ALPHA):
        ct, st, ca, sa = math.cos(th), math.sin(th), math.cos(al), math.sin(al)
        T = T @ np.array([[ct, -st * ca, st * sa, a * ct],
                          [st, ct * ca, -ct * sa, a * st],
                          [0.0, sa, ca, d],
                          [0.0, 0.0, 0.0, 1.0]])
    return T


def finger_ctrl(opening: float) -> float:
    """Per-finger position command for a gap of ``opening`` metres between the pads (0..0.085)."""
    gap = min(max(float(opening), 0.0), STROKE)
    return (STROKE - gap) / 2.0


def _cyl(name: str, p0: Sequence[float], p1: Sequence[float], r: float, mass: float,
         rgba: str, kind: str = "cylinder") -> str:
    return (f'<geom name="{name}" type="{kind}" fromto="{_f(*p0, *p1)}" size="{r:.6g}" '
            f'mass="{mass:.6g}" rgba="{rgba}" contype="{COL_ROBOT}" '
            f'conaffinity="{ROBOT_CONAFF}" group="1"/>')


def _joint(p: str, i: int) -> str:
    lo, hi = JOINT_LIMITS[i]
    return (f'<joint name="{p}{JOINT_NAMES[i]}" type="hinge" axis="0 0 1" range="{_f(lo, hi)}" '
            f'armature="{ARMATURE[i]:.6g}" damping="{JOINT_DAMPING[i]:.6g}" '
            f'actuatorgravcomp="true"/>')


def _gripper(p: str) -> str:
    px, py, pz = PAD_HALF
    pad_cond = ('friction="1.5 0.005 0.0001" condim="4" solref="0.01 1" '
                'solimp="0.95 0.99 0.001" priority="1"')
    fingers = []
    for side, sgn in (("left", -1.0), ("right", 1.0)):
        # Finger origin: the pad's inner face when open, at the finger root height.
        plate_x = sgn * (2 * px + 0.005)
        root = _f(sgn * FINGER_TRAVEL, 0, HOUSING_LEN)
        plate_hz = (PAD_DEPTH + pz) / 2
        fingers.append(f"""
          <body name="{p}finger_{side}" pos="{root}" gravcomp="1">
            <joint name="{p}finger_{side}" type="slide" axis="{_f(-sgn, 0, 0)}"
                   range="0 {FINGER_TRAVEL:.6g}" armature="{FINGER_ARMATURE:.6g}" damping="2"
                   actuatorgravcomp="true"/>
            <geom name="{p}finger_{side}_link" type="box" size="0.005 0.012 {plate_hz:.6g}"
                  pos="{_f(plate_x, 0, plate_hz)}" mass="{FINGER_MASS * 0.7:.6g}"
                  rgba="{_GRIP_RGBA}" contype="{COL_ROBOT}" conaffinity="{ROBOT_CONAFF}"
                  group="1"/>
            <geom name="{p}finger_{side}_pad" type="box" size="{_f(px, py, pz)}"
                  pos="{_f(sgn * px, 0, PAD_DEPTH)}" mass="{FINGER_MASS * 0.3:.6g}"
                  rgba="{_PAD_RGBA}" contype="{COL_ROBOT}" conaffinity="{ROBOT_CONAFF}"
                  group="1" {pad_cond}/>
          </body>""")
    return f"""
        <body name="{p}gripper" pos="0 0 {D6:.6g}" gravcomp="1">
          <geom name="{p}coupling" type="cylinder" fromto="0 0 0 0 0 0.012" size="0.04"
                mass="0.1" rgba="{_GRIP_RGBA}" contype="{COL_ROBOT}"
                conaffinity="{ROBOT_CONAFF}" group="1"/>
          <geom name="{p}housing" type="box" size="0.068 0.028 {(HOUSING_LEN - 0.012) / 2:.6g}"
                pos="0 0 {(HOUSING_LEN + 0.012) / 2:.6g}" mass="{GRIPPER_MASS - 0.1:.6g}"
                rgba="{_GRIP_RGBA}" contype="{COL_ROBOT}" conaffinity="{ROBOT_CONAFF}"
                group="1"/>
          <site name="{p}tcp" pos="0 0 {TCP_OFFSET:.6g}" size="0.006" rgba="1 0.2 0.2 1"
                group="4"/>{"".join(fingers)}
        </body>"""


def arm_mjcf(prefix: str, base: Sequence[float], yaw: float) -> str:
    """A standalone MJCF document of one arm with its gripper, every name prefixed.

    ``base`` is where the base is mounted (world frame), ``yaw`` its rotation about world z
    (:func:`base_yaw_facing` gives the yaw that makes the arm reach along +y). The document
    compiles on its own (an arm standing in an empty world) and holds: ``worldbody`` (the
    ``{prefix}base`` body subtree), ``actuator`` (six joint servos, then the two finger servos),
    ``contact`` (excludes) and ``sensor`` (wrist force/torque at the flange, TCP pose).
    """
    p = prefix
    bx, by, bz = (float(v) for v in base)
    sh, el, wr = 0.138, 0.007, 0.134  # lateral offsets of upper arm, forearm, wrist (real UR5e)
    q_a1 = _f(*_quat_rx(DH_ALPHA[0]))
    q_a4 = _f(*_quat_rx(DH_ALPHA[3]))
    q_a5 = _f(*_quat_rx(DH_ALPHA[4]))
    m = LINK_MASS
    body = f"""
    <body name="{p}base" pos="{_f(bx, by, bz)}" quat="{_f(*yaw_quat(yaw))}">
      {_cyl(p + "base_geom", (0, 0, 0), (0, 0, 0.086), 0.075, 4.0, _LINK_RGBA)}
      <body name="{p}link1" gravcomp="1">
        {_joint(p, 0)}
        {_cyl(p + "link1_column", (0, 0, 0.086), (0, 0, D1), 0.06, m[0] * 0.5, _LINK_RGBA)}
        {_cyl(p + "link1_cap", (0, 0.065, D1), (0, -sh - 0.06, D1), 0.062, m[0] * 0.5, _CAP_RGBA)}
        <body name="{p}link2" pos="0 0 {D1:.6g}" quat="{q_a1}" gravcomp="1">
          {_joint(p, 1)}
          {_cyl(p + "upper_arm", (-0.05, 0, sh), (A2 + 0.05, 0, sh), 0.054, m[1] * 0.85,
                _LINK_RGBA, "capsule")}
          {_cyl(p + "elbow_cap", (A2, 0, sh + 0.05), (A2, 0, el - 0.04), 0.055, m[1] * 0.15,
                _CAP_RGBA)}
          <body name="{p}link3" pos="{A2:.6g} 0 0" gravcomp="1">
            {_joint(p, 2)}
            {_cyl(p + "forearm", (-0.04, 0, el), (A3 + 0.04, 0, el), 0.04, m[2], _LINK_RGBA,
                  "capsule")}
            <body name="{p}link4" pos="{A3:.6g} 0 0" gravcomp="1">
              {_joint(p, 3)}
              {_cyl(p + "wrist1_cap", (0, 0, el - 0.04), (0, 0, wr), 0.045, m[3], _CAP_RGBA)}
              <body name="{p}link5" pos="0 0 {D4:.6g}" quat="{q_a4}" gravcomp="1">
                {_joint(p, 4)}
                {_cyl(p + "wrist2_cap", (0, 0, -0.045), (0, 0, D5), 0.045, m[4], _CAP_RGBA)}
                <body name="{p}link6" pos="0 0 {D5:.6g}" quat="{q_a5}" gravcomp="1">
                  {_joint(p, 5)}
                  {_cyl(p + "wrist3_cap", (0, 0, 0.045), (0, 0, D6 - 0.002), 0.04, m[5],
                        _LINK_RGBA)}
                  <site name="{p}flange" pos="0 0 {D6:.6g}" size="0.005" group="4"/>
                  {_gripper(p)}
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>"""
    actuators = []
    for i, n in enumerate(JOINT_NAMES):
        lo, hi = JOINT_LIMITS[i]
        t = TORQUE_LIMITS[i]
        actuators.append(
            f'<position name="{p}{n}" joint="{p}{n}" kp="{KP[i]:.6g}" kv="{KV[i]:.6g}" '
            f'ctrlrange="{_f(lo, hi)}" forcerange="{_f(-t, t)}"/>')
    for n in FINGER_JOINTS:
        actuators.append(
            f'<position name="{p}{n}" joint="{p}{n}" kp="{FINGER_KP:.6g}" kv="{FINGER_KV:.6g}" '
            f'ctrlrange="0 {FINGER_TRAVEL:.6g}"/>')
    contact = [
        f'<exclude body1="{p}base" body2="{p}link2"/>',
        f'<exclude body1="{p}link4" body2="{p}link6"/>',
        f'<exclude body1="{p}link5" body2="{p}gripper"/>',
        f'<exclude body1="{p}finger_left" body2="{p}finger_right"/>',
        f'<exclude body1="{p}link6" body2="{p}finger_left"/>',
        f'<exclude body1="{p}link6" body2="{p}finger_right"/>',
    ]
    sensors = [
        f'<force name="{p}wrist_force" site="{p}flange"/>',
        f'<torque name="{p}wrist_torque" site="{p}flange"/>',
        f'<framepos name="{p}tcp_pos" objtype="site" objname="{p}tcp"/>',
        f'<framequat name="{p}tcp_quat" objtype="site" objname="{p}tcp"/>',
    ]
    nl = "\n    "
    return f"""<mujoco model="{p}ur5e_class_arm">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast" cone="elliptic" impratio="10"/>
  <worldbody>{body}
  </worldbody>
  <actuator>
    {nl.join(actuators)}
  </actuator>
  <contact>
    {nl.join(contact)}
  </contact>
  <sensor>
    {nl.join(sensors)}
  </sensor>
</mujoco>
"""
