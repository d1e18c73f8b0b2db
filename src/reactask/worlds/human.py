"""A scripted hand that plays a :class:`~reactask.specs.scenario.Scenario` in a world."""

from __future__ import annotations

import math
from typing import NamedTuple, Sequence

from ..core.task import HumanSpec, SpecError, TaskSpec
from ..core.types import Decision
from ..specs.scenario import Action, Scenario, Trigger, resolve_point
from .motion import step_toward

DEFAULT_START = (0.0, 0.8, 0.25)
STOPPED = 0.01  # m/s: a robot slower than this looks stopped
GRIPPER_ON = 0.02  # m past an object's half size: a closed gripper this close is on it
# m: a hand holds an object at its side toward the person, the palm point (the hand capsule's
# end, reactask.worlds.bodies) this far out from the object's box: the palm and fingers are
# around it, not in it (paper-notes N22: with the palm point at the object's centre, a gripper
# that closes on a handed-over object could not miss the person's forearm)
GRIP_GAP = 0.04


class RobotSeen(NamedTuple):
    """What a person can see of one robot: where its gripper is, whether it is closed, how fast
    it moves and what it holds. The worlds pass one per robot to :meth:`ScriptedHuman.step`."""

    name: str
    tcp: tuple[float, float, float]
    closed: bool
    speed: float
    holding: str | None


def minimum_jerk(tau: float) -> float:
    """The minimum-jerk position profile s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ on τ ∈ [0, 1] (Flash and
    Hogan, 1985): a reach's bell-shaped speed, peak 1.875 × mean at τ = 1/2."""
    t = min(1.0, max(0.0, tau))
    return t * t * t * (10.0 + t * (-15.0 + 6.0 * t))


class ScriptedHuman:
    """One person: outside the workspace until the script says ``enter``.

    ``log`` records (time, step, action) as each action starts, for tests and reports.
    """

    def __init__(self, spec: TaskSpec, human: HumanSpec, scenario: Scenario | None) -> None:
        self.spec = spec
        self.name = human.name
        self.start = list(human.start or DEFAULT_START)
        self.pos = list(self.start)
        self.inside = False
        self.held: tuple[str, list[float]] | None = None
        self.scenario = scenario
        self.steps = scenario.steps if scenario else ()
        self.k = 0  # current step
        self.a = -1  # current action in the step (-1: waiting for the trigger)
        self.t_done = 0.0  # when the previous step finished
        self.t_action = 0.0
        self.log: list[tuple[float, int, str]] = []
        self.speed = 0.0  # m/s over the last step (ground truth, for the metrics)
        self.motion = scenario.motion if scenario else "constant"
        self._seen_since: float | None = None  # when the step's conditions first held
        self._gave_up = False  # running the step's ``otherwise`` actions
        self._from: list[float] = []  # a minimum-jerk move's start

    def grip_offset(self, name: str, o: Sequence[float]) -> list[float]:
        """Where object ``name`` at ``o`` is relative to the palm point of a hand that holds it:
        beyond the palm, away from the person (horizontally, from where they stand)."""
        size = next(x.size for x in self.spec.objects if x.name == name)
        ux, uy = self.start[0] - o[0], self.start[1] - o[1]
        n = math.hypot(ux, uy)
        ux, uy = (ux / n, uy / n) if n > 1e-9 else (0.0, 1.0)
        # where the ray from the centre toward the person leaves the box, then the gap
        exits = [size[a] / 2 / abs(u) for a, u in ((0, ux), (1, uy)) if abs(u) > 1e-9]
        reach = min(exits) + GRIP_GAP
        return [-ux * reach, -uy * reach, 0.0]

    @property
    def done(self) -> bool:
        return self.k >= len(self.steps) and not self.inside

    def _sees(self, w: Trigger, seen: Sequence[RobotSeen] | None,
              objects: dict[str, list[float] | None]) -> bool:
        if not w.sees:
            return True
        if seen is None:
            return False  # a world that shows nothing: the sight never comes
        hand = self.pos
        for key, arg in w.sees:
            if key == "gripper_on":
                o = objects.get(arg)
                if o is None:
                    return False
                half = max(next(x.size for x in self.spec.objects if x.name == arg)) / 2
                if not any(r.closed and math.dist(r.tcp, o) <= half + GRIPPER_ON for r in seen):
                    return False
            elif key == "carrying":
                if not any(r.holding == arg for r in seen):
                    return False
            elif key == "robot_near":
                if not any(math.dist(r.tcp, hand) <= arg for r in seen):
                    return False
            elif key == "robot_away":
                if not all(math.dist(r.tcp, hand) > arg for r in seen):
                    return False
            elif key == "robot_stopped":
                if not all(r.speed < STOPPED for r in seen):
                    return False
        return True

    def _fires(self, w: Trigger, t: float, decisions: Sequence[Decision],
               seen: Sequence[RobotSeen] | None = None,
               objects: dict[str, list[float] | None] | None = None) -> bool:
        if not self._holds(w, t, decisions, seen, objects or {}):
            self._seen_since = None
            return False
        if self._seen_since is None:
            self._seen_since = t
        # A person reacts to what they see after a delay; what they saw stays seen.
        return t - self._seen_since >= w.reaction - 1e-9

    def _holds(self, w: Trigger, t: float, decisions: Sequence[Decision],
               seen: Sequence[RobotSeen] | None, objects: dict[str, list[float] | None]
               ) -> bool:
        if self._seen_since is not None:
            return True  # seen once: the reaction runs its course
        if w.time is not None and t < w.time:
            return False
        if w.after is not None and t - self.t_done < w.after:
            return False
        if w.agent is not None:
            d = next((d for d in decisions if d.agent == w.agent), None)
            if d is None:
                return False
            if w.subtask is not None and d.subtask != w.subtask:
                return False
            if w.phase is not None and d.phase_label != w.phase:
                return False
            if w.mode is not None and d.mode.value != w.mode:
                return False
        return self._sees(w, seen, objects)

    def step(self, t: float, dt: float, decisions: Sequence[Decision],
             objects: dict[str, list[float] | None],
             seen: Sequence[RobotSeen] | None = None) -> None:
        """Advance the script by ``dt`` from ``t``: ``decisions`` serve the scripting triggers
        (agent/subtask/phase/mode), ``seen`` what the person sees (``sees``)."""
        before = list(self.pos)
        self._step(t, dt, decisions, objects, seen)
        d = [a - b for a, b in zip(self.pos, before)]
        self.speed = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) ** 0.5 / dt if dt > 0 else 0.0

    def _actions(self) -> tuple[Action, ...]:
        step = self.steps[self.k]
        return step.otherwise if self._gave_up else step.actions

    def _step(self, t: float, dt: float, decisions: Sequence[Decision],
              objects: dict[str, list[float] | None],
              seen: Sequence[RobotSeen] | None = None) -> None:
        if self.k >= len(self.steps):
            return
        step = self.steps[self.k]
        if self.a < 0:
            if not self._fires(step.when, t, decisions, seen, objects):
                if step.patience is None or t - self.t_done < step.patience - 1e-9:
                    return
                self._gave_up = True  # nobody came: do what a person then does
                self.log.append((round(t, 6), self.k + 1, "patience"))
                if not step.otherwise:
                    self._finish_step(t)
                    return
            self._seen_since = None
            self._begin(0, t, objects)
        act = self._actions()[self.a]
        if self._advance(act, t, dt, objects):
            self._next(t, objects)

    def _finish_step(self, t: float) -> None:
        self.k += 1
        self.a = -1
        self.t_done = t
        self._gave_up = False

    def _next(self, t: float, objects) -> None:
        if self.a + 1 < len(self._actions()):
            self._begin(self.a + 1, t, objects)
        else:
            self._finish_step(t)

    def _begin(self, a: int, t: float, objects) -> None:
        self.a = a
        self.t_action = t
        self._from = list(self.pos)
        act = self._actions()[a]
        self.log.append((round(t, 6), self.k + 1, act.kind))
        # Instant actions take effect when they begin.
        if act.kind == "enter":
            self.inside = True
        elif act.kind == "grasp":
            o = objects[act.arg]
            if o is None:
                raise SpecError(f"steps[{self.k + 1}]", f"{act.arg} is not in the world yet")
            self.held = (act.arg, [o[i] - self.pos[i] for i in range(3)])
        elif act.kind == "release":
            self.held = None
        elif act.kind == "add":
            off = self.grip_offset(act.arg, self.pos)
            objects[act.arg] = [self.pos[i] + off[i] for i in range(3)]
            self.held = (act.arg, off)

    def _advance(self, act: Action, t: float, dt: float, objects) -> bool:
        speed = act.speed or (self.scenario.speed if self.scenario else 0.4)
        if act.kind == "move":
            if not self.inside:
                self.inside = True
            goal = resolve_point(self.spec, act.arg, objects)
            if self.held is None and isinstance(act.arg, str) and act.arg in objects:
                # To an object, to take it: the palm goes beside it (GRIP_GAP)
                off = self.grip_offset(act.arg, goal)
                goal = [goal[i] - off[i] for i in range(3)]
            if self.held is not None:
                # Moving a held object to a point means putting the object there.
                off = self.held[1]
                if isinstance(act.arg, list) or str(act.arg).endswith(".target"):
                    goal = [goal[i] - off[i] for i in range(3)]
            return self._move(goal, speed, t, dt)
        if act.kind == "wait":
            return t - self.t_action >= float(act.arg) - 1e-9
        if act.kind == "exit":
            self.held = None
            arrived = self._move(self.start, speed, t, dt)
            if arrived:
                self.inside = False
            return arrived
        return True

    def _move(self, goal: Sequence[float], speed: float, t: float, dt: float) -> bool:
        """One tick of a move toward ``goal`` (which may itself move): at ``speed`` throughout,
        or along a minimum-jerk profile from where the move began, ``speed`` at its peak."""
        if self.motion != "minimum_jerk":
            self.pos, arrived = step_toward(self.pos, goal, speed * dt)
            return arrived
        a = self._from
        d = math.dist(a, goal)
        duration = max(1.875 * d / speed, 2 * dt)
        tau = (t + dt - self.t_action) / duration
        s = minimum_jerk(tau)
        self.pos = [a[i] + s * (goal[i] - a[i]) for i in range(3)]
        return tau >= 1.0
