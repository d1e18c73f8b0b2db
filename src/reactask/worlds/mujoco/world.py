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
from typing import Sequence

import mujoco
import numpy as np

from ...core.model import TaskModel
from ...core.task import Pattern, TaskSpec
from ...core.types import Decision, Mode, Observation, Phase
from ...specs.scenario import Scenario
from ..sensing import PeopleWorld
from .ik import ArmIK
from .scene import build_scene

CLEARANCE = 0.08  # m above a target's height when moving across the table
MIN_TRAVEL_Z = 0.10  # m: never cross the table lower than this
OVER_TOL = 0.015  # m: horizontally this close to the target counts as "over it"


def _z_axis(q: Sequence[float]) -> np.ndarray:
    """The body z axis of a (w, x, y, z) quaternion, in world coordinates."""
    w, x, y, z = (float(v) for v in q)
    return np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])


def _grasp_yaw(size: Sequence[float]) -> float:
    """Close the fingers across the narrower horizontal side of an object."""
    return math.pi / 2 if size[0] > size[1] else 0.0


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
        self.reset()

    # -- lifecycle -------------------------------------------------------------------------

    def reset(self) -> None:
        self.time = 0.0
        self.scene.reset(self.data)
        self.scene.set_ready(self.data)
        for ik in self.iks.values():
            ik.reset(self.data)
        self.held: dict[str, str | None] = {r: None for r in self.scene.robots}
        self.added: set[str] = set()
        self._reset_people()
        for h in self.humans:
            self.scene.set_hand(self.data, h.name, h.pos)
        self._hand_held: dict[str, tuple[str, np.ndarray] | None] = {h.name: None
                                                                    for h in self.humans}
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

    def contacts(self) -> list[tuple[str, str, float]]:
        """(human, robot, hand speed) for every hand within 1 cm of a robot's geometry now."""
        out = []
        for h in self.humans:
            if not h.inside:
                continue
            for name, robot_geoms in self._robot_geoms.items():
                if any(mujoco.mj_geomDistance(self.model, self.data, g, rg, 0.01, None) < 0.01
                       for g in self.hand_geoms[h.name] for rg in robot_geoms):
                    out.append((h.name, name, h.speed))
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
                           orientations=quat, humans=presence)

    # -- acting ------------------------------------------------------------------------------

    def _objects_for_script(self) -> dict[str, list[float] | None]:
        return {k: (list(v) if v is not None else None)
                for k, v in self.object_positions().items()}

    def _humans_step(self, decisions: Sequence[Decision]) -> list[tuple[np.ndarray, np.ndarray]]:
        """Advance the scripts; return each hand's (start, end) position for this tick."""
        moves = []
        objs = self._objects_for_script()
        for human in self.humans:
            start = np.array(human.pos, dtype=float)
            before = dict(objs)
            human.step(self.time, self.dt, decisions, objs)
            for name, p in objs.items():  # an object the person has just added
                if before.get(name) is None and p is not None:
                    self.added.add(name)
                    self.scene.place_object(self.data, name, human.pos)
            held = human.held
            if held is None:
                self._hand_held[human.name] = None
            elif (self._hand_held[human.name] is None
                  or self._hand_held[human.name][0] != held[0]):
                p, _ = self.scene.object_pose(self.data, held[0])
                self._hand_held[human.name] = (held[0], p - start)
                for r in self.scene.robots:  # the person has priority over a robot's weld
                    if self.held[r] == held[0]:
                        self.scene.detach(self.data, r, held[0])
                        self.held[r] = None
            moves.append((start, np.array(human.pos, dtype=float)))
        return moves

    def _aim(self, tcp: np.ndarray, target: Sequence[float]) -> np.ndarray:
        """Go over things, not through them: up, across at a clearance height, then down."""
        tgt = np.asarray(target, dtype=float)
        z_clear = max(tgt[2] + CLEARANCE, MIN_TRAVEL_Z)
        if math.hypot(*(tgt[:2] - tcp[:2])) <= OVER_TOL or tgt[2] >= z_clear - 1e-6:
            return tgt
        if tcp[2] < z_clear - 0.01:
            return np.array([tcp[0], tcp[1], z_clear])
        return np.array([tgt[0], tgt[1], z_clear])

    def _robot_step(self, d: Decision, r) -> None:
        name = r.name
        st = (self._subtasks[name][d.subtask - 1]
              if d.subtask is not None and d.subtask >= 1 else None)
        tcp = self.scene.tcp_pose(self.data, name)[0]
        yaw = _grasp_yaw(self._objspec[st.object].size) if st is not None else 0.0
        if d.target is not None:
            sliding = (st is not None and d.phase is Phase.MANIPULATE
                       and st.pattern in (Pattern.PUSH, Pattern.FIX))
            # A push or a press moves along the table in contact: no going over things.
            aim = (tcp if d.mode is Mode.HM
                   else np.asarray(d.target, dtype=float) if sliding
                   else self._aim(tcp, d.target))
            self.data.ctrl[self.scene.robots[name].actuator_ids] = \
                self.iks[name].solve(self.data, aim, dt=self.dt, yaw=yaw)
        contact_pattern = st is not None and st.pattern in (Pattern.PUSH, Pattern.FIX)
        if d.grip or contact_pattern:
            self.scene.set_gripper(self.data, name, 0.0)
        else:
            self.scene.set_gripper(self.data, name, 0.085)
        if not d.grip and self.held[name] is not None:
            self.scene.detach(self.data, name, self.held[name])
            self.held[name] = None
        if d.grip and self.held[name] is None and st is not None and self._present(st.object):
            p, q = self.scene.object_pose(self.data, st.object)
            off = np.array(self._objspec[st.object].handles.get(st.handle, (0.0, 0.0, 0.0))
                           if st.handle else (0.0, 0.0, 0.0))
            R = np.empty(9)
            mujoco.mju_quat2Mat(R, q)
            grasp_pt = p + R.reshape(3, 3) @ off
            in_hand = any(hh is not None and hh[0] == st.object
                          for hh in self._hand_held.values())
            if (np.linalg.norm(tcp - grasp_pt) <= 1.5 * self.spec.tolerances.engage
                    and not in_hand):
                self.scene.attach(self.data, name, st.object)
                self.held[name] = st.object

    def step(self, decisions: Sequence[Decision]) -> None:
        moves = self._humans_step(decisions)
        for d, r in zip(decisions, self.spec.robots):
            self._robot_step(d, r)
        for k in range(1, self.n_sub + 1):
            a = k / self.n_sub
            for human, (p0, p1) in zip(self.humans, moves):
                hand = p0 + a * (p1 - p0)
                self.scene.set_hand(self.data, human.name, hand)
                hh = self._hand_held[human.name]
                if hh is not None:
                    obj, off = hh
                    o = self.scene.objects[obj]
                    self.data.qpos[o.qpos_adr:o.qpos_adr + 3] = hand + off
                    self.data.qvel[o.dof_adr:o.dof_adr + 3] = (p1 - p0) / self.dt
                    self.data.qvel[o.dof_adr + 3:o.dof_adr + 6] = 0.0
            mujoco.mj_step(self.model, self.data)
        self.time += self.dt
