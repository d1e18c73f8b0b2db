"""A kinematic world (numpy only, no physics): the embedded default for fast runs and tests.

End effectors move in straight lines at bounded speed toward each decision's target. A closed
gripper within the engage tolerance of an object's grasp point takes the object along; a pusher in
contact moves it only the way it presses (a fix down, or along the table by friction, never
up); objects whose target is given relative to another object ride along with it
while they sit at that target (blocks threaded on a bar). A scripted hand (:mod:`.human`) moves,
grasps, holds, hands over, releases and adds objects. Nothing falls, nothing collides: this world
checks the logic, the physics world checks the motion.
"""

from __future__ import annotations

import math
from functools import partial
from typing import Sequence

import numpy as np

from ..core.model import TaskModel
from ..core.task import Pattern, TaskSpec
from ..core.types import Decision, Mode, Observation, Phase
from ..specs.scenario import Scenario
from .bodies import TableTop, arm_body, person_body
from .human import RobotSeen
from .motion import step_toward
from .sensing import PeopleWorld
from .truth import PersonTruth, RobotTruth, Truth

Vec = list[float]


class KinematicWorld(PeopleWorld):
    """See the module docstring. ``hand_noise`` (m, Gaussian per axis), ``hand_latency`` (s)
    and ``hand_dropout`` (probability per tick) shape what the engine sees of the hand."""

    def __init__(self, spec: TaskSpec, scenario: Scenario | None = None, *, dt: float = 0.01,
                 seed: int = 0, hand_noise: float = 0.0, hand_latency: float = 0.0,
                 hand_dropout: float = 0.0) -> None:
        self._setup(spec, scenario, dt, seed, hand_noise, hand_latency, hand_dropout)
        self.model = TaskModel(spec)
        self._subtasks = {r.name: r.subtasks for r in spec.robots}
        self._objspec = {o.name: o for o in spec.objects}
        # (object, base, target in the base's frame, push axis): an object threaded on its base
        # (a block pushed along a bar) rides with it wherever it is along the push axis.
        self._riders = []
        for r in spec.robots:
            for s in r.subtasks:
                if not s.relative_to:
                    continue
                axis = None
                if s.pattern is Pattern.PUSH and s.handle:
                    h = self._objspec[s.object].handles[s.handle]
                    n = math.hypot(h[0], h[1])
                    axis = (-h[0] / n, -h[1] / n, 0.0) if n > 1e-9 else None
                self._riders.append((s.object, s.relative_to, s.target, axis))
        self._table = TableTop.of(spec.workspace)
        self.reset()

    # -- lifecycle ---------------------------------------------------------------------------

    def reset(self) -> None:
        self.time = 0.0
        self.ee: dict[str, Vec] = {r.name: list(r.home) for r in self.spec.robots}
        self.grip = {r.name: False for r in self.spec.robots}
        self.closed = {r.name: False for r in self.spec.robots}  # gripping or pressing
        self.ee_speed = {r.name: 0.0 for r in self.spec.robots}
        self.held: dict[str, tuple[str, Vec] | None] = {r.name: None for r in self.spec.robots}
        self.objects: dict[str, Vec | None] = {
            o.name: (list(o.position) if o.present else None) for o in self.spec.objects}
        self._reset_people()

    def object_positions(self) -> dict[str, tuple[float, float, float] | None]:
        return {k: (tuple(v) if v is not None else None) for k, v in self.objects.items()}

    def toppled(self) -> list[str]:
        return []  # nothing rotates here

    def truth(self) -> Truth:
        """The ground truth now (:mod:`.truth`): the arms as :func:`~.bodies.arm_body` from
        their bases, the people as :func:`~.bodies.person_body`."""
        robots = tuple(
            RobotTruth(r.name, partial(arm_body, r.base, tuple(self.ee[r.name])),
                       tuple(self.ee[r.name]), self.ee_speed[r.name], self.closed[r.name],
                       self.held[r.name][0] if self.held[r.name] is not None else None)
            for r in self.spec.robots)
        people = tuple(
            PersonTruth(h.name, h.inside,
                        partial(person_body, tuple(h.pos), h.start, self._table),
                        tuple(h.pos), h.speed, h.held[0] if h.held is not None else None)
            for h in self.humans)
        return Truth(round(self.time, 9), robots, people, self.object_positions())

    # -- sensing -----------------------------------------------------------------------------

    def observe(self) -> Observation:
        m = self.model
        n = len(m.entities)
        pos = np.full((n, 3), np.nan)
        valid = np.ones(n, dtype=bool)
        for k, name in enumerate(m.robot_names):
            pos[k] = self.ee[name]
        presence = self.tracker.sense(self.humans, m.human_idx, pos, valid)
        for idx, name in zip(m.object_idx, m.object_names):
            p = self.objects[name]
            if p is None:
                valid[idx] = False
            else:
                pos[idx] = p
        return Observation(time=round(self.time, 9), positions=pos, valid=valid,
                           humans=presence, body=self.tracker.body)

    # -- acting ------------------------------------------------------------------------------

    def step(self, decisions: Sequence[Decision]) -> None:
        dt = self.dt
        tol = self.spec.tolerances
        before = {k: (list(v) if v is not None else None) for k, v in self.objects.items()}
        riding = self._riding()
        # People act first: they see the robots' decisions of this tick (their triggers).
        hand_held: set[str] = set()
        seen = [RobotSeen(r.name, tuple(self.ee[r.name]), self.closed[r.name],
                          self.ee_speed[r.name],
                          self.held[r.name][0] if self.held[r.name] is not None else None,
                          self.grip[r.name] and self.held[r.name] is not None)
                for r in self.spec.robots]
        for human in self.humans:
            before_held = human.held
            logged = len(human.log)
            human.step(self.time, dt, decisions, self.objects, seen)
            if human.held is not None:
                obj, off = human.held
                self.objects[obj] = [human.pos[0] + off[0], human.pos[1] + off[1],
                                     human.pos[2] + off[2]]
                hand_held.add(obj)
            elif (before_held is not None and self.objects.get(before_held[0]) is not None
                  and any(a == "release" for _, _, a in human.log[logged:])):
                # A release that begins in the tick the move before it arrives: the object is
                # let go where the hand brought it, not one tick short of it.
                obj, off = before_held
                self.objects[obj] = [human.pos[0] + off[0], human.pos[1] + off[1],
                                     human.pos[2] + off[2]]
        carried: dict[str, list[Vec]] = {}
        for d, r in zip(decisions, self.spec.robots):
            name = r.name
            st = (self._subtasks[name][d.subtask - 1]
                  if d.subtask is not None and d.subtask >= 1 else None)
            ee = self.ee[name]
            # A push or a fix moves the object by contact, in the manipulate phase only (a fix
            # presses a springy object back down to its target).
            pushing = (st is not None and st.pattern in (Pattern.PUSH, Pattern.FIX)
                       and d.phase is Phase.MANIPULATE and d.mode is Mode.AM)
            want = d.grip or pushing
            held = self.held[name]
            if not want and held is not None:
                self.held[name] = held = None
            if want and held is None and st is not None and self.objects[st.object] is not None:
                o = self.objects[st.object]
                off = self._objspec[st.object].handles.get(st.handle, (0.0, 0.0, 0.0)) \
                    if st.handle else (0.0, 0.0, 0.0)
                grasp_pt = [o[0] + off[0], o[1] + off[1], o[2] + off[2]]
                if math.dist(ee, grasp_pt) <= 1.5 * tol.engage:
                    self.held[name] = held = (st.object, [o[0] - ee[0], o[1] - ee[1],
                                                          o[2] - ee[2]])
            self.grip[name] = d.grip
            self.closed[name] = want
            before_ee = list(ee)
            if d.target is not None and d.mode is Mode.AM:
                # never faster than the decision's speed-and-separation limit
                scale = min(1.0, max(0.0, d.speed_scale))
                moved = step_toward(ee, d.target, r.speed * scale * dt)[0]
                self.ee_speed[name] = math.dist(moved, ee) / dt
                self.ee[name] = ee = moved
            else:
                self.ee_speed[name] = 0.0
            if held is not None and pushing:
                # A push moves the object only along the way the finger presses into it (from
                # the contact point toward the object's centre, in the table plane): it neither
                # pulls nor drags sideways. A fix presses it down and, by friction, drags it
                # along the table with the finger, but never lifts it. Both need the finger at
                # the contact point now, not only when the contact began.
                obj = held[0]
                o = self.objects[obj]
                if o is None or obj in hand_held:
                    self.held[name] = None
                    continue
                off = self._objspec[obj].handles.get(st.handle, (0.0, 0.0, 0.0)) \
                    if st.handle else (0.0, 0.0, 0.0)
                contact = [o[0] + off[0], o[1] + off[1], o[2] + off[2]]
                if math.dist(before_ee, contact) > 1.5 * tol.engage:
                    self.held[name] = None
                    continue
                step = [ee[i] - before_ee[i] for i in range(3)]
                if st.pattern is Pattern.PUSH:
                    nx, ny = -off[0], -off[1]
                    norm = math.hypot(nx, ny)
                    amount = (step[0] * nx + step[1] * ny) / norm if norm > 1e-9 else 0.0
                    move = ([nx / norm * amount, ny / norm * amount, 0.0] if amount > 0
                            else [0.0, 0.0, 0.0])
                else:
                    move = [step[0], step[1], min(0.0, step[2])]
                carried.setdefault(obj, []).append([o[i] + move[i] for i in range(3)])
                continue
            if held is not None:
                obj, off = held
                if obj in hand_held:
                    # The person has it: the object slides in a robot's gripper, which lets go
                    # once it is pulled further than a few tolerances away.
                    o = self.objects[obj]
                    if math.dist([ee[i] + off[i] for i in range(3)], o) > 3 * tol.engage:
                        self.held[name] = None
                    else:
                        self.held[name] = (obj, [o[0] - ee[0], o[1] - ee[1], o[2] - ee[2]])
                    continue
                carried.setdefault(obj, []).append([ee[0] + off[0], ee[1] + off[1],
                                                    ee[2] + off[2]])
        for obj, pts in carried.items():
            n = len(pts)
            self.objects[obj] = [sum(p[i] for p in pts) / n for i in range(3)]
        for obj, base in riding:
            b0, b1 = before[base], self.objects[base]
            o = self.objects[obj]
            if b0 is None or b1 is None or o is None or obj in carried or obj in hand_held:
                continue
            self.objects[obj] = [o[i] + b1[i] - b0[i] for i in range(3)]
        self.time += dt

    def _riding(self) -> list[tuple[str, str]]:
        out = []
        tol = 1.5 * self.spec.tolerances.target
        for obj, base, rel, axis in self._riders:
            o, b = self.objects[obj], self.objects[base]
            if o is None or b is None:
                continue
            diff = [o[i] - b[i] - rel[i] for i in range(3)]
            if axis is not None:
                along = sum(diff[i] * axis[i] for i in range(3))
                diff = [diff[i] - along * axis[i] for i in range(3)]
            if math.sqrt(sum(v * v for v in diff)) <= tol and (obj, base) not in out:
                out.append((obj, base))
        return out
