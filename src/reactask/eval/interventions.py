"""Randomized human interventions: one drawn scenario per Monte-Carlo episode (issue 4).

:func:`draw_intervention` returns ``(kind, scenario dict)`` — the dict has the shape of the
scenario files (:func:`reactask.specs.scenario.scenario_from_data`). The six kinds follow the
paper's interaction cases (Sec. V.B):

    take_over  while a robot carries subtask i's object, the person takes it from the gripper,
               puts it at that subtask's target and leaves (S-(f), P-(b), A-(a))
    hand_over  while a robot approaches subtask i, the person picks its object up and holds it
               out, still, until the robot has it, then leaves (S-(e), P-(a))
    move_away  while the robots are on later subtasks, the person moves an object that is
               already in place to a free spot on the table (S-(c), A-(c))
    add        the person puts an object declared ``present: false`` on the table (S-(b), S-(d))
    hold       the person holds an object still: one just placed, while the robot leaves
               (S-(g)), or one a robot is coming to fix or hold, in its place (P-(c))
    pass_by    the person's hand passes through the cell without touching anything (10 cm from
               every object, and from every robot's body as it is when the person comes in)

What is random: the kind (uniform over those the task allows), the robot, subtask and phase
at which the person comes in, a delay of 0-1.5 s after it, the object (where there is a
choice), the points (free spots, hold-out points, paths), the durations of holds, the person's
reaction time (0.2-0.6 s), patience (6-15 s) and hand speed (minimum-jerk reaches peaking at
0.5-2.0 m/s, up to ISO 13855's hand speed).

The drawn people react to what a person could see, never to the engine's phase (issue 11): they
come in at a time (when the drawn phase begins in the nominal run, plus the delay) or, for a
take-over, when they see the robot carry the object; a person handing an object over lets go
a reaction time after they see the gripper closed on it, and one whom nobody takes it from
puts it at its target and leaves once their patience runs out. In the MuJoCo world the robots'
timing differs from the kinematic nominal run, so a person coming in at a time may find the
robot in another phase than the drawn one: the episode is then what it is (the metrics see it),
not the kind it is labelled.

Draws are checked against the task's nominal run (no person, kinematic world, which is the
same for every method, and which every episode follows exactly until the person comes in):
the world as it is at the moment the person enters decides whether a draw is the kind it
claims (a take-over needs the object in the gripper then, a hand-over needs it still on the
table, a moved object must be in place and carry nothing, a free spot must be free). A draw
that is not is drawn again — rejection sampling, so the draws are uniform over the valid ones;
nothing looks at how an episode turns out.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from itertools import pairwise
from typing import Any

import numpy as np

from ..core.task import Pattern, TaskSpec
from ..worlds.bodies import arm_body, segment_distance

KINDS = ("take_over", "hand_over", "move_away", "add", "hold", "pass_by")

MAX_DELAY = 1.5  # s after the trigger before the person comes in
REACTION = (0.2, 0.6)  # s: a person's reaction time to what they see
PATIENCE = (6.0, 15.0)  # s a person holds an object out before putting it down
# m/s: the peak of a reach's minimum-jerk profile, up to ISO 13855's hand speed (2.0 m/s)
PEAK_SPEED = (0.5, 2.0)
CHECK_WINDOW = 10  # ticks after the person enters over which a draw's conditions must hold
SPOT_MARGIN = 0.03  # m of free table between a placed object and anything else
PATH_CLEARANCE = 0.10  # m from a passing hand to any object or end effector
TRIES = 400

Vec = tuple[float, float, float]


# -- the nominal run -------------------------------------------------------------------------


@dataclass(frozen=True)
class Frame:
    """The world at one tick of the nominal run."""

    t: float
    robots: dict[str, tuple[int | None, str]]  # robot -> (subtask, phase label)
    held: dict[str, str | None]  # robot -> object in its gripper
    ee: dict[str, Vec]
    objects: dict[str, Vec | None]


class Nominal:
    """The task run without a person, tick by tick, and when each (robot, subtask, phase)
    first starts."""

    def __init__(self, spec: TaskSpec, max_time: float = 240.0) -> None:
        from ..core.engine import Engine
        from ..worlds.kinematic import KinematicWorld
        from .runner import run_episode

        world = KinematicWorld(spec, None)
        frames: list[Frame] = []

        def on_tick(t: float, tick: Any) -> None:
            frames.append(Frame(
                t=t,
                robots={d.agent: (d.subtask, d.phase_label) for d in tick.decisions},
                held={r: (h[0] if h is not None else None) for r, h in world.held.items()},
                ee={r: tuple(p) for r, p in world.ee.items()},
                objects={o: (tuple(p) if p is not None else None)
                         for o, p in world.objects.items()}))

        result = run_episode(spec, None, world=world, engine=Engine(spec), max_time=max_time,
                             on_tick=on_tick)
        self.spec = spec
        self.success = result.success
        self.frames = frames
        self.first: dict[tuple[str, int, str], int] = {}
        for n, f in enumerate(frames):
            for r, (i, label) in f.robots.items():
                if i is not None and i >= 1:
                    self.first.setdefault((r, i, label), n)

    def triggers(self, phases: tuple[str, ...] = ("approach", "manipulate", "leave"),
                 ok: Callable[[str, int], bool] | None = None) -> list[tuple[str, int, str]]:
        """The (robot, subtask, phase) triggers that fire in the nominal run, in a fixed order."""
        return sorted(k for k in self.first if k[2] in phases and (ok is None or ok(k[0], k[1])))

    def enter_frame(self, trigger: tuple[str, int, str], delay: float) -> int | None:
        """The tick at which a person who waits ``delay`` s after ``trigger`` comes in."""
        n = self.first[trigger]
        t = self.frames[n].t + delay - 1e-9
        while n < len(self.frames) and self.frames[n].t < t:
            n += 1
        return n if n + CHECK_WINDOW < len(self.frames) else None

    def window(self, n: int) -> list[Frame]:
        return self.frames[n:n + CHECK_WINDOW + 1]


_NOMINAL: dict[int, tuple[TaskSpec, Nominal]] = {}


def nominal(spec: TaskSpec) -> Nominal:
    """The nominal run of ``spec`` (computed once per spec object and process)."""
    hit = _NOMINAL.get(id(spec))
    if hit is None or hit[0] is not spec:
        if len(_NOMINAL) > 16:
            _NOMINAL.clear()
        hit = (spec, Nominal(spec))
        _NOMINAL[id(spec)] = hit
    return hit[1]


# -- geometry of the task --------------------------------------------------------------------


class Geometry:
    """Where things are and may go: the table, the work area, each arm's reach."""

    def __init__(self, spec: TaskSpec) -> None:
        self.spec = spec
        self.obj = {o.name: o for o in spec.objects}
        self.robot = {r.name: r for r in spec.robots}
        ws = spec.workspace or {}
        table = ws.get("table") or {}
        c = table.get("center", (0.0, 0.1, -0.02))
        s = table.get("size", (1.0, 0.8, 0.04))
        m = 0.05
        self.table = (c[0] - s[0] / 2 + m, c[0] + s[0] / 2 - m,
                      c[1] - s[1] / 2 + m, c[1] + s[1] / 2 - m)
        self.fixtures = [(tuple(f["position"]), tuple(f["size"]))
                         for f in dict(ws.get("fixtures") or {}).values()]
        pts: list[tuple[float, float]] = []
        for o in spec.objects:
            pts.append((o.position[0], o.position[1]))
        for r in spec.robots:
            for st in r.subtasks:
                if not st.relative_to:
                    pts.append((st.target[0], st.target[1]))
        for p, _ in self.fixtures:
            pts.append((p[0], p[1]))
        xs, ys = [p[0] for p in pts], [p[1] for p in pts]
        e = 0.04
        self.area = (max(min(xs) - e, self.table[0]), min(max(xs) + e, self.table[1]),
                     max(min(ys) - e, self.table[2]), min(max(ys) + e, self.table[3]))
        # Each arm's reach, as the ring (around its base, in the table plane) that holds every
        # point its own subtasks take it to.
        self.reach: dict[str, tuple[float, float]] = {}
        for r in spec.robots:
            base = r.base or r.home
            ds = []
            for st in r.subtasks:
                off = self.handle(st.object, st.handle)
                if st.pattern is Pattern.PICK_AND_PLACE:  # picked where it lies at the start
                    o = self.obj[st.object].position
                    ds.append(math.hypot(o[0] + off[0] - base[0], o[1] + off[1] - base[1]))
                if not st.relative_to:
                    ds.append(math.hypot(st.target[0] + off[0] - base[0],
                                         st.target[1] + off[1] - base[1]))
            self.reach[r.name] = (min(ds) - 0.03, max(ds) + 0.02)

    def handle(self, obj: str, handle: str | None) -> Vec:
        return tuple(self.obj[obj].handles[handle]) if handle else (0.0, 0.0, 0.0)

    def in_reach(self, robot: str, p: Vec) -> bool:
        r = self.robot[robot]
        base = r.base or r.home
        lo, hi = self.reach[robot]
        return lo <= math.hypot(p[0] - base[0], p[1] - base[1]) <= hi

    def pickers(self, obj: str) -> list[tuple[str, Vec]]:
        """(robot, grasp offset) of every pick-and-place of ``obj``: who must reach it."""
        return [(r.name, self.handle(obj, st.handle)) for r in self.spec.robots
                for st in r.subtasks if st.object == obj and st.pattern is Pattern.PICK_AND_PLACE]

    def target(self, robot: str, i: int, objects: dict[str, Vec | None]) -> Vec | None:
        st = self.robot[robot].subtasks[i - 1]
        if st.relative_to:
            b = objects.get(st.relative_to)
            if b is None:
                return None
            return (b[0] + st.target[0], b[1] + st.target[1], b[2] + st.target[2])
        return tuple(st.target)

    def half(self, obj: str) -> Vec:
        s = self.obj[obj].size
        return (s[0] / 2, s[1] / 2, s[2] / 2)

    def covered(self, obj: str, objects: dict[str, Vec | None]) -> bool:
        """Whether another object rests on (or straddles) ``obj``: moving it would move that."""
        p, h = objects[obj], self.half(obj)
        for q, pq in objects.items():
            if q == obj or pq is None:
                continue
            hq = self.half(q)
            if (abs(pq[0] - p[0]) < h[0] + hq[0] - 1e-3 and abs(pq[1] - p[1]) < h[1] + hq[1] - 1e-3
                    and pq[2] > p[2] + 1e-3):
                return True
        return False

    def footprint_free(self, obj: str, xy: tuple[float, float], objects: dict[str, Vec | None],
                       extra: list[tuple[Vec, Vec]] = ()) -> bool:
        """Whether ``obj`` set down at ``xy`` keeps ``SPOT_MARGIN`` from every other object,
        every subtask's target (its own too: a spot away from where it belongs) and fixture."""
        h = self.half(obj)
        boxes: list[tuple[Vec, Vec]] = list(extra)
        for q, pq in objects.items():
            if q != obj and pq is not None:
                boxes.append((pq, self.half(q)))
        for r in self.spec.robots:
            for i, st in enumerate(r.subtasks, start=1):
                tg = self.target(r.name, i, objects)
                if tg is not None:
                    boxes.append((tg, self.half(st.object)))
        for p, s in self.fixtures:
            boxes.append((p, (s[0] / 2, s[1] / 2, s[2] / 2)))
        x0, x1, y0, y1 = self.table
        if not (x0 + h[0] <= xy[0] <= x1 - h[0] and y0 + h[1] <= xy[1] <= y1 - h[1]):
            return False
        for p, hq in boxes:
            if (abs(xy[0] - p[0]) < h[0] + hq[0] + SPOT_MARGIN
                    and abs(xy[1] - p[1]) < h[1] + hq[1] + SPOT_MARGIN):
                return False
        return True

    def reachable_by_pickers(self, obj: str, p: Vec) -> bool:
        return all(self.in_reach(r, (p[0] + off[0], p[1] + off[1], p[2]))
                   for r, off in self.pickers(obj))


def _seg_dist(p: Vec, a: Vec, b: Vec) -> float:
    ab = [b[i] - a[i] for i in range(3)]
    n = sum(v * v for v in ab)
    s = 0.0 if n == 0 else max(0.0, min(1.0, sum((p[i] - a[i]) * ab[i] for i in range(3)) / n))
    return math.dist(p, [a[i] + s * ab[i] for i in range(3)])


def _r(v: float) -> float:
    return round(float(v), 4)


def _pt(p) -> list[float]:
    return [_r(v) for v in p]


# -- the kinds -------------------------------------------------------------------------------


class _Draw:
    def __init__(self, spec: TaskSpec, rng: np.random.Generator) -> None:
        self.spec = spec
        self.rng = rng
        self.nom = nominal(spec)
        self.geo = Geometry(spec)
        self.sub = {r.name: r.subtasks for r in spec.robots}
        self.human = spec.humans[0]

    def u(self, lo: float, hi: float) -> float:
        return float(self.rng.uniform(lo, hi))

    def pick(self, seq):
        return seq[int(self.rng.integers(len(seq)))]

    def st(self, robot: str, i: int):
        return self.sub[robot][i - 1]

    def trigger(self, triggers) -> tuple[tuple[str, int, str], float, int] | None:
        """A trigger, a delay and the tick at which the person then comes in."""
        if not triggers:
            return None
        trig = self.pick(triggers)
        delay = round(self.u(0.0, MAX_DELAY), 2)
        n = self.nom.enter_frame(trig, delay)
        return None if n is None else (trig, delay, n)

    def when(self, trig: tuple[str, int, str], delay: float) -> dict:
        """The person comes in at a time: ``delay`` after ``trig`` began in the nominal run
        (where every episode is until the person comes in), not on the engine's phase."""
        return {"time": round(self.nom.frames[self.nom.first[trig]].t + delay, 2)}

    def reaction(self) -> float:
        """A person's reaction time to what they see, s."""
        return round(self.u(*REACTION), 2)

    def completed(self, f: Frame, robot: str, i: int) -> bool:
        """Subtask i of ``robot`` has been manipulated in the nominal run by frame ``f``."""
        cur, label = f.robots[robot]
        if cur is None:
            return True  # done with everything
        return cur > i or (cur == i and label == "leave")

    # take_over: the object is in a gripper when the person comes in
    def take_over(self):
        trigs = self.nom.triggers(("manipulate",),
                                  lambda r, i: self.st(r, i).pattern is Pattern.PICK_AND_PLACE)
        got = self.trigger(trigs)
        if got is None:
            return None
        (r, i, _), delay, n = got
        obj = self.st(r, i).object
        if not all(f.robots[r] == (i, "manipulate") and f.held[r] == obj
                   for f in self.nom.window(n)):
            return None
        w = round(self.u(1.0, 2.5), 2)
        w2 = round(self.u(0.0, 1.0), 2)
        return {
            "description": f"takes {obj} from {r} while it carries it (S{i}, {delay:g} s in), "
                           f"holds it {w:g} s, puts it at {r}.{i}.target and leaves",
            "steps": [
                # In as soon as they see the robot carry it (and have reacted, and decided).
                {"when": {"sees": {"carrying": obj}, "reaction": (rt := self.reaction())},
                 "actions": [{"wait": round(max(0.0, delay - rt), 2)}, "enter", {"move": obj},
                             {"grasp": obj}, {"wait": w}]},
                {"actions": [{"move": f"{r}.{i}.target"}, "release", {"wait": w2}, "exit"]},
            ]}

    # hand_over: the object still on the table while the robot comes for it
    def hand_over(self):
        trigs = self.nom.triggers(("approach",),
                                  lambda r, i: self.st(r, i).pattern is Pattern.PICK_AND_PLACE)
        got = self.trigger(trigs)
        if got is None:
            return None
        (r, i, _), delay, n = got
        st = self.st(r, i)
        obj = st.object
        win = self.nom.window(n)
        if not all(f.robots[r][0] == i and f.robots[r][1] in ("approach", "wait")
                   and obj not in f.held.values() for f in win):
            return None
        objs = win[-1].objects
        p0 = objs[obj]
        if p0 is None or self.geo.covered(obj, objs):
            return None
        tg = self.geo.target(r, i, objs)
        if tg is None:
            return None
        # Held out on the way to where it goes, higher than it lies (S-(e): 12 cm up, halfway
        # to its target; P-(a): 11 cm up, most of the way).
        f = self.u(0.2, 0.8)
        p = (p0[0] + f * (tg[0] - p0[0]) + self.u(-0.03, 0.03),
             p0[1] + f * (tg[1] - p0[1]) + self.u(-0.03, 0.03),
             max(p0[2], tg[2]) + self.u(0.06, 0.14))
        off = self.geo.handle(obj, st.handle)
        if not self.geo.in_reach(r, (p[0] + off[0], p[1] + off[1], p[2])):
            return None
        x0, x1, y0, y1 = self.geo.area
        if not (x0 <= p[0] <= x1 and y0 <= p[1] <= y1):
            return None
        h = self.geo.half(obj)
        for q, pq in objs.items():
            if q == obj or pq is None:
                continue
            hq = self.geo.half(q)
            if (math.dist(p, pq) < self.spec.tolerances.contact + 0.02
                    or all(abs(p[k] - pq[k]) < h[k] + hq[k] + 0.02 for k in range(3))):
                return None
        return {
            "description": f"hands {obj} over to {r} as it approaches it (S{i}, {delay:g} s "
                           f"in): holds it out at {_pt(p)} until {r} has it, then leaves",
            "steps": [
                {"when": self.when(got[0], delay),
                 "actions": ["enter", {"move": obj}, {"grasp": obj},
                             {"move": _pt(p)}]},
                # Let go once they see the gripper closed on it, after their reaction time; if
                # nobody comes for it, put it where it goes and leave.
                {"when": {"sees": {"gripper_on": obj}, "reaction": self.reaction()},
                 "actions": ["release", "exit"],
                 "patience": round(self.u(*PATIENCE), 1),
                 "otherwise": [{"move": f"{r}.{i}.target"}, "release", "exit"]},
            ]}

    def placed(self, f: Frame, obj: str) -> bool:
        """In place and left alone: at the target of a subtask already manipulated, no robot
        busy with it or holding it, nothing resting on it."""
        p = f.objects.get(obj)
        if p is None or obj in f.held.values():
            return False
        for r, (cur, _) in f.robots.items():
            if cur is not None and cur >= 1 and self.st(r, cur).object == obj:
                return False
        ok = False
        for r in self.spec.robots:
            for i, st in enumerate(r.subtasks, start=1):
                if st.object == obj and self.completed(f, r.name, i):
                    tg = self.geo.target(r.name, i, f.objects)
                    if tg is not None and math.dist(p, tg) <= self.spec.tolerances.target:
                        ok = True
        return ok and not self.geo.covered(obj, f.objects) and self.bases_still(f, obj)

    def bases_still(self, f: Frame, obj: str) -> bool:
        """Whether the objects that ``obj``'s targets are relative to (YL, YR on the bar) are
        where they were when ``obj`` was first placed. Once the bar is on its frame, a block
        taken off it cannot be put back by a subtask that threads it on the bar where it was
        laid: such a move is not one the robots could be asked to undo. (A placement given in
        the base's frame can: then always True.)"""
        bases = {st.relative_to for r in self.spec.robots for st in r.subtasks
                 if st.object == obj and st.relative_to}
        if not bases:
            return True
        if any(st.object == obj and st.relative_to and st.pattern.grasps
               for r in self.spec.robots for st in r.subtasks):
            return True  # a placement in the base's frame puts it back wherever the base is
        first = min((self.nom.first.get((r.name, i, "leave"), math.inf)
                     for r in self.spec.robots for i, st in enumerate(r.subtasks, start=1)
                     if st.object == obj and not st.relative_to), default=math.inf)
        if first == math.inf:
            return False
        then = self.nom.frames[first].objects
        for b in bases:
            if (f.objects.get(b) is None or then.get(b) is None
                    or math.dist(f.objects[b], then[b]) > self.spec.tolerances.target):
                return False
        return True

    def free_spot(self, obj: str, objects, near: tuple[float, float, float] | None = None,
                  extra=()) -> Vec | None:
        """A random spot on the table for ``obj``, free, within the reach of every arm that
        picks it, ``near`` (x, y, radius) if given, else anywhere in the work area."""
        z = self.geo.obj[obj].position[2]  # its resting height on the table
        x0, x1, y0, y1 = self.geo.area
        cur = objects.get(obj)
        for _ in range(50):
            if near is not None:
                xy = (near[0] + self.u(-near[2], near[2]), near[1] + self.u(-near[2], near[2]))
            else:
                xy = (self.u(x0, x1), self.u(y0, y1))
            p = (xy[0], xy[1], z)
            if cur is not None and math.hypot(xy[0] - cur[0], xy[1] - cur[1]) < 0.08:
                continue
            if (self.geo.footprint_free(obj, xy, objects, list(extra))
                    and self.geo.reachable_by_pickers(obj, p)):
                return p
        return None

    # move_away: an object in place, moved to a free spot
    def move_away(self):
        got = self.trigger(self.nom.triggers())
        if got is None:
            return None
        trig, delay, n = got
        win = self.nom.window(n)
        cands = [o.name for o in self.spec.objects if all(self.placed(f, o.name) for f in win)]
        if not cands:
            return None
        obj = self.pick(cands)
        objs = win[-1].objects
        spot = self.free_spot(obj, objs)
        if spot is None:
            return None
        p = objs[obj]
        lift = self.u(0.04, 0.08)
        return {
            "description": f"moves {obj}, in place, to {_pt(spot)} while {trig[0]} is in S{trig[1]}"
                           f" {trig[2]} ({delay:g} s in), and leaves",
            "steps": [
                {"when": self.when(trig, delay),
                 "actions": ["enter", {"move": obj}, {"grasp": obj},
                             {"move": _pt((p[0], p[1], p[2] + lift))},
                             {"move": _pt((spot[0], spot[1], spot[2] + lift))},
                             {"move": _pt(spot)}, "release", "exit"]},
            ]}

    # add: objects declared present: false, in order (a later one may rest on an earlier one)
    def add(self):
        optional = [o.name for o in self.spec.objects if not o.present]
        if not optional:
            return None
        got = self.trigger(self.nom.triggers())
        if got is None:
            return None
        trig, delay, n = got
        objs = dict(self.nom.window(n)[-1].objects)
        count = int(self.rng.integers(1, len(optional) + 1))
        acts: list[Any] = ["enter"]
        extra: list[tuple[Vec, Vec]] = []
        names = []
        for obj in optional[:count]:
            decl = self.geo.obj[obj].position
            spot = self.free_spot(obj, objs, near=(decl[0], decl[1], 0.05), extra=extra)
            if spot is None:
                return None
            lift = self.u(0.06, 0.10)
            acts += [{"move": _pt((spot[0], spot[1], spot[2] + lift))}, {"add": obj},
                     {"move": _pt(spot)}, "release"]
            extra.append((spot, self.geo.half(obj)))
            names.append(f"{obj} at {_pt(spot)}")
        acts.append("exit")
        return {
            "description": f"adds {', '.join(names)} while {trig[0]} is in S{trig[1]} {trig[2]} "
                           f"({delay:g} s in), and leaves",
            "steps": [{"when": self.when(trig, delay), "actions": acts}]}

    # hold: a placed object while the robot leaves it, or in a robot's place where it is to
    # fix or hold it
    def hold(self):
        def ok(r: str, i: int) -> bool:
            return self.st(r, i).pattern in (Pattern.PICK_AND_PLACE, Pattern.FIX, Pattern.HOLD)

        trigs = [t for t in self.nom.triggers(("approach", "leave"), ok)
                 if (t[2] == "leave") == (self.st(t[0], t[1]).pattern is Pattern.PICK_AND_PLACE)]
        got = self.trigger(trigs)
        if got is None:
            return None
        (r, i, phase), delay, n = got
        st = self.st(r, i)
        obj = st.object
        win = self.nom.window(n)
        for f in win:
            p, tg = f.objects.get(obj), self.geo.target(r, i, f.objects)
            if p is None or tg is None or math.dist(p, tg) > self.spec.tolerances.target:
                return None
            if f.robots[r][0] != i:
                return None
            if phase == "leave" and obj in f.held.values():
                return None
        w = round(self.u(1.0, 3.0), 2)
        if phase == "leave":
            where, how = obj, f"holds {obj}, just placed, while {r} leaves it (S{i})"
        else:
            where = f"{obj}.{st.handle}" if st.handle else obj
            how = f"holds {where} where {r} is coming to {st.pattern.value} it (S{i})"
        return {
            "description": f"{how}, {delay:g} s in, for {w:g} s, and leaves",
            "steps": [
                {"when": self.when(got[0], delay),
                 "actions": ["enter", {"move": where}, {"wait": w}, "exit"]},
            ]}

    # pass_by: through the cell, touching nothing
    def pass_by(self):
        got = self.trigger(self.nom.triggers())
        if got is None:
            return None
        trig, delay, n = got
        win = self.nom.window(n)
        keep: list[Vec] = []
        arms = []  # the robots' bodies as the person finds them (reactask.worlds.bodies)
        for f in win:
            for o, p in f.objects.items():
                if p is None:
                    continue
                keep.append(p)
                for off in self.geo.obj[o].handles.values():
                    keep.append((p[0] + off[0], p[1] + off[1], p[2] + off[2]))
            keep.extend(f.ee.values())
            for r, ee in f.ee.items():
                arms.append(arm_body(self.geo.robot[r].base, ee))
        x0, x1, y0, y1 = self.geo.area
        start = tuple(self.human.start or (0.0, 0.8, 0.25))
        k = int(self.rng.integers(1, 4))
        pts = [(self.u(x0, x1), self.u(y0, y1), self.u(0.12, 0.30)) for _ in range(k)]
        path = [start, *pts, start]
        for a, b in pairwise(path):
            if any(_seg_dist(q, a, b) < PATH_CLEARANCE for q in keep):
                return None
            if any(segment_distance(a, b, ca, cb) - cr < PATH_CLEARANCE
                   for body in arms for ca, cb, cr in zip(body.a, body.b, body.r)):
                return None
        return {
            "description": f"passes through the cell via {[_pt(p) for p in pts]} while "
                           f"{trig[0]} is in S{trig[1]} {trig[2]} ({delay:g} s in)",
            "steps": [
                {"when": self.when(trig, delay),
                 "actions": ["enter", *[{"move": _pt(p)} for p in pts],
                             "exit"]},
            ]}


def kinds_for(spec: TaskSpec) -> tuple[str, ...]:
    """The kinds a task allows (``add`` needs an object declared ``present: false``)."""
    return tuple(k for k in KINDS if k != "add" or any(not o.present for o in spec.objects))


def draw_intervention(spec: TaskSpec, rng: np.random.Generator,
                      kind: str | None = None) -> tuple[str, dict]:
    """One random intervention for ``spec``: ``(kind, scenario dict)``. The kind is uniform
    over :func:`kinds_for` unless given; the same generator state gives the same draw.

    A kind that finds no valid draw in ``TRIES`` tries (a user's task may have no object that
    can be moved away, say) gives way to another kind drawn from those left; only when none is
    left, or a given ``kind`` cannot be drawn, is it an error (ValueError)."""
    d = _Draw(spec, rng)
    allowed = list(kinds_for(spec))
    if kind is not None and kind not in allowed:
        raise ValueError(f"task {spec.name!r} allows the kinds {', '.join(allowed)}, not "
                         f"{kind!r}")
    left = [kind] if kind is not None else allowed
    tried: list[str] = []
    while left:
        k = left[int(rng.integers(len(left)))] if kind is None else kind
        for _ in range(TRIES):
            got = getattr(d, k)()
            if got is not None:
                sc = {"name": f"mc-{k}", "task": spec.name, "human": spec.humans[0].name,
                      "description": got["description"], "steps": got["steps"],
                      "motion": "minimum_jerk", "speed": round(d.u(*PEAK_SPEED), 2)}
                return k, sc
        tried.append(k)
        left = [x for x in left if x != k]
    raise ValueError(f"no valid intervention of the kinds {', '.join(tried)} could be drawn for "
                     f"task {spec.name!r} in {TRIES} tries each")
