"""The MuJoCo world: the engine's decisions drive real arms; the physics decides what happens.

Each control tick (``dt``, 10 ms by default) every robot's decision becomes a TCP target; a
pick-and-place style motion layer goes over objects rather than through them (up to a clearance
height, across, then down); :class:`~.ik.ArmIK` turns the target into joint targets for the
position servos, at the robot's speed; the physics runs ``dt / timestep`` steps. A closed gripper
that reaches an object's grasp point closes its fingers and switches on the grasp weld as an
assist (allowed by the issue: a parallel servo gripper alone holds 50 g, not 300 g). The scripted
person is a mocap hand that follows :class:`~reactask.worlds.human.ScriptedHuman`; an object in
the hand follows it continuously (set on every physics step from the hand's motion, so it never
jumps), an added object appears in the hand.
"""

from __future__ import annotations

import math
from functools import partial
from typing import Sequence

import mujoco
import numpy as np

from ...core.model import TaskModel
from ...core.task import Pattern, TaskSpec
from ...core.types import Decision, Mode, Observation, Phase
from ...specs.scenario import Scenario
from ..bodies import Body, TableTop, person_body
from ..human import RobotSeen
from ..sensing import PeopleWorld
from ..truth import PersonTruth, RobotTruth, Truth
from . import arm as A
from .arm import JOINT_LIMITS, KP, KV
from .ik import ArmIK
from .scene import build_scene
from .trajectory import TcpProfile

CLEARANCE = 0.08  # m above a target's height when moving across the table
MIN_TRAVEL_Z = 0.10  # m: never cross the table lower than this
BLEND = 0.03  # m: a way-point this close gives way to the next one
# A push or a press moves an object in sliding contact; at the robot's 0.3 m/s a block on
# mu = 0.4 slides on 1.1 cm after the finger stops, more than the target tolerance.
CONTACT_SPEED = 0.08  # m/s
HOLD_RADIUS = 0.02  # m: a waiting decision this close to the reference means "stay here"
SETTLE_MAX = 1.0  # s: at most this long to come to rest at a phase's last aim
GRIP_TIME = 0.2  # s: the fingers' closing before the arm moves on
OPEN_MARGIN = 0.03  # m: fingers open this much wider than the object
OPEN_SLACK = 0.01  # m: fingers this close to their opening have let go ...
OPEN_MAX = 0.8  # s: ... or after this long
SERVO_LEAD = np.array(KV) / np.array(KP)  # s, per joint
MAX_JOINT_SPEED = 2.0  # rad/s, ArmIK's velocity limit
RESYNC = 0.05  # m: a reference this far from the IK's commanded TCP restarts at the TCP
HAND_GIVE = 0.01  # m: how far pads may shift what a still hand holds (MujocoWorld.step) ...
HAND_GIVE_SPEED = 0.01  # m/s: ... pads of an arm slower than this (closing, not leaving)


def _part(geom: str) -> str:
    """The body part of an arm's collision geom (reactask.worlds.mujoco.arm's names)."""
    g = geom.split("/", 1)[-1]
    if g.startswith(("base", "link1")):
        return "base"
    if g.startswith(("upper_arm", "elbow")):
        return "upper_arm"
    if g.startswith("forearm"):
        return "forearm"
    if g.startswith("wrist"):
        return "wrist"
    return "gripper"  # coupling, housing, fingers, pads


# m/s: an arm slower than this is at rest (below the evaluation's 5 mm/s "moving")
SETTLED_SPEED = 0.002


def _capped(speed: float | None, max_speed: float, scale: float) -> float | None:
    """A profile speed no faster than ``scale`` (Decision.speed_scale) of the robot's."""
    if scale >= 1.0:
        return speed
    cap = max(max_speed * max(0.0, scale), 1e-3)  # ruckig needs a positive limit
    return cap if speed is None else min(speed, cap)


def _capsule_of(model: mujoco.MjModel, g: int) -> tuple[int, float, float]:
    """(local axis, half length, radius) of the capsule that stands for geom ``g``: a capsule
    or cylinder as itself, a sphere as a point, a box as the capsule along its longest side
    with its middle half-size as radius (it overstates the gripper housing's flat side by up
    to 3 cm: on the safe side for a separation)."""
    size = model.geom_size[g]
    t = model.geom_type[g]
    if t in (mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_CYLINDER):
        return 2, float(size[1]), float(size[0])
    if t == mujoco.mjtGeom.mjGEOM_SPHERE:
        return 2, 0.0, float(size[0])
    order = np.argsort(size)
    r = float(size[order[1]])
    return int(order[2]), max(float(size[order[2]]) - r, 0.0), r


def _z_axis(q: Sequence[float]) -> np.ndarray:
    """The body z axis of a (w, x, y, z) quaternion, in world coordinates."""
    w, x, y, z = (float(v) for v in q)
    return np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])


def _grasp_yaw(obj, pattern: Pattern) -> float:
    """Heading of the fingers' closing axis for a subtask on ``obj``.

    Across the narrower horizontal side of a box; across the walls of an arch (its tunnel runs
    along x, so its x faces are open in the middle and pads there would close on nothing). A
    push or a press presses with the pads' broad face, along x unless the object is longer in x.
    """
    if obj.shape == "arch" and pattern not in (Pattern.PUSH, Pattern.FIX):
        return math.pi / 2
    return math.pi / 2 if obj.size[0] > obj.size[1] else 0.0


class MujocoWorld(PeopleWorld):
    """A :class:`~reactask.worlds.base.World` in MuJoCo (see the module docstring)."""

    def __init__(self, spec: TaskSpec, scenario: Scenario | None = None, *, dt: float = 0.01,
                 seed: int = 0, hand_noise: float = 0.0, hand_latency: float = 0.0,
                 hand_dropout: float = 0.0) -> None:
        self._setup(spec, scenario, dt, seed, hand_noise, hand_latency, hand_dropout)
        self.scene = build_scene(spec)
        self.model = self.scene.model
        self.data = self.scene.make_data()
        self.n_sub = max(1, int(round(self.dt / self.model.opt.timestep)))
        self.task = TaskModel(spec)
        self._subtasks = {r.name: r.subtasks for r in spec.robots}
        self._objspec = {o.name: o for o in spec.objects}
        self.iks = {name: ArmIK(self.model, self.scene, name) for name in self.scene.robots}
        self.profiles = {r.name: TcpProfile(self.dt, r.speed) for r in spec.robots}
        self._ctrl_lo = np.array([lo for lo, _ in JOINT_LIMITS])
        self._ctrl_hi = np.array([hi for _, hi in JOINT_LIMITS])
        # The scripted hand is kinematic (mocap): if it collided, a script that puts a hand
        # where a gripper must go would decide the outcome instead of the planner. It moves
        # objects only by holding them; how close it comes to a robot is measured, not felt.
        self.hand_geoms = {h: [g for g in range(self.model.ngeom)
                               if self.model.geom_bodyid[g] == idx.body_id]
                           for h, idx in self.scene.humans.items()}
        for gs in self.hand_geoms.values():
            self.model.geom_contype[gs] = 0
            self.model.geom_conaffinity[gs] = 0
        self._robot_geoms = {name: np.flatnonzero(np.isin(self.model.geom_bodyid, r.body_ids))
                             for name, r in self.scene.robots.items()}
        self._table = TableTop.of(spec.workspace)
        # The arms' collision geometry as capsules, for the ground truth (truth()).
        self._capsules = {}
        for name, gs in self._robot_geoms.items():
            gs = [g for g in gs if self.model.geom_contype[g] or self.model.geom_conaffinity[g]]
            caps = [_capsule_of(self.model, g) for g in gs]
            self._capsules[name] = (
                np.array(gs), tuple(_part(self.model.geom(g).name) for g in gs),
                np.array([c[0] for c in caps]), np.array([c[1] for c in caps]),
                tuple(c[2] for c in caps))
        self._pads = {name: [self.model.geom(f"{name}/finger_{side}_pad").id
                             for side in ("left", "right")] for name in self.scene.robots}
        self._object_geom = {g: name for name, o in self.scene.objects.items()
                             for g in range(self.model.ngeom)
                             if self.model.geom_bodyid[g] == o.body_id}
        self.reset()

    # -- lifecycle -------------------------------------------------------------------------

    def reset(self) -> None:
        self.time = 0.0
        self.scene.reset(self.data)
        self.scene.set_ready(self.data)
        for ik in self.iks.values():
            ik.reset(self.data)
        for name, prof in self.profiles.items():
            prof.reset(self.scene.tcp_pose(self.data, name)[0])
        self.held: dict[str, str | None] = {r: None for r in self.scene.robots}
        # per robot: (subtask, phase, aim, speed, yaw, grasping) of the last moving AM tick,
        # and the settle in progress (see _settle_step)
        self._last: dict[str, tuple | None] = {r: None for r in self.scene.robots}
        self._settle: dict[str, dict | None] = {r: None for r in self.scene.robots}
        self._q_prev: dict[str, np.ndarray | None] = {r: None for r in self.scene.robots}
        # the gripper yaw last commanded: an arm between subtasks or done keeps it (issue 14)
        self._yaw: dict[str, float] = {r: 0.0 for r in self.scene.robots}
        self.added: set[str] = set()
        self._closed = {r: False for r in self.scene.robots}
        self._grasping = {r: False for r in self.scene.robots}  # closed around a grasp
        self._tcp_speed = {r: 0.0 for r in self.scene.robots}
        self._reset_people()
        for h in self.humans:
            self.scene.set_hand(self.data, h.name, h.pos)
            self.scene.set_body(self.data, h.name, person_body(h.pos, h.start, self._table))
        # human -> (object, its offset from the hand)
        self._hand_held: dict[str, tuple[str, np.ndarray] | None] = {h.name: None
                                                                    for h in self.humans}
        # ... and that offset as it took it, for an object it took free (not from a gripper)
        self._hand_grip: dict[str, np.ndarray] = {}
        mujoco.mj_forward(self.model, self.data)

    def _present(self, name: str) -> bool:
        return self.scene.objects[name].present or name in self.added

    def object_positions(self) -> dict[str, tuple[float, float, float] | None]:
        out = {}
        for name in self.scene.objects:
            if self._present(name):
                p, _ = self.scene.object_pose(self.data, name)
                out[name] = (float(p[0]), float(p[1]), float(p[2]))
            else:
                out[name] = None
        return out

    def toppled(self) -> list[str]:
        """Objects tilted more than 45° from their initial orientation."""
        out = []
        for name in self.scene.objects:
            if not self._present(name):
                continue
            _, q = self.scene.object_pose(self.data, name)
            z_now = _z_axis(q)
            z_0 = _z_axis(self.scene.objects[name].orientation)
            if float(np.dot(z_now, z_0)) < math.cos(math.radians(45.0)):
                out.append(name)
        return out

    def _arm_body(self, name: str, frame: tuple[np.ndarray, np.ndarray] | None = None) -> Body:
        """The arm's collision geoms as capsules, at ``frame`` (geom positions and rotation
        matrices, copied when the truth was taken) or now."""
        gs, parts, axis, half, r = self._capsules[name]
        c, mat = frame if frame is not None else (self.data.geom_xpos[gs],
                                                   self.data.geom_xmat[gs])
        ax = mat.reshape(-1, 3, 3)[np.arange(len(gs)), :, axis]
        a = (c - ax * half[:, None]).tolist()
        b = (c + ax * half[:, None]).tolist()
        return Body(parts, tuple(map(tuple, a)), tuple(map(tuple, b)), r)

    def _gripped(self, name: str) -> str | None:
        """The object both finger pads of ``name`` touch, if any (a grasp without the weld)."""
        touched: dict[int, set[str]] = {}
        geoms = self.data.contact.geom[:self.data.ncon]
        for pad in self._pads[name]:
            for g1, g2 in geoms[(geoms[:, 0] == pad) | (geoms[:, 1] == pad)]:
                obj = self._object_geom.get(int(g2 if g1 == pad else g1))
                if obj is not None:
                    touched.setdefault(pad, set()).add(obj)
        both = set.intersection(*(touched.get(p, set()) for p in self._pads[name]))
        return min(both) if both else None

    def truth(self) -> Truth:
        """The ground truth now (:mod:`..truth`): each arm's collision geometry as capsules,
        the people as :func:`~..bodies.person_body` around the mocap hand."""
        robots = []
        for r in self.spec.robots:
            name = r.name
            holding = self.held[name]
            if holding is None and self._closed[name]:
                holding = self._gripped(name)
            # the arm's capsules are read now (the data moves on), built only if needed
            gs, _, axis, half, _ = self._capsules[name]
            frame = (self.data.geom_xpos[gs].copy(), self.data.geom_xmat[gs].copy())
            robots.append(RobotTruth(name, partial(self._arm_body, name, frame),
                                     tuple(self.scene.tcp_pose(self.data, name)[0].tolist()),
                                     self._tcp_speed[name], self._closed[name], holding))
        people = tuple(
            PersonTruth(h.name, h.inside,
                        partial(person_body, tuple(h.pos), h.start, self._table),
                        tuple(h.pos), h.speed,
                        hh[0] if (hh := self._hand_held[h.name]) is not None else None)
            for h in self.humans)
        return Truth(round(self.time, 9), tuple(robots), people, self.object_positions())

    # -- sensing -----------------------------------------------------------------------------

    def observe(self) -> Observation:
        m = self.task
        n = len(m.entities)
        pos = np.full((n, 3), np.nan)
        quat = np.tile(np.array([1.0, 0.0, 0.0, 0.0]), (n, 1))
        valid = np.ones(n, dtype=bool)
        for k, name in enumerate(m.robot_names):
            pos[k] = self.scene.tcp_pose(self.data, name)[0]
        presence = self.tracker.sense(self.humans, m.human_idx, pos, valid)
        for idx, name in zip(m.object_idx, m.object_names):
            if not self._present(name):
                valid[idx] = False
                continue
            p, q = self.scene.object_pose(self.data, name)
            pos[idx] = p
            quat[idx] = q
        return Observation(time=round(self.time, 9), positions=pos, valid=valid,
                           orientations=quat, humans=presence, body=self.tracker.body)

    # -- acting ------------------------------------------------------------------------------

    def _objects_for_script(self) -> dict[str, list[float] | None]:
        return {k: (list(v) if v is not None else None)
                for k, v in self.object_positions().items()}

    def _humans_step(self, decisions: Sequence[Decision]) -> list[tuple[np.ndarray, np.ndarray]]:
        """Advance the scripts; return each hand's (start, end) position for this tick."""
        moves = []
        objs = self._objects_for_script()
        seen = []
        for r in self.spec.robots:
            holding = self.held[r.name]
            if holding is None and self._closed[r.name]:
                holding = self._gripped(r.name)
            seen.append(RobotSeen(r.name, tuple(self.scene.tcp_pose(self.data, r.name)[0]),
                                  self._closed[r.name], self._tcp_speed[r.name], holding,
                                  self._grasping[r.name] and holding is not None,
                                  self._arm_body(r.name)))
        for human in self.humans:
            start = np.array(human.pos, dtype=float)
            before = dict(objs)
            human.step(self.time, self.dt, decisions, objs, seen)
            for name, p in objs.items():  # an object the person has just added
                if before.get(name) is None and p is not None:
                    self.added.add(name)
                    self.scene.place_object(self.data, name, human.pos)
            held = human.held
            hh = self._hand_held[human.name]
            if held is None:
                if hh is not None:
                    # A person sets an object down, they do not throw it: the scripted hand
                    # arrives at full speed, so the object is stopped where it is let go.
                    o = self.scene.objects[hh[0]]
                    self.data.qvel[o.dof_adr:o.dof_adr + 6] = 0.0
                self._hand_held[human.name] = None
            elif hh is None or hh[0] != held[0]:
                p, _ = self.scene.object_pose(self.data, held[0])
                self._hand_held[human.name] = (held[0], p - start)
                # (the give is for a gripper that comes to what the hand holds out, a
                # hand-over; what the hand takes from a gripper it holds as it took it)
                taken = any(self.held[r] == held[0] or (self._closed[r] and self._gripped(r)
                                                        == held[0]) for r in self.scene.robots)
                if taken:
                    self._hand_grip.pop(human.name, None)
                else:
                    self._hand_grip[human.name] = p - start
                for r in self.scene.robots:  # the person has priority over a robot's weld
                    if self.held[r] == held[0]:
                        self.scene.detach(self.data, r, held[0])
                        self.held[r] = None
            moves.append((start, np.array(human.pos, dtype=float)))
        return moves

    def _aim(self, pos: np.ndarray, target: Sequence[float]) -> np.ndarray:
        """Go over things, not through them: up, across at a clearance height, then down.

        ``pos`` is the reference TCP. Each way-point gives way to the next :data:`BLEND` before
        it is reached, so the jerk-limited profile rounds the corner instead of stopping in it.
        """
        tgt = np.asarray(target, dtype=float)
        z_clear = max(tgt[2] + CLEARANCE, MIN_TRAVEL_Z)
        if math.hypot(*(tgt[:2] - pos[:2])) <= BLEND or tgt[2] >= z_clear - 1e-6:
            return tgt
        if pos[2] < z_clear - BLEND:
            return np.array([pos[0], pos[1], z_clear])
        return np.array([tgt[0], tgt[1], z_clear])

    def _grasp_point(self, st) -> np.ndarray:
        p, q = self.scene.object_pose(self.data, st.object)
        off = np.array(self._objspec[st.object].handles.get(st.handle, (0.0, 0.0, 0.0))
                       if st.handle else (0.0, 0.0, 0.0))
        R = np.empty(9)
        mujoco.mju_quat2Mat(R, q)
        return p + R.reshape(3, 3) @ off

    def _opening(self, st, yaw: float) -> float:
        """Finger gap for approaching or letting go of ``st``'s object: its width across the
        fingers plus :data:`OPEN_MARGIN` (the full 8.5 cm stroke pushed a neighbouring packed
        segment 1.5 cm aside when the gripper opened between them: seen in packing)."""
        if st is None:
            return A.STROKE
        size = self._objspec[st.object].size
        across = size[1] if abs(math.sin(yaw)) > 0.5 else size[0]
        return float(min(A.STROKE, across + OPEN_MARGIN))

    def _settle_step(self, name: str, d: Decision, prof: TcpProfile) -> np.ndarray | None:
        """Finish a motion before the next one (a robot program's settle-grasp / settle-open).

        The engine ends an approach or a manipulation as soon as the robot or the object is
        within its tolerance, while the arm is still decelerating; letting go then throws the
        object (seen: an arch released at 0.15 m/s slid 6 cm and tipped over). So after an
        approach that ends in a grasp, and after every manipulation, the world first brings the
        arm to rest at the phase's last aim (at most :data:`SETTLE_MAX`; fingers closing for a
        grasp), then waits :data:`GRIP_TIME` for the fingers to close, or opens them until they
        are  within :data:`OPEN_SLACK` of their opening (seen: rising with the fingers half open dragged a block
        along and flipped it), and only then follows the new decision. A human-aware stop ends
        a settle at once. Returns this tick's reference, or None when not settling.
        """
        st = self._settle[name]
        if st is None:
            return None
        if d.mode is Mode.HM:
            self._settle[name] = self._last[name] = None
            return None
        if st["stage"] == "move":
            # A hand is on what the fingers close on (a hand-over): the engine holds the arm
            # still ("hand-on-object"), so the settle closes where the arm is instead of moving
            # the last few millimetres to the grasp point with the fingers closing (seen: a
            # gripper that carried a held-out block 1 cm at 0.08 m/s while closing: a tug).
            still = d.waiting and d.reason in ("hand-on-object", "too-heavy")
            if still:
                # ... and only once the arm is at rest (closing while it still coasts at 1-2
                # cm/s is the same tug, smaller)
                st["closed"] = False
                if self._tcp_speed[name] >= SETTLED_SPEED and self.time < st["until"]:
                    return prof.stop()
            ref = (prof.stop() if still else
                   prof.step(st["aim"], _capped(st["speed"], prof.max_speed, d.speed_scale)))
            if (still or float(np.linalg.norm(prof.velocity)) < 1e-3
                    and float(np.linalg.norm(prof.position - st["aim"])) < 1e-3
                    or self.time >= st["until"]):
                if st["then"] is None:
                    self._settle[name] = self._last[name] = None
                else:
                    st["stage"] = st["then"]
                    st["until"] = self.time + (GRIP_TIME if st["then"] == "close" else OPEN_MAX)
            return ref
        opened = (st["stage"] == "open" and self.scene.finger_gap(self.data, name)
                  >= self._opening(st.get("subtask"), st["yaw"]) - OPEN_SLACK)
        if self.time >= st["until"] or opened:
            self._settle[name] = self._last[name] = None
        return prof.stop()

    def _begin_settle(self, name: str, d: Decision, grasps_now: bool) -> None:
        last = self._last[name]
        if last is None or d.mode is not Mode.AM or self._settle[name] is not None:
            return
        sub, phase, aim, speed, yaw, grasping = last
        if (d.subtask, d.phase) == (sub, phase):
            return
        if phase is Phase.APPROACH and d.phase is Phase.MANIPULATE and d.subtask == sub:
            then = "close" if grasps_now else None
        elif phase is Phase.MANIPULATE:
            then = "open" if grasping else None
        elif phase is Phase.APPROACH and grasping and not d.grip:
            # An approach that had closed on its object (waiting for a partner to carry it)
            # and is given up for another subtask (N22's redo): open before moving away
            then = "open"
        else:
            return
        self._settle[name] = {"stage": "move", "aim": aim, "speed": speed, "yaw": yaw,
                              "subtask": self._subtasks[name][sub - 1] if sub else None,
                              "until": self.time + SETTLE_MAX, "then": then,
                              "closed": then == "close" or (phase is Phase.MANIPULATE
                                                              and grasping)}

    def _robot_step(self, d: Decision, r) -> None:
        name = r.name
        st = (self._subtasks[name][d.subtask - 1]
              if d.subtask is not None and d.subtask >= 1 else None)
        tcp = self.scene.tcp_pose(self.data, name)[0]
        prof = self.profiles[name]
        ik = self.iks[name]
        if np.linalg.norm(prof.position - ik.commanded_tcp(self.data)) > RESYNC:
            prof.reset(tcp)  # the IK could not follow (a joint limit, a blocked arm)
        contact_pattern = st is not None and st.pattern in (Pattern.PUSH, Pattern.FIX)
        self._begin_settle(name, d, d.grip and not contact_pattern)
        settle = self._settle[name]  # as it is this tick, also when it ends in it
        ref = self._settle_step(name, d, prof)
        if ref is not None:
            yaw = settle["yaw"]
            closed = (settle["stage"] == "close" or contact_pattern
                      or (settle["stage"] == "move" and settle["closed"]))
        else:
            # An arm with no subtask (done, or at a gate) keeps the wrist as it was: turning it
            # back to yaw 0 at home swung the TCP 3-8 cm for half a second (differential IK
            # turning the wrist under a position target; seen in every task), which flipped a
            # partner's "at home" condition.
            yaw = (_grasp_yaw(self._objspec[st.object], st.pattern) if st is not None
                   else self._yaw[name])
            if d.target is None or d.mode is Mode.HM:
                ref = prof.stop()
                self._last[name] = None
            else:
                sliding = (d.phase is Phase.MANIPULATE and contact_pattern)
                holding = (d.waiting and math.dist(d.target, prof.position) <= HOLD_RADIUS)
                # A push or a press moves along the table in contact: no going over things.
                aim = (prof.position if holding
                       else np.asarray(d.target, dtype=float) if sliding
                       else self._aim(prof.position, d.target))
                if sliding and st.pattern is Pattern.PUSH and not holding:
                    # A push is level, at the handle's height. The engine's aim is the measured
                    # TCP plus the object's remaining way; the TCP's small sag under the contact
                    # fed back every tick walked the finger down 2 cm in a second (seen).
                    aim = np.array([aim[0], aim[1], self._grasp_point(st)[2]])
                # never faster than the decision's speed-and-separation limit
                speed = _capped(CONTACT_SPEED if sliding else None, prof.max_speed,
                                d.speed_scale)
                # Waiting where it is ("stay put" is the measured TCP): hold the reference. To
                # chase the measured TCP would drift (seen: an arm holding one end of a bar that
                # rests on the table crept 4 cm up in 8 s, the servo's sag fed back as target).
                ref = prof.stop() if holding else prof.step(aim, speed)
                self._last[name] = (d.subtask, d.phase, aim, speed, yaw,
                                    d.grip and not contact_pattern)
            closed = d.grip or contact_pattern
        self._yaw[name] = yaw
        q_cmd = ik.solve(self.data, ref, dt=self.dt, yaw=yaw)
        prev = self._q_prev[name]
        self._q_prev[name] = q_cmd
        if prev is not None:
            # Velocity feed-forward: a position servo with damping kv lags a ramp by kv/kp x
            # speed (seen: 3 cm behind the reference at 0.3 m/s, enough to clip a block's edge).
            # Leading the command by kv/kp x the commanded joint speed cancels that lag.
            # Clipped at the IK's joint speed limit: a resync of the IK's command (a blocked arm)
            # is a jump, not a speed, and must not kick the servos.
            qd = np.clip((q_cmd - prev) / self.dt, -MAX_JOINT_SPEED, MAX_JOINT_SPEED)
            q_cmd = q_cmd + SERVO_LEAD * qd
        self.data.ctrl[self.scene.robots[name].actuator_ids] = np.clip(
            q_cmd, self._ctrl_lo, self._ctrl_hi)
        self.scene.set_gripper(self.data, name, 0.0 if closed else self._opening(st, yaw))
        self._closed[name] = bool(closed)
        self._grasping[name] = bool(closed) and not contact_pattern
        held = self.held[name]
        if held is not None and (not closed or (settle is None and not d.grip and (
                st is None or st.object != held))):
            # Open, or on to another subtask's object with a push's "closed" fingers: let go
            # (seen: an arm that left a gripped bar for a push dragged the bar along)
            self.scene.detach(self.data, name, held)
            self.held[name] = None
        # The weld goes on as soon as the engine grips, at the relative pose of that moment (the
        # settle then brings the arm to rest): a person who lets go as soon as the robot
        # manipulates (a hand-over, S-(e)) must not drop the object while the fingers close.
        if (d.grip and self.held[name] is None and st is not None
                and not contact_pattern and self._present(st.object)):
            in_hand = any(hh is not None and hh[0] == st.object
                          for hh in self._hand_held.values())
            if (np.linalg.norm(tcp - self._grasp_point(st)) <= 1.5 * self.spec.tolerances.engage
                    and not in_hand):
                self.scene.attach(self.data, name, st.object)
                self.held[name] = st.object

    def step(self, decisions: Sequence[Decision]) -> None:
        tcp0 = {r: self.scene.tcp_pose(self.data, r)[0].copy() for r in self.scene.robots}
        moves = self._humans_step(decisions)
        for d, r in zip(decisions, self.spec.robots):
            self._robot_step(d, r)
        # what a hand holds that a gripper standing still holds too, or is closed around (its
        # TCP within the object's reach); an arm that moves drags nothing out of a hand
        in_hand = {hh[0] for hh in self._hand_held.values() if hh is not None}
        still = [r for r in self.scene.robots if self._tcp_speed[r] <= HAND_GIVE_SPEED]
        gripped = {self.held[r] for r in still} & in_hand
        for r in still:
            if self._closed[r]:
                tcp = self.scene.tcp_pose(self.data, r)[0]
                gripped.update(n for n in in_hand if np.linalg.norm(
                    self.scene.object_pose(self.data, n)[0] - tcp)
                    <= max(self._objspec[n].size) / 2 + HAND_GIVE)
        for k in range(1, self.n_sub + 1):
            a = k / self.n_sub
            for human, (p0, p1) in zip(self.humans, moves):
                hand = p0 + a * (p1 - p0)
                self.scene.set_hand(self.data, human.name, hand)
                hh = self._hand_held[human.name]
                if hh is None:
                    continue
                obj, off = hh
                o = self.scene.objects[obj]
                if (obj in gripped and human.name in self._hand_grip
                        and not np.any(p1 != p0)):
                    # A still hand gives a little: the pads that close on what it holds centre
                    # it instead of wrenching the arm against a point fixed in space (seen:
                    # the TCP jolted at 5-10 mm/s as the pads closed).
                    # Within HAND_GIVE of where the hand took it; the grip re-anchors there.
                    now = self.data.qpos[o.qpos_adr:o.qpos_adr + 3]
                    if np.linalg.norm(now - (hand + self._hand_grip[human.name])) <= HAND_GIVE:
                        self._hand_held[human.name] = (obj, now - hand)
                        continue
                    off = self._hand_grip[human.name]
                    self._hand_held[human.name] = (obj, off)
                self.data.qpos[o.qpos_adr:o.qpos_adr + 3] = hand + off
                self.data.qvel[o.dof_adr:o.dof_adr + 3] = (p1 - p0) / self.dt
                self.data.qvel[o.dof_adr + 3:o.dof_adr + 6] = 0.0
            mujoco.mj_step(self.model, self.data)
        for human in self.humans:
            self.scene.set_body(self.data, human.name,
                                person_body(human.pos, human.start, self._table))
        self.time += self.dt
        for r, p in tcp0.items():
            self._tcp_speed[r] = float(np.linalg.norm(self.scene.tcp_pose(self.data, r)[0] - p)
                                       ) / self.dt
