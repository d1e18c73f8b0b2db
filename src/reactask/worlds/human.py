"""A scripted hand that plays a :class:`~reactask.specs.scenario.Scenario` in a world."""

from __future__ import annotations

from typing import Sequence

from ..core.task import HumanSpec, SpecError, TaskSpec
from ..core.types import Decision
from ..specs.scenario import Action, Scenario, Trigger, resolve_point
from .motion import step_toward

DEFAULT_START = (0.0, 0.8, 0.25)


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

    @property
    def done(self) -> bool:
        return self.k >= len(self.steps) and not self.inside

    def _fires(self, w: Trigger, t: float, decisions: Sequence[Decision]) -> bool:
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
        return True

    def step(self, t: float, dt: float, decisions: Sequence[Decision],
             objects: dict[str, list[float] | None]) -> None:
        before = list(self.pos)
        self._step(t, dt, decisions, objects)
        d = [a - b for a, b in zip(self.pos, before)]
        self.speed = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) ** 0.5 / dt if dt > 0 else 0.0

    def _step(self, t: float, dt: float, decisions: Sequence[Decision],
              objects: dict[str, list[float] | None]) -> None:
        if self.k >= len(self.steps):
            return
        step = self.steps[self.k]
        if self.a < 0:
            if not self._fires(step.when, t, decisions):
                return
            self._begin(0, t, objects)
        act = step.actions[self.a]
        if self._advance(act, t, dt, objects):
            self._next(t, objects)

    def _next(self, t: float, objects) -> None:
        step = self.steps[self.k]
        if self.a + 1 < len(step.actions):
            self._begin(self.a + 1, t, objects)
        else:
            self.k += 1
            self.a = -1
            self.t_done = t

    def _begin(self, a: int, t: float, objects) -> None:
        self.a = a
        self.t_action = t
        act = self.steps[self.k].actions[a]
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
            objects[act.arg] = list(self.pos)
            self.held = (act.arg, [0.0, 0.0, 0.0])

    def _advance(self, act: Action, t: float, dt: float, objects) -> bool:
        speed = act.speed or (self.scenario.speed if self.scenario else 0.4)
        if act.kind == "move":
            if not self.inside:
                self.inside = True
            goal = resolve_point(self.spec, act.arg, objects)
            if self.held is not None:
                # Moving a held object to a point means putting the object there.
                off = self.held[1]
                if isinstance(act.arg, list) or str(act.arg).endswith(".target"):
                    goal = [goal[i] - off[i] for i in range(3)]
            self.pos, arrived = step_toward(self.pos, goal, speed * dt)
            return arrived
        if act.kind == "wait":
            return t - self.t_action >= float(act.arg) - 1e-9
        if act.kind == "exit":
            self.held = None
            self.pos, arrived = step_toward(self.pos, self.start, speed * dt)
            if arrived:
                self.inside = False
            return arrived
        return True
