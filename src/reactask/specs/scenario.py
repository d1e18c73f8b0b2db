"""Scripted people: what a human does, and when, as data (one YAML file per interaction case).

A scenario is a list of steps. Each step waits for its trigger (task progress such as "A1
starts manipulating subtask 3", a time, or a delay after the previous step), then runs its
actions in order:

    enter                      come into the workspace (the hand becomes tracked)
    move: TARGET               move the hand to an object (its centre), a handle (obj.handle),
                               a subtask's target (ROBOT.i.target) or a point [x, y, z]
    grasp: OBJ                 close the hand on OBJ (it follows the hand)
    release                    open the hand (the object stays where it is)
    add: OBJ                   OBJ (declared with present: false) appears in the hand
    wait: SECONDS              stay still
    exit                       leave the workspace (back to the start, then absent)

A step's ``when`` may wait on the engine's progress (``agent``/``subtask``/``phase``/``mode``: a
scripting convenience for the paper's cases), on time (``time``, ``after``), or on what the
person can see (``sees``), each condition true at once; ``reaction`` (s) delays the step after
its conditions first hold, as a person's reaction time does:

    sees: {gripper_on: OBJ}    a robot's gripper is closed on OBJ (the object in the hand)
    sees: {carrying: OBJ}      a robot's gripper holds OBJ
    sees: {robot_near: M}      a robot's TCP within M metres of the hand
    sees: {robot_away: M}      every robot's TCP farther than M metres from the hand
    sees: {robot_stopped: true} every robot's TCP slower than 1 cm/s

A step with ``patience: S`` and ``otherwise: [actions]`` gives up waiting S seconds after the
previous step ended and does ``otherwise`` instead (a person nobody takes an object from puts it
down and leaves). ``motion: minimum_jerk`` (top level) moves the hand with a minimum-jerk
profile (bell-shaped speed, zero at both ends) whose peak is the move's speed; ``constant``
(the default) moves at that speed from start to stop.

The same scenario files run in every world (reactask.worlds). Every field, with its type and
default: docs/spec.md, generated from :mod:`reactask.specs.schema` (where the keys allowed here
come from).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from ..core.task import SpecError, TaskSpec


def _format(where: str) -> Any:
    """The mapping at ``where`` in the scenario format (``steps[].when``): the keys it may and
    must hold come from :mod:`reactask.specs.schema`, the one description of the format
    (imported on first use: see :func:`reactask.specs.loader._format`)."""
    from .schema import node

    return node("scenario", where)


def _words(name: str) -> tuple[str, ...]:
    """ACTIONS, PHASES, SEES, MOTIONS: the words of the format, from the schema."""
    if name == "ACTIONS":  # the action keys (one per action)
        return _format("steps[].actions[]").one_of
    if name == "PHASES":
        return _format("steps[].when").field("phase").type.enum
    if name == "SEES":
        return _format("steps[].when.sees").names
    if name == "MOTIONS":
        return _format("").field("motion").type.enum
    raise AttributeError(name)


def __getattr__(name: str) -> tuple[str, ...]:
    # ACTIONS, PHASES, SEES, MOTIONS as module attributes, as they were before the schema
    try:
        return _words(name)
    except AttributeError:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None


@dataclass(frozen=True)
class Trigger:
    """When a step starts: all given conditions must hold at once."""

    agent: str | None = None
    subtask: int | None = None
    phase: str | None = None  # approach / manipulate / leave / wait / idle
    mode: str | None = None  # AM / HM
    time: float | None = None  # absolute sim time
    after: float | None = None  # seconds after the previous step finished
    sees: tuple[tuple[str, Any], ...] = ()  # what the person sees (module docstring)
    reaction: float = 0.0  # s from the conditions holding to the step starting


@dataclass(frozen=True)
class Action:
    kind: str
    arg: Any = None
    speed: float | None = None


@dataclass(frozen=True)
class Step:
    when: Trigger
    actions: tuple[Action, ...]
    patience: float | None = None  # s after the previous step: then ``otherwise`` instead
    otherwise: tuple[Action, ...] = ()


@dataclass(frozen=True)
class Expectation:
    """What the paper says must happen; checked by the scenario tests."""

    cut: tuple[dict, ...] = ()  # [{agent, features, cut_phase, next_subtask?}]
    success: bool = True


@dataclass(frozen=True)
class PaperRowRef:
    """Which switch back to AM of a run is a row of Tables II-IV (``reactask tables``): the
    ``nth`` cut-point of ``agent`` (on ``subtask``, if given); negative counts from the end."""

    row: str
    agent: str
    subtask: int | None = None
    nth: int = 1


@dataclass(frozen=True)
class Scenario:
    name: str
    task: str
    steps: tuple[Step, ...]
    human: str | None = None
    description: str = ""
    paper: str = ""
    speed: float = 0.4  # m/s, the hand's default speed (the peak, with minimum_jerk)
    motion: str = "constant"  # or "minimum_jerk"
    expect: Expectation = field(default_factory=Expectation)
    rows: tuple[PaperRowRef, ...] = ()
    source: str | None = None
    # field path -> line in ``source``, so that a check against the task can name the line
    lines: Mapping[str, int] = field(default_factory=dict, compare=False, repr=False)

    def line(self, path: str) -> int | None:
        """The line of a field path (or of its nearest parent) in the scenario's file."""
        from .loader import nearest_line

        return nearest_line(self.lines, path) if self.lines else None


def _err(path: str, msg: str) -> SpecError:
    return SpecError(path, msg)


def _real(v: Any) -> bool:
    # A number float() converts and a run can use: not a word or a list (float() raises), not
    # 10**400 (an OverflowError: the loader refuses it in a file, not in Python data), not inf
    # or nan (a wait or a move that never ends; nan fails every comparison)
    return (isinstance(v, (int, float)) and not isinstance(v, bool)
            and -sys.float_info.max <= v <= sys.float_info.max)


def _speed(v: Any, path: str) -> float:
    if not (_real(v) and v > 0):
        raise _err(path, f"expected a speed in m/s (a number > 0), got {v!r}")
    return float(v)


def _trigger(v: Any, path: str) -> Trigger:
    if v is None:
        return Trigger(after=0.0)
    if isinstance(v, str):
        # "A1.3 manipulate" or "A1 idle"
        parts = v.split()
        phases = _words("PHASES")
        if len(parts) != 2 or parts[1] not in phases:
            raise _err(path, f"expected 'ROBOT.i PHASE' with PHASE one of {', '.join(phases)}, "
                             f"got {v!r}")
        who = parts[0].split(".")
        sub = int(who[1]) if len(who) == 2 and who[1].isdigit() else None
        if len(who) > 2 or (len(who) == 2 and sub is None):
            raise _err(path, f"expected ROBOT or ROBOT.i before the phase, got {parts[0]!r}")
        return Trigger(agent=who[0], subtask=sub, phase=parts[1])
    if not isinstance(v, dict):
        raise _err(path, f"expected a trigger string or mapping, got {v!r}")
    allowed = _format("steps[].when").keys
    for k in v:
        if k not in allowed:
            raise _err(f"{path}.{k}", f"unknown field {k!r}; expected one of "
                                      f"{', '.join(sorted(allowed))}")
    if "phase" in v and v["phase"] not in _words("PHASES"):
        raise _err(f"{path}.phase", f"expected one of {', '.join(_words('PHASES'))}")
    if "agent" in v and not (isinstance(v["agent"], str) and v["agent"]):
        raise _err(f"{path}.agent", f"expected a robot's name, got {v['agent']!r}")
    if "subtask" in v:
        sub = v["subtask"]
        if isinstance(sub, bool) or not isinstance(sub, int) or sub < 0:
            raise _err(f"{path}.subtask", f"expected a subtask number (0 is the start), got "
                                          f"{sub!r}")
    for k in ("subtask", "phase", "mode"):
        if k in v and "agent" not in v:
            raise _err(f"{path}.{k}", f"{k} needs agent (whose {k})")
    if "mode" in v and v["mode"] not in ("AM", "HM"):
        raise _err(f"{path}.mode", "expected AM or HM")
    for k in ("time", "after", "reaction"):
        if k in v and not (_real(v[k]) and v[k] >= 0):
            raise _err(f"{path}.{k}", f"expected seconds >= 0, got {v[k]!r}")
    kw = dict(v)
    kw["sees"] = _sees(v.get("sees"), f"{path}.sees")
    kw["reaction"] = float(v.get("reaction", 0.0))
    return Trigger(**kw)


def _sees(v: Any, path: str) -> tuple[tuple[str, Any], ...]:
    if v is None:
        return ()
    sees = _words("SEES")
    if not isinstance(v, dict) or not v:
        raise _err(path, f"expected a mapping of {', '.join(sees)}, got {v!r}")
    out = []
    for k, arg in v.items():
        if k not in sees:
            raise _err(f"{path}.{k}", f"unknown sight {k!r}; expected one of {', '.join(sees)}")
        if k in ("gripper_on", "carrying") and not isinstance(arg, str):
            raise _err(f"{path}.{k}", f"expected an object's name, got {arg!r}")
        if k in ("robot_near", "robot_away") and not (_real(arg) and arg > 0):
            raise _err(f"{path}.{k}", f"expected a distance in m (> 0), got {arg!r}")
        if k == "robot_stopped" and arg is not True:
            raise _err(f"{path}.{k}", f"expected true, got {arg!r}")
        out.append((str(k), arg))
    return tuple(out)


def _action(v: Any, path: str) -> Action:
    actions = _words("ACTIONS")
    if isinstance(v, str):
        if v not in ("enter", "release", "exit"):
            raise _err(path, f"unknown action {v!r}; actions are {', '.join(actions)}")
        return Action(v)
    if not isinstance(v, dict) or not v:
        raise _err(path, f"expected an action, got {v!r}")
    speed = v.get("speed")
    keys = [k for k in v if k != "speed"]
    if len(keys) != 1 or keys[0] not in actions:
        raise _err(path, f"expected one action of {', '.join(actions)} (and optionally "
                         f"speed), got {sorted(v)}")
    kind = keys[0]
    arg = v[kind]
    if kind == "wait" and not (_real(arg) and arg >= 0):
        raise _err(f"{path}.wait", f"expected seconds >= 0, got {arg!r}")
    if kind == "move" and not (isinstance(arg, str) or (isinstance(arg, list) and len(arg) == 3
                                                        and all(map(_real, arg)))):
        raise _err(f"{path}.move", f"expected an object, obj.handle, ROBOT.i.target or "
                                   f"[x, y, z], got {arg!r}")
    return Action(kind, arg, _speed(speed, f"{path}.speed") if speed is not None else None)


def scenario_from_data(d: Any, source: str | None = None) -> Scenario:
    if not isinstance(d, dict):
        raise _err("", "a scenario is a mapping with name, task and steps")
    top = _format("")
    allowed = top.keys
    for k in d:
        if k not in allowed:
            raise _err(k, f"unknown field {k!r}; expected one of {', '.join(sorted(allowed))}")
    for k in top.required:
        if k not in d:
            raise _err("", f"missing field {k!r}")
    if d["steps"] is not None and not isinstance(d["steps"], list):
        raise _err("steps", f"expected a list of steps, got {d['steps']!r}")
    for k in ("name", "task"):
        if not isinstance(d[k], str) or not d[k]:
            raise _err(k, f"expected a name, got {d[k]!r}")
    steps = []
    step = _format("steps[]")
    for n, s in enumerate(d["steps"] or [], start=1):
        p = f"steps[{n}]"
        if not isinstance(s, dict) or any(k not in s for k in step.required):
            raise _err(p, "a step is {when: ..., actions: [...]}")
        extra = set(s) - step.keys
        if extra:
            raise _err(f"{p}.{sorted(extra)[0]}", f"unknown field; a step has "
                                                  f"{', '.join(step.names)}")
        for key in ("actions", "otherwise"):
            if (s.get(key) is not None or key == "actions") and not isinstance(s[key], list):
                raise _err(f"{p}.{key}", f"expected a list of actions, got {s[key]!r}")
        acts = tuple(_action(a, f"{p}.actions[{m}]") for m, a in enumerate(s["actions"], 1))
        patience = s.get("patience")
        if patience is not None and not (_real(patience) and patience > 0):
            raise _err(f"{p}.patience", f"expected seconds > 0, got {patience!r}")
        other = tuple(_action(a, f"{p}.otherwise[{m}]")
                      for m, a in enumerate(s.get("otherwise") or (), 1))
        if other and patience is None:
            raise _err(f"{p}.otherwise", "otherwise needs patience (how long to wait)")
        steps.append(Step(_trigger(s.get("when"), f"{p}.when"), acts,
                          float(patience) if patience is not None else None, other))
    motion = d.get("motion", "constant")
    if motion not in _words("MOTIONS"):
        raise _err("motion", f"expected one of {', '.join(_words('MOTIONS'))}, got {motion!r}")
    e = d.get("expect") or {}
    if not isinstance(e, dict):
        raise _err("expect", f"expected {{cut: [...], success: true|false}}, got {e!r}")
    expect_keys = _format("expect")
    extra = set(e) - expect_keys.keys
    if extra:
        raise _err(f"expect.{sorted(extra)[0]}", f"unknown field; expect has "
                                                 f"{', '.join(expect_keys.names)}")
    cut = e.get("cut") or ()
    if not isinstance(cut, (list, tuple)):
        raise _err("expect.cut", f"expected a list of cut-points, got {cut!r}")
    success = e.get("success", True)
    if not isinstance(success, bool):
        raise _err("expect.success", f"expected true or false, got {success!r}")
    expect = Expectation(cut=tuple(cut), success=success)
    return Scenario(name=str(d["name"]), task=str(d["task"]), steps=tuple(steps),
                    human=d.get("human"), description=str(d.get("description", "")),
                    paper=str(d.get("paper", "")), speed=_speed(d.get("speed", 0.4), "speed"),
                    motion=motion, expect=expect, rows=_rows(d.get("rows")), source=source)


def _rows(v: Any) -> tuple[PaperRowRef, ...]:
    if v is None:
        return ()
    if not isinstance(v, dict):
        raise _err("rows", "expected a mapping of table row -> {agent, subtask?, nth?}")
    out = []
    row = _format("rows.*")
    for name, ref in v.items():
        p = f"rows.{name}"
        if not isinstance(ref, dict) or any(k not in ref for k in row.required):
            raise _err(p, "expected {agent, subtask?, nth?}")
        extra = set(ref) - row.keys
        if extra:
            raise _err(f"{p}.{sorted(extra)[0]}", f"unknown field; expected "
                                                  f"{', '.join(row.names)}")
        nth = ref.get("nth", 1)
        if not isinstance(nth, int) or nth == 0:
            raise _err(f"{p}.nth", f"expected a non-zero integer, got {nth!r}")
        sub = ref.get("subtask")
        if sub is not None and not (isinstance(sub, int) and sub >= 1):
            raise _err(f"{p}.subtask", f"expected a subtask number >= 1, got {sub!r}")
        out.append(PaperRowRef(str(name), str(ref["agent"]), sub, nth))
    return tuple(out)


def load_scenario(path: str | Path) -> Scenario:
    """Load a scenario file. Raises :class:`SpecError` (with file and line) on any problem."""
    from dataclasses import replace

    from .loader import read_document

    data, doc = read_document(path, "a scenario needs name, task and steps")
    try:
        return replace(scenario_from_data(data, source=doc.file), lines=dict(doc.lines))
    except SpecError as e:
        raise e.located(doc.file, e.line or doc.line(e.path)) from None


def check_scenario(sc: Scenario, spec: TaskSpec) -> None:
    """Check that a scenario's names exist in the task it runs on (errors name the line)."""
    def fail(path: str, msg: str) -> SpecError:
        return SpecError(path, msg, file=sc.source, line=sc.line(path))

    robots = {r.name: len(r.subtasks) for r in spec.robots}
    objects = {o.name: o for o in spec.objects}
    humans = [h.name for h in spec.humans]
    if sc.human is not None and sc.human not in humans:
        raise fail("human", f"the task has no human {sc.human!r} (it has {humans})")
    for n, st in enumerate(sc.steps, start=1):
        w = st.when
        if w.agent is not None and w.agent not in robots:
            raise fail(f"steps[{n}].when", f"no robot {w.agent!r}; robots are "
                                           f"{', '.join(robots)}")
        if w.subtask is not None and w.agent and not 0 <= w.subtask <= robots[w.agent]:
            raise fail(f"steps[{n}].when", f"{w.agent} has subtasks 1..{robots[w.agent]}")
        for key, arg in w.sees:
            if key in ("gripper_on", "carrying") and arg not in objects:
                raise fail(f"steps[{n}].when.sees.{key}", f"no object {arg!r}; objects are "
                                                          f"{', '.join(objects)}")
        for m, (a, p) in enumerate(
                [(a, f"steps[{n}].actions[{k}]") for k, a in enumerate(st.actions, 1)]
                + [(a, f"steps[{n}].otherwise[{k}]") for k, a in enumerate(st.otherwise, 1)],
                start=1):
            if a.kind in ("grasp", "add") and (not isinstance(a.arg, str)
                                               or a.arg not in objects):
                raise fail(p, f"no object {a.arg!r}; objects are {', '.join(objects)}")
            if a.kind == "add" and objects[a.arg].present:
                raise fail(p, f"{a.arg} is present from the start; only objects with "
                              f"'present: false' can be added")
            if a.kind == "move" and isinstance(a.arg, str):
                try:
                    _check_point(spec, a.arg)
                except SpecError as e:
                    raise fail(p, e.message) from None
    for n, c in enumerate(sc.expect.cut, start=1):
        p = f"expect.cut[{n}]"
        if not isinstance(c, dict) or not set(_format("expect.cut[]").required) <= set(c):
            raise fail(p, "a cut is {agent, subtask?, features: [f1, f2, f3, f4], cut_phase, "
                          "next_subtask?}")
        if not isinstance(c["agent"], str) or c["agent"] not in robots:
            raise fail(f"{p}.agent", f"no robot {c['agent']!r}")
        f = c["features"]
        if not (isinstance(f, list) and len(f) == 4 and all(v in (0, 1) for v in f)):
            raise fail(f"{p}.features", f"expected four 0/1 values, got {f!r}")
        if c["cut_phase"] not in (1, 2, 3):
            raise fail(f"{p}.cut_phase", f"expected 1, 2 or 3, got {c['cut_phase']!r}")
    for ref in sc.rows:
        p = f"rows.{ref.row}"
        if ref.agent not in robots:
            raise fail(f"{p}", f"no robot {ref.agent!r}; robots are {', '.join(robots)}")
        if ref.subtask is not None and ref.subtask > robots[ref.agent]:
            raise fail(f"{p}", f"{ref.agent} has subtasks 1..{robots[ref.agent]}")


def _check_point(spec: TaskSpec, target: str) -> None:
    parts = target.split(".")
    objects = {o.name: o for o in spec.objects}
    if parts[0] in objects:
        if len(parts) == 2 and parts[1] not in objects[parts[0]].handles:
            have = ", ".join(sorted(objects[parts[0]].handles)) or "none"
            raise SpecError("", f"object {parts[0]!r} has no handle {parts[1]!r} (it has: "
                                f"{have})")
        if len(parts) <= 2:
            return
    robots = {r.name: r for r in spec.robots}
    if (len(parts) == 3 and parts[2] == "target" and parts[0] in robots and parts[1].isdigit()
            and 1 <= int(parts[1]) <= len(robots[parts[0]].subtasks)):
        return
    raise SpecError("", f"cannot resolve the point {target!r}: expected an object, obj.handle, "
                        f"ROBOT.i.target or [x, y, z]")


def resolve_point(spec: TaskSpec, target: Any, objects: dict[str, list[float]]) -> list[float]:
    """Where a ``move`` goes, given the current object positions."""
    if isinstance(target, list):
        return [float(v) for v in target]
    parts = str(target).split(".")
    if parts[0] in objects:
        p = objects[parts[0]]
        if len(parts) == 1:
            return list(p)
        o = next(o for o in spec.objects if o.name == parts[0])
        off = o.handles[parts[1]]
        return [p[0] + off[0], p[1] + off[1], p[2] + off[2]]
    if len(parts) == 3 and parts[2] == "target":
        r = next(r for r in spec.robots if r.name == parts[0])
        s = r.subtasks[int(parts[1]) - 1]
        if s.relative_to:
            base = objects[s.relative_to]
            return [base[0] + s.target[0], base[1] + s.target[1], base[2] + s.target[2]]
        return list(s.target)
    raise SpecError("move", f"cannot resolve the point {target!r}")

