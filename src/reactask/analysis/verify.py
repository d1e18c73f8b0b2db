"""A static verifier of a task spec: deadlocks, zone overlaps and phases that never run.

:func:`verify` explores, breadth first, the spec's *abstract* state space: every robot's place
in its sequence (the start gate, subtask i in phase approach / manipulate / leave, between
subtasks, done), where each robot's end effector is (at home, at one of the spec's engage points,
in transit), where each object is (at its start, at one of its targets, moving in a gripper or
under a finger, in a person's hand, elsewhere on the table, absent until a person adds it), and
the few counters of the engine that decide what happens next (which subtasks are completed, in
which order they were activated, Eq. 8's latest target of each object, the redos the stall has
already asked for). From each state it takes every event that can come next:

* a robot's motion: it reaches its phase's point (an engage point or its home), or brings the
  object toward its target, or carries it back (a withdraw); with ``transit``, leaving a point
  and arriving at the next one are two events (conditions such as ``far(A2, A2.1)`` become
  true before ``at_home(A2.1)`` does);
* the engine's stall (``Engine._stall`` / ``_unblock``): when no robot can move and every robot
  waits on r̄ (or outside a zone) or is done, with nobody in the cell, the redo rule of
  paper-notes N22 gives a free robot a finished subtask to do again; when none applies the task
  is *blocked*: a **deadlock** finding;
* a person's intervention, of the kinds the Monte-Carlo draws (``reactask.eval.interventions``:
  take over, hand over, move away, add, hold, pass by), at most ``interventions`` of them per
  trace (the Monte-Carlo draws exactly one per episode; an add may add several objects). Adding
  an object the spec declares ``present: false`` is part of the nominal flow and, by default,
  not counted;
* while a person is still in the cell (after an act, ``linger``): the robots work on, a robot
  that waits may be stopped by h_e (Eq. 10: ``Engine._contributing`` reads any change of the
  features of its r̄^{i2} as the person's contribution, also a partner's motion, except a
  robot's way to or from its home, N25) and comes back
  with a cut-point, and the person leaves (every robot's cut-point).

After every event the robots' logic is settled exactly as ``Engine._progress`` does it (phases
whose completion already holds are passed within one step), and after a person moved, every robot
goes through ``Engine._cut_point`` (Ω_H of the spec's ``reaction`` matrix, f1..f4, N3/N5/N22's
exceptions). The phase logic, Eq. (8)'s choice of the next subtask (``_choose``, ``_pending``,
``_silenced`` with N17's ``_beyond``), ``_awaited``, ``_awaited_again`` and ``_engaged`` are
transcriptions of the engine's, function for function; the collaboration vectors are the spec's
own expressions (:mod:`reactask.core.expr`), evaluated on the abstract state:

* ``at_target(R.i)``: the object of R's subtask i is at that subtask's target (subtasks whose
  targets coincide within ``tolerances.target``, a place and a fix of the same part, share it;
  a target given ``relative_to`` another object stays met when that object moves: the blocks
  ride on the bar, as in the kinematic world);
* ``at_home(R.i)``: R's end effector is at that subtask's home;
* ``near(R, P)``: R's end effector is at an engage point within ``tolerances.engage`` of P (on
  the same object: the offsets of the spec's handles decide); ``near(H, P)``: the person's hand
  is at a point within ``tolerances.contact`` of P (of the object's box, for a whole object);
* ``touched(P)`` / ``c(R, i)``: some agent other than the robot evaluating is near P / R.i's
  engage point (a two-arm carry is one object held by two robots, each at its own handle);
* ``r(R, i, j)``: as the model defines it from the three above.

What is abstracted away, and why a finding still means something:

* *Continuous geometry.* Positions are the spec's named points, nothing between them: a robot
  is at an engage point, at a home or in transit; an object at its start, at a target, or
  "elsewhere" (a person's free spot, taken to be outside every other arm's zone and far from
  every target, as the Monte-Carlo's free spots are meant to be). Two points of different
  objects are never near each other. A robot's motion always arrives (no reach limits, no
  collisions, no grasp that slips); what a robot waits for is decided by the same Boolean
  conditions as in the engine, so a state in which every robot waits on a condition only
  another waiting robot could make true is a deadlock of the spec's conditions, whatever the
  distances are.
* *Timing.* Every order of the robots' motions is explored (the engine's cut-point order of
  N11, ``cut-point-order``, is left out: it only delays a robot behind a moving one). So a
  deadlock found is one that *some* timing reaches (the real one may never), and a flow that
  completes in every order cannot be stopped by its conditions in any. The stall fires only
  once no robot can move at all (the engine fires it after ``trigger.stall_release``, also
  with a done robot still driving home).
* *What is not a wait.* A livelock of geometry (a push that chatters between approach and
  manipulate because the object lies where no push along its axis can bring it) is not in
  the model: a motion always arrives.
* *Physics.* Nothing falls or springs back; an object moves only with a gripper, a finger in
  its manipulate phase, or a person's hand (the kinematic world's rules).
* *The mode trigger.* A person's act is one event (everybody stops, the person acts) followed
  by the cut-point of every robot; a person who stays (holding an object out, holding one in
  place, or standing still after the act) is a state of its own that the robots work around (the
  hand-over exception: a gripper may come to the object in the hand; no robot is sent onto a
  hand otherwise), and the person's leaving is another event with its cut-points. The hand
  touches only the object it is at (a hand on c2 is not near c3 beside it). h_e may stop any
  robot that waits in a phase whose r̄^{i2} exists while another robot moves and can change a
  feature it watches (a contact, a nearness, its object): when it really fires depends on
  rates of change, which are timing. Speed and separation monitoring is not modelled beyond
  "no robot is sent onto a hand". This is what made the Monte-Carlo's blocked redos of packing
  reachable before N25: a robot held in HM by h_e missed the moment its partner passed its home
  (``at_home`` is true only while the partner is there), and waited for it for ever.
* *Geometry the engine's rules read* (N17's ``_beyond``, zones, "covered" objects) is computed
  from the spec's coordinates where a location has them (starts, targets, homes, engage points)
  and chosen otherwise as the docstrings of those functions say.

Where the abstraction has to choose, it does what the engine does; each such place names the
engine function it transcribes. The module does no I/O: it reads only the spec it is given.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Any, Callable

import networkx as nx  # type: ignore[import-untyped]

from ..core import expr as E
from ..core.geometry import box_distance, in_aabb, push_reaches, segment_hits_aabb
from ..core.model import ENGAGE_HYSTERESIS, TaskModel, rotate
from ..core.monitor import environmental_features
from ..core.task import CollabTerm, Pattern, TaskSpec

__all__ = ["KINDS", "Finding", "VerifyReport", "Replayed", "replay", "verify"]

KINDS = ("take_over", "hand_over", "move_away", "add", "hold", "pass_by")
"""The intervention kinds of ``reactask.eval.interventions.KINDS`` (the same names; the analysis
layer may not import the evaluation's)."""

PHASES = ("approach", "manipulate", "leave")

# Object locations; a target group is an index >= 0.
ABSENT, START, AWAY, MOVING, PERSON = -1, -2, -3, -4, -5
# Robot locations: a key (engage point) index >= 0, a home h as -1 - h, or in transit.
TRANSIT = -(10 ** 6)
NOBODY = -1  # the person's hand point when nobody is in the cell


# -- the report --------------------------------------------------------------------------------


@dataclass(frozen=True)
class Finding:
    """One thing the verifier found.

    kind: ``deadlock`` (a reachable state where not every robot is done and none can go on,
        the engine's redo rule included), ``zone-overlap`` (two robots' zones intersect, and the
        state in which both work inside the intersection) or ``unreachable-phase``.
    message: what it is, in a sentence or two.
    trace: the shortest sequence of events from the initial state to the state found (empty:
        the initial state itself); each event is followed by the phase changes it caused.
    robots: the robots concerned (for a deadlock, those in the wait-for cycle).
    conditions: the waits (robot, where, the r̄ expression and what it refers to).
    state: the state found, one line per robot, object and person.
    """

    kind: str
    message: str
    trace: tuple[str, ...] = ()
    robots: tuple[str, ...] = ()
    conditions: tuple[str, ...] = ()
    state: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "message": self.message, "trace": list(self.trace),
                "robots": list(self.robots), "conditions": list(self.conditions),
                "state": list(self.state)}


@dataclass(frozen=True)
class VerifyReport:
    """The result of :func:`verify`: the task, how many abstract states were explored (and
    whether ``max_states`` cut the exploration short), and the findings."""

    task: str
    states: int
    truncated: bool
    findings: tuple[Finding, ...]
    interventions: int = 1
    max_states: int = 200_000
    transitions: int = 0
    kinds: tuple[str, ...] = ()

    def ok(self) -> bool:
        """No finding, and the whole abstract state space explored (a truncated exploration
        proves nothing about the states it did not reach)."""
        return not self.findings and not self.truncated

    def by_kind(self, kind: str) -> tuple[Finding, ...]:
        return tuple(f for f in self.findings if f.kind == kind)

    def to_dict(self) -> dict[str, Any]:
        """JSON-able (``reactask verify --json``)."""
        return {"task": self.task, "ok": self.ok(), "states": self.states,
                "transitions": self.transitions, "truncated": self.truncated,
                "interventions": self.interventions, "max_states": self.max_states,
                "kinds": list(self.kinds),
                "findings": [f.to_dict() for f in self.findings]}


@dataclass(frozen=True)
class Replayed:
    """Where :func:`replay` ends: the state's description and whether it is a deadlock."""

    state: tuple[str, ...]
    deadlock: bool
    done: bool


# -- the compiled spec -------------------------------------------------------------------------


def _watched(e) -> bool:
    """Does h_e watch a feature of this r̄ (TaskModel._robot_only, paper-notes N25): one a
    person could change, not only a robot's way to or from its home?"""
    return any(c.name not in ("at_home", "away_from_home")
               and not (c.name == "r" and c.args[2] == "3") for c, _ in E.calls(e))


@dataclass(frozen=True)
class _Term:
    fn: Callable[["_Dyn", int], bool]  # r̄: True holds the phase (Eq. 6)
    text: str
    until: bool
    refs: frozenset  # (robot index, i) it refers to (TaskModel's rbar_refs / start_refs)
    # h_e watches one of its features: one a person could change, not only a robot's way to
    # or from its home (TaskModel._robot_only, N25)
    watched: bool = True

    def show(self) -> str:
        return f"{'until' if self.until else 'while'} {self.text}"


@dataclass(frozen=True)
class _Sub:
    k: int
    i: int
    obj: int
    key: int
    group: int
    tkey: tuple  # the engine's target_key (Eq. 8's silencing compares these)
    home: int
    grasps: bool
    pattern: Pattern
    label: str
    terms: tuple  # (_Term | None) * 3
    later_same: tuple[int, ...]  # later subtasks of the robot on the same object
    axis: tuple | None = None  # a push's direction (CompiledSubtask.push_axis, N30)


@dataclass(frozen=True)
class _Robot:
    name: str
    home: int
    start: _Term | None
    subs: tuple[_Sub, ...]
    zone: tuple | None


class _Static:
    """The spec resolved to indices: engage points (keys), target groups, homes, and each r̄
    compiled to a closure over the abstract state."""

    def __init__(self, spec: TaskSpec) -> None:
        self.spec = spec
        model = TaskModel(spec)
        tol = spec.tolerances
        self.tol = tol
        self.onames = [o.name for o in spec.objects]
        self.oidx = {n: i for i, n in enumerate(self.onames)}
        self.ospec = list(spec.objects)
        self.rnames = [r.name for r in spec.robots]
        self.ridx = {n: i for i, n in enumerate(self.rnames)}
        self.n = len(self.rnames)
        self.person = spec.humans[0].name if spec.humans else None
        self.hnames = {h.name for h in spec.humans}
        # engage points: (object, offset in its frame)
        self.keys: list[tuple[int, tuple[float, ...]]] = []
        self.key_id: dict[tuple, int] = {}
        self.key_name: list[str] = []
        for o, ob in enumerate(self.ospec):
            self._key(o, (0.0, 0.0, 0.0), ob.name)
            for h, off in ob.handles.items():
                self._key(o, tuple(off), f"{ob.name}.{h}")
        self.zero = [self.key_id[(o, (0.0, 0.0, 0.0))] for o in range(len(self.ospec))]
        self.key_obj = [o for o, _ in self.keys]
        world = [rotate(self.ospec[o].orientation, off) for o, off in self.keys]
        nk = len(self.keys)

        def same(a: int, b: int) -> bool:
            return self.keys[a][0] == self.keys[b][0]

        eps = 1e-9
        # a robot at key a is within tolerances.engage of key b (model._contact_leaf: a robot's
        # distance is to the point, for a whole object to its centre), or within the hysteresis
        # that Engine._progress's manipulate phase and the cut-point's f2 use
        self.rnear = [frozenset(a for a in range(nk) if same(a, b)
                                and math.dist(world[a], world[b]) <= tol.engage + eps)
                      for b in range(nk)]
        self.rnear2 = [frozenset(a for a in range(nk) if same(a, b) and math.dist(
            world[a], world[b]) <= ENGAGE_HYSTERESIS * tol.engage + eps) for b in range(nk)]
        # a hand at key a touches key b: a handle is a point, a whole object its box (N22)
        self.hbox = [box_distance(world[a], (0.0, 0.0, 0.0), self.ospec[self.keys[a][0]]
                                  .orientation, self.ospec[self.keys[a][0]].size)
                     <= tol.contact + eps for a in range(nk)]
        self.hnear = []
        for b in range(nk):
            zero = self.keys[b][1] == (0.0, 0.0, 0.0)
            self.hnear.append(frozenset(
                a for a in range(nk) if same(a, b)
                and (self.hbox[a] if zero else math.dist(world[a], world[b]) <= tol.contact + eps)))
        # homes and target groups
        self.homes: list[tuple[float, ...]] = []
        self.groups: list[tuple[int, int | None, tuple[float, ...]]] = []
        self.group_subs: dict[int, list[str]] = {}
        # pass 1: where each subtask's engage point, target and home are (references in r̄
        # resolve to these, as in TaskModel)
        self._geo: dict[tuple[int, int], tuple[int, int, int, int]] = {}
        for k, r in enumerate(spec.robots):
            for i, s in enumerate(r.subtasks, start=1):
                o = self.oidx[s.object]
                offset = self._offset(o, s.handle)
                base = self.oidx[s.relative_to] if s.relative_to else None
                g = self._group(o, base, s.target)
                self.group_subs.setdefault(g, []).append(f"{r.name}.{i}")
                self._geo[(k, i)] = (o, self.key_id[(o, offset)], g,
                                     self._home(s.home or r.home))
        robots = []
        for k, r in enumerate(spec.robots):
            cr = model.robots[k]
            subs = []
            for i, s in enumerate(r.subtasks, start=1):
                o, key, g, home = self._geo[(k, i)]
                terms = []
                for j, t in enumerate(s.collaboration):
                    terms.append(None if t is None else self._term(
                        t, cr.subtasks[i - 1].rbar_refs[j]))
                later = tuple(u for u in range(i + 1, len(r.subtasks) + 1)
                              if r.subtasks[u - 1].object == s.object)
                subs.append(_Sub(k, i, o, key, g, cr.subtasks[i - 1].target_key, home,
                                 s.pattern.grasps, s.pattern,
                                 s.label or f"{s.pattern.value} {s.object}", tuple(terms), later,
                                 cr.subtasks[i - 1].push_axis))
            start = None if r.start is None else self._term(r.start, cr.start_refs)
            robots.append(_Robot(r.name, self._home(r.home), start, tuple(subs), r.zone))
        self.robots = tuple(robots)
        self.zones = [(k, r.zone[0], r.zone[1]) for k, r in enumerate(spec.robots)
                      if r.zone is not None]
        self.optional = [o for o, ob in enumerate(self.ospec) if not ob.present]
        self.light = [ob.weight <= spec.safety.release_mass for ob in self.ospec]

    # -- construction helpers ------------------------------------------------------------------

    def _offset(self, o: int, handle: str | None) -> tuple[float, ...]:
        return tuple(self.ospec[o].handles[handle]) if handle else (0.0, 0.0, 0.0)

    def _key(self, o: int, off: tuple, name: str) -> int:
        k = self.key_id.get((o, off))
        if k is None:
            k = len(self.keys)
            self.keys.append((o, off))
            self.key_id[(o, off)] = k
            self.key_name.append(name)
        return k

    def _home(self, p) -> int:
        for h, q in enumerate(self.homes):
            if math.dist(p, q) <= self.tol.home:
                return h
        self.homes.append(tuple(p))
        return len(self.homes) - 1

    def _group(self, o: int, base: int | None, pos) -> int:
        for g, (o2, b2, p2) in enumerate(self.groups):
            if o2 == o and b2 == base and math.dist(p2, pos) <= self.tol.target:
                return g
        self.groups.append((o, base, tuple(pos)))
        return len(self.groups) - 1

    def _term(self, t: CollabTerm, refs: frozenset) -> _Term:
        e = E.parse(t.text)
        f = self._compile(e)
        watched = _watched(e)
        if t.until:
            g = f
            return _Term(lambda D, k: not g(D, k), t.text, True, refs, watched)
        return _Term(f, t.text, False, refs, watched)

    # -- predicates on the abstract state (the list at the top of core/model.py) ---------------

    def _compile(self, e) -> Callable[["_Dyn", int], bool]:
        if isinstance(e, E.Const):
            v = e.value
            return lambda D, k: v
        if isinstance(e, E.Not):
            f = self._compile(e.item)
            return lambda D, k: not f(D, k)
        if isinstance(e, (E.And, E.Or)):
            fs = tuple(self._compile(x) for x in e.items)
            if isinstance(e, E.And):
                return lambda D, k: all(f(D, k) for f in fs)
            return lambda D, k: any(f(D, k) for f in fs)
        return self._call(e)

    def _sub_ref(self, ref: str) -> tuple[int, int, int, int, int]:
        """(robot, object, key, target group, home) of the subtask ``ROBOT.i``."""
        r, _, i = ref.partition(".")
        k = self.ridx[r]
        return (k,) + self._geo[(k, int(i))]

    def _point(self, ref: str) -> tuple[str, int]:
        """("key", key) or ("robot", index) or ("person", 0) or ("nobody", 0), as
        TaskModel._resolve_point resolves it."""
        parts = ref.split(".")
        if len(parts) == 2 and parts[0] in self.ridx and parts[1].isdigit():
            return ("key", self._sub_ref(ref)[2])
        if parts[0] in self.oidx:
            o = self.oidx[parts[0]]
            if len(parts) == 1:
                return ("key", self.zero[o])
            return ("key", self.key_id[(o, tuple(self.ospec[o].handles[parts[1]]))])
        if parts[0] in self.ridx:
            return ("robot", self.ridx[parts[0]])
        return ("person", 0) if parts[0] == self.person else ("nobody", 0)

    def _near(self, agent: str, pt: tuple[str, int]) -> Callable[["_Dyn", int], bool]:
        kind, p = pt
        if agent == "human" or agent == self.person:
            if kind == "key":
                s = self.hnear[p]
                return lambda D, k: D.hkey in s
            if kind == "robot":  # the hand at the robot's engage point (approximation)
                hn = self.hnear
                return lambda D, k: D.hkey >= 0 and D.rloc[p] >= 0 and D.rloc[p] in hn[D.hkey]
            return lambda D, k: kind == "person" and D.hkey >= 0
        if agent in self.hnames:
            return lambda D, k: False  # a person who never comes in is far from everything
        r = self.ridx[agent]
        if kind == "key":
            s = self.rnear[p]
            return lambda D, k: D.rloc[r] in s
        if kind == "robot":  # two robots at the same engage point (approximation)
            rn = self.rnear
            return lambda D, k: D.rloc[r] >= 0 and D.rloc[p] >= 0 and D.rloc[r] in rn[D.rloc[p]]
        if kind == "person":
            return lambda D, k: D.hkey >= 0 and D.rloc[r] in self.hnear[D.hkey]
        return lambda D, k: False

    def _touched(self, pt: tuple[str, int]) -> Callable[["_Dyn", int], bool]:
        kind, p = pt
        robots = range(self.n)
        if kind == "key":
            rn, hn = self.rnear[p], self.hnear[p]

            def touched(D: "_Dyn", k: int) -> bool:
                if D.hkey in hn:
                    return True
                rl = D.rloc
                for m in robots:
                    if m != k and rl[m] in rn:
                        return True
                return False

            return touched
        others = [self._near(a, pt) for a in self.rnames] + [self._near("human", pt)]

        def touched_agent(D: "_Dyn", k: int) -> bool:
            return any(f(D, k) for m, f in enumerate(others) if m != k and not (
                kind == "robot" and m == p))

        return touched_agent

    def _call(self, e: E.Call) -> Callable[["_Dyn", int], bool]:
        name, args = e.name, e.args
        if name in ("far", "near"):
            f = self._near(args[0], self._point(args[1]))
            return f if name == "near" else (lambda D, k: not f(D, k))
        if name in ("at_target", "off_target"):
            _, o, _, g, _ = self._sub_ref(args[0])
            if name == "at_target":
                return lambda D, k: D.obj[o] == g
            return lambda D, k: D.obj[o] != g
        if name in ("at_home", "away_from_home"):
            r, _, _, _, home = self._sub_ref(args[0])
            h = -1 - home
            if name == "at_home":
                return lambda D, k: D.rloc[r] == h
            return lambda D, k: D.rloc[r] != h
        if name in ("touched", "untouched"):
            f = self._touched(self._point(args[0]))
            return f if name == "touched" else (lambda D, k: not f(D, k))
        if name == "c":
            return self._touched(("key", self._sub_ref(f"{args[0]}.{args[1]}")[2]))
        if name == "r":
            if args[1] == "0":
                return lambda D, k: False
            ref = f"{args[0]}.{args[1]}"
            j = int(args[2])
            if j == 1:
                f = self._near(args[0], self._point(ref))
                return lambda D, k: not f(D, k)
            return self._call(E.Call("off_target" if j == 2 else "away_from_home", (ref,),
                                     e.column))
        raise ValueError(f"unknown predicate {name!r}")  # TaskModel refused it already

    # -- positions, where they are known -------------------------------------------------------

    def opos(self, o: int, L, depth: int = 0) -> tuple[float, ...] | None:
        loc = L[o]
        if loc == START:
            return self.ospec[o].position
        if loc >= 0 and depth < 8:
            _, base, pos = self.groups[loc]
            if base is None:
                return pos
            b = self.opos(base, L, depth + 1)
            if b is None:
                return None
            off = rotate(self.ospec[base].orientation, pos)
            return (b[0] + off[0], b[1] + off[1], b[2] + off[2])
        return None

    def kpos(self, key: int, L) -> tuple[float, ...] | None:
        o, off = self.keys[key]
        p = self.opos(o, L)
        if p is None:
            return None
        w = rotate(self.ospec[o].orientation, off)
        return (p[0] + w[0], p[1] + w[1], p[2] + w[2])

    def rpos(self, loc: int, L) -> tuple[float, ...] | None:
        if loc >= 0:
            return self.kpos(loc, L)
        if loc == TRANSIT:
            return None
        return self.homes[-1 - loc]

    # -- names ---------------------------------------------------------------------------------

    def loc_name(self, loc: int) -> str:
        if loc >= 0:
            return self.key_name[loc]
        if loc == TRANSIT:
            return "in transit"
        h = -1 - loc
        return "home" if len(self.homes) == self.n else f"home {list(self.homes[h])}"

    def oloc_name(self, o: int, loc: int) -> str:
        if loc >= 0:
            return f"at the target of {'/'.join(self.group_subs[loc])}"
        return {ABSENT: "absent", START: "at its start", AWAY: "moved away",
                MOVING: "moving", PERSON: "in a person's hand"}[loc]


# -- the dynamic state -------------------------------------------------------------------------


class _R:
    """One robot's engine state (RobotState's fields that decide what happens next) and the
    outputs of its last decision."""

    __slots__ = ("i", "j", "between", "completed", "activated", "redo", "withdraw", "grasp",
                 "gate", "gate_passed", "waiting", "reason", "motion", "done", "zone_of")

    def __init__(self) -> None:
        self.i, self.j, self.between = 0, 3, True
        self.completed: set[int] = set()
        self.activated: dict[int, int] = {}
        self.redo: int | None = None
        self.withdraw = False
        self.grasp: dict[int, int] = {}
        self.gate = -1  # the subtask whose gate the robot waits at (for its wait refs)
        self.gate_passed = False  # RobotState.gate_passed: the start gate has opened (N24)
        self.waiting = False
        self.reason = ""
        self.motion: tuple | None = None
        self.done = False
        self.zone_of: int | None = None


class _Dyn:
    __slots__ = ("R", "obj", "rloc", "hkey", "human", "latest", "redone", "used", "rank",
                 "frozen")

    def __init__(self) -> None:
        self.R: list[_R] = []
        self.obj: list[int] = []
        self.rloc: list[int] = []
        self.hkey = NOBODY
        self.human: tuple | None = None
        self.latest: list[tuple | None] = []
        self.redone: set = set()
        self.used = 0
        self.rank = 1
        self.frozen: frozenset[int] = frozenset()  # robots a still person holds in HM (h_e)

    def next_rank(self) -> int:
        r = self.rank
        self.rank += 1
        return r


# -- the model of the engine -------------------------------------------------------------------


class _Verifier:
    def __init__(self, spec: TaskSpec, interventions: int, kinds: tuple[str, ...],
                 transit: bool, free_adds: bool, linger: bool = True) -> None:
        self.S = _Static(spec)
        self.spec = spec
        self.budget = interventions
        self.kinds = kinds
        self.transit = transit
        self.free_adds = free_adds
        self.linger = linger
        self.reaction = spec.reaction
        self.entered: set[tuple[int, int, int]] = set()

    # -- encoding ------------------------------------------------------------------------------

    def initial(self) -> _Dyn:
        S = self.S
        D = _Dyn()
        D.R = [_R() for _ in range(S.n)]
        D.obj = [START if ob.present else ABSENT for ob in S.ospec]
        D.rloc = [-1 - r.home for r in S.robots]
        D.latest = [None] * len(S.ospec)
        for k in range(S.n):
            self.entered.add((k, 0, 3))
        self.settle(D)
        return D

    def encode(self, D: _Dyn) -> tuple:
        ranks: set[int] = set()
        for rs in D.R:
            ranks.update(rs.activated.values())
        for last in D.latest:
            if last is not None:
                ranks.add(last[0])
        m = {r: n for n, r in enumerate(sorted(ranks), start=1)}
        redone = []
        for w in D.redone:
            (k, rank, between, j), x, n = w
            rs = D.R[k]
            # a redo asked for a wait of an activation that is over can never be asked again
            if rank == rs.activated.get(rs.i):
                redone.append(((k, None if rank is None else m[rank], between, j), x, n))
        robots = tuple((rs.i, rs.j, rs.between, frozenset(rs.completed),
                        tuple(sorted((s, m[r]) for s, r in rs.activated.items())), rs.redo,
                        rs.withdraw, tuple(sorted(rs.grasp.items())), rs.gate_passed)
                       for rs in D.R)
        latest = tuple(None if last is None else (m[last[0]],) + last[1:] for last in D.latest)
        return (robots, tuple(D.obj), tuple(D.rloc), D.hkey, D.human, latest,
                frozenset(redone), D.used, D.frozen)

    def decode(self, key: tuple) -> _Dyn:
        robots, obj, rloc, hkey, human, latest, redone, used, frozen = key
        D = _Dyn()
        top = 0
        for i, j, between, completed, activated, redo, withdraw, grasp, passed in robots:
            rs = _R()
            rs.gate_passed = passed
            rs.i, rs.j, rs.between = i, j, between
            rs.completed = set(completed)
            rs.activated = dict(activated)
            rs.redo, rs.withdraw, rs.grasp = redo, withdraw, dict(grasp)
            top = max([top] + list(rs.activated.values()))
            D.R.append(rs)
        D.obj, D.rloc, D.hkey, D.human = list(obj), list(rloc), hkey, human
        D.latest = list(latest)
        for last in latest:
            if last is not None:
                top = max(top, last[0])
        D.redone = set(redone)
        D.used = used
        D.frozen = frozen
        D.rank = top + 1
        return D

    # -- Engine._pending, _choose, _silenced, _beyond, _awaited, _engaged ----------------------

    def at_target(self, D: _Dyn, s: _Sub) -> bool:
        return D.obj[s.obj] == s.group

    def pending(self, D: _Dyn, s: _Sub, completed: set[int]) -> bool:
        """Engine._pending: r^{i2} ∨ r̄^{i2}, r̄ only until the manipulation has ended once."""
        if D.obj[s.obj] != s.group:
            return True
        t = s.terms[1]
        return t is not None and s.i not in completed and t.fn(D, s.k)

    def beyond(self, D: _Dyn, s: _Sub, later: _Sub) -> bool:
        """Engine._beyond (N17): a later push cannot bring the object back from this far. The
        object's position is known at its start and at a target; moved away or lifted by a
        person it is taken to be beyond (a free spot away from the targets); moving under a
        gripper or finger, within reach (the task is bringing it somewhere)."""
        if later.grasps:
            return False
        loc = D.obj[s.obj]
        if loc in (AWAY, PERSON):
            return True
        if loc == MOVING:
            return False
        S = self.S
        p = S.opos(s.obj, D.obj)
        goal = S.opos(s.obj, self._at(D, s.obj, later.group))
        mine = S.opos(s.obj, self._at(D, s.obj, s.group))
        if p is None or goal is None or mine is None:
            return True
        if later.axis is not None and not push_reaches(p, goal, later.axis, S.tol.target):
            return True
        return math.dist(p, goal) > 1.5 * math.dist(mine, goal) + S.tol.target

    @staticmethod
    def _at(D: _Dyn, o: int, g: int) -> list[int]:
        L = list(D.obj)
        L[o] = g
        return L

    def silenced(self, D: _Dyn, k: int, rs: _R, s: _Sub) -> bool:
        """Engine._silenced: Eq. (8)'s "the object's goal has been updated in the future"."""
        last = D.latest[s.obj]
        if last is not None and last[1] != s.tkey:
            mine = rs.activated.get(s.i)
            own_earlier = last[2] == k and last[3] < s.i
            if not own_earlier and ((last[0] > mine) if mine is not None
                                    else (last[2] == k and last[3] > s.i)):
                later = self.S.robots[last[2]].subs[last[3] - 1]
                if not self.beyond(D, s, later):
                    return True
        for u in s.later_same:
            later = self.S.robots[k].subs[u - 1]
            if later.tkey != s.tkey and (u in rs.activated or self.at_target(D, later)):
                if not self.beyond(D, s, later):
                    return True
        return False

    def choose(self, D: _Dyn, k: int) -> int | None:
        """Engine._choose: i_k^* of Eq. (8)/(13)."""
        rs = D.R[k]
        prev = False
        for s in self.S.robots[k].subs:
            if D.obj[s.obj] == ABSENT:
                prev = False
                continue
            if self.silenced(D, k, rs, s):
                prev = False
                continue
            if s.i in rs.completed and D.obj[s.obj] != s.group:
                rs.completed.discard(s.i)  # N16: the geometry re-opens it until done again
            p = self.pending(D, s, rs.completed)
            if p and not prev:
                return s.i
            prev = p
        return None

    def held_waits(self, D: _Dyn, k: int):
        """Engine._held_waits: (m, state, r̄^{i2}) of the partners holding a manipulation."""
        for m, other in enumerate(D.R):
            if m == k or other.between or other.j != 2 or not other.waiting:
                continue
            t = self.S.robots[m].subs[other.i - 1].terms[1]
            if t is not None and t.fn(D, m):
                yield m, other, t

    def awaited(self, D: _Dyn, k: int, nxt: int) -> int | None:
        """Engine._awaited: a later subtask a partner's held manipulation waits on comes first."""
        rs = D.R[k]
        best = None
        for m, other, t in self.held_waits(D, k):
            if (k, nxt) in t.refs:
                return None
            for x, n in t.refs:
                if x == k and n > nxt and n not in rs.completed and (best is None or n < best):
                    best = n
        return best

    def awaited_again(self, D: _Dyn, k: int, nxt: int | None) -> int | None:
        """Engine._awaited_again: a finished subtask before ``nxt`` that a partner's held
        manipulation waits for again (the wait would end with the robot at its contact point)
        is done again first, once per wait (N29)."""
        rs = D.R[k]
        rob = self.S.robots[k]
        for m, other, t in self.held_waits(D, k):
            wait = (m, other.activated.get(other.i), other.between, other.j)
            for n in sorted({n for x, n in t.refs if x == k}, reverse=True):
                if n not in rs.completed or (nxt is not None and n >= nxt):
                    continue
                if (wait, k, n) in D.redone and not self.undone(D, k, n):
                    continue
                was = D.rloc[k]
                D.rloc[k] = rob.subs[n - 1].key
                try:
                    held = t.fn(D, m)
                finally:
                    D.rloc[k] = was
                if not held:
                    D.redone.add((wait, k, n))
                    return n
        return None

    def engaged(self, D: _Dyn, k: int, s: _Sub) -> bool:
        """Engine._engaged: this subtask is in a collaboration now."""
        rs = D.R[k]
        t = s.terms[1]
        if rs.j == 2 and t is not None and t.fn(D, k):
            return True
        me = (k, s.i)
        for m, other in enumerate(D.R):
            if m == k or other.between:
                continue
            u = self.S.robots[m].subs[other.i - 1].terms[other.j - 1]
            if u is not None and me in u.refs and u.fn(D, m):
                return True
        return False

    # -- Engine._progress ----------------------------------------------------------------------

    def holders(self, D: _Dyn, o: int) -> list[int]:
        """Robots whose gripper is closed on object o (engaged, approach held by r̄ or
        manipulating a grasping subtask, or carrying it back), and fingers pushing it."""
        out = []
        for m, rs in enumerate(D.R):
            loc = D.rloc[m]
            if rs.between or loc < 0 or self.S.key_obj[loc] != o:
                continue
            s = self.S.robots[m].subs[rs.i - 1]
            if s.obj != o:
                continue
            if rs.j == 2 or (rs.j == 1 and (s.grasps or rs.withdraw)
                             and loc in self.S.rnear[s.key]):
                out.append(m)
        return out

    def progress(self, D: _Dyn, k: int) -> None:
        """Engine._progress (then _zoned): the robot's decision, from its place in the monitor.
        Sets rs.waiting, rs.reason, rs.motion, rs.done."""
        S = self.S
        rs = D.R[k]
        rob = S.robots[k]
        for _ in range(16):
            if rs.between:
                c = rs.i
                if c == 0 and not rs.gate_passed:
                    if rob.start is not None and rob.start.fn(D, k):
                        rs.gate = -1  # (the engine's gate_refs: the start gate's start_refs)
                        return self._decide(D, k, True, "", -1 - rob.home)
                    rs.gate_passed = True  # (open once, open: N24)
                nxt = rs.redo if rs.redo is not None else self.choose(D, k)
                if nxt is not None and rs.redo is None and nxt < max(rs.activated, default=0):
                    later = self.awaited(D, k, nxt)
                    if later is not None:
                        nxt = later
                if rs.redo is None:
                    again = self.awaited_again(D, k, nxt)
                    if again is not None:
                        nxt = rs.redo = self.redo_from(D, k, again)
                        rs.completed.discard(again)
                        rs.completed.discard(nxt)
                home = rob.home if c == 0 else rob.subs[c - 1].home
                if nxt is None:
                    return self._decide(D, k, False, "done", -1 - home, done=True)
                gate = rob.start if nxt == 1 else rob.subs[nxt - 2].terms[2]
                if gate is not None and gate.fn(D, k):
                    rs.j = 3
                    rs.gate = nxt
                    return self._decide(D, k, True, "", -1 - home)
                rs.i, rs.between, rs.withdraw = nxt, False, False
                redo = rs.redo is not None
                rs.redo = None
                rs.completed.update(range(1, nxt))
                rs.completed.discard(nxt)
                rank = D.next_rank()
                rs.activated[nxt] = rank
                s = rob.subs[nxt - 1]
                if not redo:
                    D.latest[s.obj] = (rank, s.tkey, k, nxt)
                self._set(rs, k, 1)
                continue
            s = rob.subs[rs.i - 1]
            loc = D.rloc[k]
            if rs.j == 1:
                if rs.withdraw:
                    at = rs.grasp.get(rs.i, START)
                    if D.obj[s.obj] == at or not s.grasps:
                        # (a finger's withdraw: the object stays where the finger left it)
                        rs.withdraw = False
                        self._set(rs, k, 3)
                        continue
                    return self._decide(D, k, False, "", ("withdraw", s, at))
                r1 = loc not in S.rnear[s.key]
                t = s.terms[0]
                rb1 = t is not None and t.fn(D, k)
                if not r1 and not rb1:
                    if s.grasps:
                        rs.grasp[rs.i] = self._grasp_loc(D.obj[s.obj])
                    self._set(rs, k, 2)
                    continue
                if not r1 and s.grasps:
                    rs.grasp.setdefault(rs.i, self._grasp_loc(D.obj[s.obj]))
                return self._decide(D, k, not r1, "", s.key if r1 else None)
            if rs.j == 2:
                r1 = loc not in S.rnear2[s.key]
                t = s.terms[0]
                if r1 or (t is not None and t.fn(D, k)):
                    self._set(rs, k, 1)
                    continue
                r2 = D.obj[s.obj] != s.group
                t = s.terms[1]
                rb2 = t is not None and t.fn(D, k)
                if not r2 and not rb2:
                    rs.completed.add(rs.i)
                    self._set(rs, k, 3)
                    continue
                return self._decide(D, k, not r2, "", ("carry", s) if r2 else None)
            # leave: a robot that carries its object in mid-air does not open (N22: support)
            if (s.grasps and D.obj[s.obj] == MOVING and loc >= 0 and loc in S.rnear[s.key]
                    and not (D.hkey >= 0 and S.key_obj[D.hkey] == s.obj)):
                self._set(rs, k, 2)
                continue
            r3 = loc != -1 - s.home
            t = s.terms[2] if self.leave_waits(rs) else None
            rb3 = t is not None and t.fn(D, k)
            if not r3 and not rb3:
                rs.between = True
                rs.withdraw = False
                continue
            return self._decide(D, k, not r3, "", -1 - s.home if r3 else None)
        raise RuntimeError(f"{rob.name}: the abstract monitor did not settle")

    @staticmethod
    def leave_waits(rs: Any) -> bool:
        """Engine._leave_waits (N23): r̄^{i3} holds only the leave of a finished manipulation."""
        return rs.i in rs.completed

    @staticmethod
    def _grasp_loc(loc: int) -> int:
        return AWAY if loc in (MOVING, PERSON) else loc

    def _set(self, rs: _R, k: int, j: int) -> None:
        rs.j = j
        self.entered.add((k, rs.i, j))

    def _decide(self, D: _Dyn, k: int, waiting: bool, reason: str, motion, done: bool = False
                ) -> None:
        """The decision, with what makes a motion impossible in the engine: a hand where the
        robot would go (no robot is sent onto a hand but for a hand-over), a hand on, or another
        gripper's hold of, what it would move, and another arm's zone (Engine._zoned)."""
        rs = D.R[k]
        rs.waiting, rs.reason, rs.done, rs.zone_of = waiting, reason, done, None
        S = self.S
        if isinstance(motion, int):
            if D.rloc[k] == motion:
                motion = None
            elif motion >= 0 and D.hkey >= 0 and D.hkey in S.hnear[motion]:
                s = S.robots[k].subs[rs.i - 1]
                if not (s.grasps and D.obj[s.obj] == PERSON):
                    rs.waiting, rs.reason = True, "separation"
                    motion = None
        elif motion is not None and motion[0] == "carry":
            s = motion[1]
            o = s.obj
            if D.obj[o] == PERSON or (D.hkey >= 0 and S.key_obj[D.hkey] == o):
                rs.waiting, rs.reason = True, "hand-on-object"
                motion = None
            else:
                for m in self.holders(D, o):
                    if m == k:
                        continue
                    other = D.R[m]
                    if other.j != 2 or S.robots[m].subs[other.i - 1].group != s.group:
                        rs.waiting, rs.reason = True, f"held by {S.rnames[m]}"
                        motion = None
                        break
        if motion is not None and S.zones:
            here = S.rpos(D.rloc[k], D.obj)
            there = self._target_pos(D, motion)
            if there is not None:
                for m, lo, hi in S.zones:
                    if m == k:
                        continue
                    if in_aabb(there, lo, hi) or (here is not None and not in_aabb(here, lo, hi)
                                                  and segment_hits_aabb(here, there, lo, hi)):
                        rs.waiting, rs.reason, rs.zone_of = True, "zone", m
                        motion = None
                        break
        rs.motion = motion

    def _target_pos(self, D: _Dyn, motion) -> tuple[float, ...] | None:
        S = self.S
        if isinstance(motion, int):
            return S.rpos(motion, D.obj)
        s = motion[1]
        g = s.group if motion[0] == "carry" else motion[2]
        if g == AWAY:
            return None
        return S.kpos(s.key, self._at(D, s.obj, g))

    def settle(self, D: _Dyn) -> None:
        """Every robot's decision, until none changes (the ticks in which nothing moves)."""
        for _ in range(8):
            before = [(rs.i, rs.j, rs.between, rs.redo, rs.waiting, len(rs.completed))
                      for rs in D.R]
            for k in range(self.S.n):
                if k in D.frozen:
                    self._hm(D.R[k])
                else:
                    self.progress(D, k)
            self._drop_unheld(D)
            if before == [(rs.i, rs.j, rs.between, rs.redo, rs.waiting, len(rs.completed))
                          for rs in D.R]:
                return
        raise RuntimeError("the abstract robots did not settle")

    @staticmethod
    def _hm(rs: _R) -> None:
        """A robot in HM (h_e: Engine._robot): it holds still and evaluates nothing."""
        rs.waiting, rs.reason, rs.motion, rs.done, rs.zone_of = True, "human-contributing", \
            None, False, None

    def _drop_unheld(self, D: _Dyn) -> None:
        """An object left moving by every gripper and finger lies where it was left."""
        for o, loc in enumerate(D.obj):
            if loc == MOVING and not self.holders(D, o):
                D.obj[o] = AWAY

    # -- Engine._cut_point ---------------------------------------------------------------------

    def cut_point(self, D: _Dyn, k: int) -> None:
        rs = D.R[k]
        if rs.between:
            return
        S = self.S
        i = rs.i
        s = S.robots[k].subs[i - 1]
        pending = self.pending(D, s, rs.completed)
        robot_far = D.rloc[k] not in S.rnear2[s.key]
        humans_far = not (D.hkey >= 0 and S.key_obj[D.hkey] == s.obj and S.hbox[D.hkey])
        i_star = self.choose(D, k)
        f = environmental_features(pending, robot_far, humans_far, i, i_star)
        if f[3] and self.engaged(D, k, s):
            f = environmental_features(pending, robot_far, humans_far, i, i)
        j = self.reaction.phase(f)
        t = s.terms[1]
        if (j == 3 and rs.j == 2 and not robot_far and not s.grasps and t is not None
                and t.fn(D, k) and not (D.hkey >= 0 and D.hkey in S.hnear[s.key])):
            j = 2
        # (Engine._leave_forbidden's grasp case, N28 item 4, needs a hand by the object but not
        # on it: a place this abstraction does not have, where a hand is on an object or away.)
        rs.withdraw = (j == 1 and f[1] == 0)
        if rs.withdraw and i not in rs.grasp and s.grasps:
            rs.grasp[i] = START
        if not f[0]:
            rs.completed.add(i)
        self._set(rs, k, j)

    def cut_points(self, D: _Dyn) -> None:
        """Every robot back from HM after a person moved (Engine._robot: cut-point, then
        progress, robot by robot), then settled."""
        for k in range(self.S.n):
            if k in D.frozen:
                continue
            self.cut_point(D, k)
            self.progress(D, k)
        self._drop_unheld(D)
        self.settle(D)

    # -- Engine._stall / _unblock --------------------------------------------------------------

    def wait_term(self, D: _Dyn, k: int) -> tuple[str, _Term | None]:
        rs = D.R[k]
        rob = self.S.robots[k]
        if rs.between:  # (named as EngineState.blocked names it)
            if rs.i == 0 and not rs.gate_passed:
                return "before S1 (the start gate)", rob.start
            nxt = rs.gate
            t = rob.start if nxt == 1 else rob.subs[nxt - 2].terms[2] if nxt > 1 else None
            return f"before S{rs.i + 1} (the gate of S{nxt})", t
        return f"S{rs.i} {PHASES[rs.j - 1]}", rob.subs[rs.i - 1].terms[rs.j - 1]

    def engine_refs(self, D: _Dyn, k: int) -> frozenset:
        """Engine._wait_refs: a gate's wait refers to what its r̄ refers to (the start gate's
        too, since N23)."""
        rs = D.R[k]
        if rs.between and rs.i == 0 and not rs.gate_passed:
            start = self.S.robots[k].start
            return start.refs if start is not None else frozenset()
        if rs.between and rs.gate < 1:
            return frozenset()
        t = self.wait_term(D, k)[1]
        return t.refs if t is not None else frozenset()

    def undone(self, D: _Dyn, x: int, n: int) -> bool:
        """Engine._undone (N23): a redo asked for already is asked again once its object is
        off its target again."""
        return not self.at_target(D, self.S.robots[x].subs[n - 1])

    def redo_from(self, D: _Dyn, x: int, n: int) -> int:
        """Engine._redo_from: a push redone from where it cannot bring its object back starts
        from the placement before it."""
        subs = self.S.robots[x].subs
        s = subs[n - 1]
        if s.grasps:
            return n
        for m in range(n - 1, 0, -1):
            p = subs[m - 1]
            if p.obj == s.obj and p.grasps:
                return m if self.beyond(D, p, s) else n
        return n

    def unblock(self, D: _Dyn) -> list[tuple[int, int, int, int]]:
        """Engine._unblock: (waiting robot, robot that redoes, subtask waited on, subtask
        redone from) for every redo."""
        out = []
        for k, rk in enumerate(D.R):
            if rk.done or not rk.waiting or rk.zone_of is not None:
                continue
            wait = (k, rk.activated.get(rk.i), rk.between, rk.j)
            for x, n in sorted(self.engine_refs(D, k), key=lambda r: (-r[1], r[0])):
                if x == k:
                    continue
                if (wait, x, n) in D.redone and not self.undone(D, x, n):
                    continue
                rx = D.R[x]
                free = rx.done or rx.between or (rx.j == 1 and rx.waiting)
                finished = n in rx.completed or n < rx.i or (rx.between and n == rx.i)
                if free and finished and rx.redo is None and (rx.between or rx.i != n):
                    D.redone.add((wait, x, n))
                    m = self.redo_from(D, x, n)
                    rx.redo = m
                    rx.completed.discard(n)
                    rx.completed.discard(m)
                    rx.between = True
                    out.append((k, x, n, m))
                    break
        return out

    # -- events --------------------------------------------------------------------------------

    def place(self, rs: _R) -> str:
        if rs.between:
            if rs.i == 0:
                return "start"
            return "done" if rs.done else f"after S{rs.i}"
        return f"S{rs.i} {PHASES[rs.j - 1]}"

    def _changes(self, before: list[str], D: _Dyn) -> str:
        out = []
        for k, rs in enumerate(D.R):
            now = self.place(rs)
            if now != before[k]:
                out.append(f"{self.S.rnames[k]}: {before[k]} -> {now}")
        return "; ".join(out)

    def move_object(self, D: _Dyn, o: int, loc: int, keep: tuple[int, ...] = ()) -> None:
        """Object o goes to loc; robots at its points that do not hold it stay behind."""
        D.obj[o] = loc
        for m in range(self.S.n):
            p = D.rloc[m]
            if p >= 0 and self.S.key_obj[p] == o and m not in keep:
                D.rloc[m] = TRANSIT

    def motions(self, D: _Dyn) -> list[tuple[str, Callable[[_Dyn], None]]]:
        """Each robot's next motion (at most one each), as (label, apply)."""
        S = self.S
        out: list[tuple[str, Callable[[_Dyn], None]]] = []
        for k, rs in enumerate(D.R):
            mo = rs.motion
            if mo is None:
                continue
            name = S.rnames[k]
            if isinstance(mo, int):
                if self.transit and D.rloc[k] != TRANSIT:
                    out.append((f"{name} leaves {S.loc_name(D.rloc[k])}", self._goto(k, TRANSIT)))
                else:
                    out.append((f"{name} reaches {S.loc_name(mo)}", self._goto(k, mo)))
                continue
            s = mo[1]
            oname = S.onames[s.obj]
            if mo[0] == "withdraw":
                label = f"{name} carries {oname} back to where it took it (S{s.i})"
                dest = mo[2]
            elif D.obj[s.obj] != MOVING:
                label = f"{name} {'lifts' if s.grasps else 'starts to push'} {oname} (S{s.i})"
                dest = MOVING
            else:
                label = (f"{name} {'carries' if s.grasps else 'pushes'} {oname} to its target "
                         f"(S{s.i})")
                dest = s.group
            out.append((label, self._carry(k, s.obj, dest)))
        return out

    @staticmethod
    def _goto(k: int, loc: int) -> Callable[[_Dyn], None]:
        def go(D: _Dyn) -> None:
            D.rloc[k] = loc
        return go

    def _carry(self, k: int, o: int, dest: int) -> Callable[[_Dyn], None]:
        """Robot k moves object o to dest; whoever else holds it moves with it (a carry)."""
        def carry(D: _Dyn) -> None:
            self.move_object(D, o, dest, tuple(self.holders(D, o)) + (k,))
        return carry

    def status(self, D: _Dyn) -> str:
        """"done", "moving", "stall" (redos listed), "blocked" (the engine's stall finds no
        redo), "stuck" (nobody moves and the engine sees no stall), or "person" (a person is in
        the cell: the stall waits for them)."""
        if any(rs.motion is not None for rs in D.R):
            return "moving"
        if all(rs.done for rs in D.R):
            return "done"
        if D.human is not None:
            return "person"
        # (Engine.step runs the stall only with more than one robot)
        if self.S.n > 1 and all(rs.done or (rs.waiting and rs.reason in ("", "zone"))
                                for rs in D.R):
            return "stall"
        return "stuck"

    def human_events(self, D: _Dyn) -> list[tuple[str, Callable[[_Dyn], None]]]:
        S = self.S
        out: list[tuple[str, Callable[[_Dyn], None]]] = []
        h = D.human
        if h is not None:
            if self.linger:
                # h_e (Eq. 10, Engine._contributing): with a person in the cell, a robot that
                # stands still in a phase whose r̄^{i2} reads what moves is stopped as if the
                # person contributed, and misses what happens meanwhile; it comes back with a
                # cut-point once the contribution has stopped (trigger.settle).
                moving = {m for m, rs in enumerate(D.R) if rs.motion is not None}
                for k, rs in enumerate(D.R):
                    if k in D.frozen:
                        def resume(D, k=k):
                            D.frozen = D.frozen - {k}
                            self.cut_point(D, k)
                            self.progress(D, k)
                            self._drop_unheld(D)
                        out.append((f"{S.rnames[k]} resumes (h_e over)", resume))
                        continue
                    if (rs.between or not rs.waiting or rs.reason != ""
                            or S.robots[k].subs[rs.i - 1].terms[1] is None
                            or not (moving - {k})):
                        continue
                    sub = S.robots[k].subs[rs.i - 1]
                    if not sub.terms[1].watched and not (
                            set(self.holders(D, sub.obj)) & (moving - {k})):
                        # (nothing it watches moves: only robots' ways home, and its object
                        # is not carried)
                        continue

                    def freeze(D, k=k):
                        D.frozen = D.frozen | {k}
                    out.append((f"{S.rnames[k]} stops: the person seems to contribute (h_e)",
                                freeze))
            if h[0] == "handout":
                _, o, k, i = h
                gripping = self.holders(D, o)
                oname = S.onames[o]
                if gripping:
                    names = ", ".join(S.rnames[m] for m in gripping)

                    def let_go(D, o=o):
                        D.obj[o] = MOVING
                        self._leave(D)
                    out.append((f"H lets go of {oname} to {names} and leaves", let_go))
                else:
                    g = S.robots[k].subs[i - 1].group

                    def put(D, o=o, g=g):
                        self.move_object(D, o, g)
                        self._leave(D)
                    out.append((f"H puts {oname} at {S.rnames[k]}.{i}'s target and leaves "
                                "(nobody took it)", put))
            elif h[0] == "hold":
                out.append(("H lets go and leaves", self._leave))
            else:
                out.append(("H leaves", self._leave))
            return out
        left = D.used < self.budget
        kinds = self.kinds
        for k, rs in enumerate(D.R):
            if rs.between:
                continue
            s = S.robots[k].subs[rs.i - 1]
            o = s.obj
            on, rn = S.onames[o], S.rnames[k]
            loc = D.rloc[k]
            if (left and "take_over" in kinds and rs.j == 2 and s.pattern is Pattern.PICK_AND_PLACE
                    and loc in S.rnear[s.key] and D.obj[o] != PERSON and S.light[o]):
                def take(D, o=o, g=s.group):
                    self.move_object(D, o, g)
                    return S.zero[o]
                self._atomic(out, f"H takes {on} from {rn} (S{rs.i}) and puts it at its target",
                             take)
            if (left and "hand_over" in kinds and rs.j == 1 and not rs.withdraw
                    and s.pattern is Pattern.PICK_AND_PLACE and loc not in S.rnear[s.key]
                    and (D.obj[o] in (START, AWAY) or D.obj[o] >= 0)):
                if not self.holders(D, o) and not self.covered(D, o):
                    def hand(D, o=o, k=k, i=rs.i):
                        self.move_object(D, o, PERSON)
                        D.human = ("handout", o, k, i)
                        D.hkey = S.zero[o]
                        self._intervened(D)
                    out.append((f"H picks {on} up and holds it out to {rn} (S{rs.i} approach)",
                                hand))
            if left and "hold" in kinds and D.obj[o] == s.group and not self.holders(D, o):
                if rs.j == 3 and s.pattern is Pattern.PICK_AND_PLACE:
                    def hold(D, key=S.zero[o]):
                        D.human = ("hold", key)
                        D.hkey = key
                        self._intervened(D)
                    out.append((f"H holds {on} while {rn} leaves it (S{rs.i})", hold))
                elif (rs.j == 1 and not rs.withdraw and s.pattern in (Pattern.FIX, Pattern.HOLD)
                      and loc not in S.rnear[s.key]):
                    def press(D, key=s.key):
                        D.human = ("hold", key)
                        D.hkey = key
                        self._intervened(D)
                    out.append((f"H holds {S.key_name[s.key]} where {rn} comes to "
                                f"{s.pattern.value} it (S{rs.i})", press))
        if left and "move_away" in kinds:
            for o, loc in enumerate(D.obj):
                if loc >= 0 and self._placed(D, o):
                    def away(D, o=o):
                        self.move_object(D, o, AWAY)
                        return S.zero[o]
                    self._atomic(out, f"H moves {S.onames[o]} away from "
                                      f"{S.oloc_name(o, loc)[3:]}", away)
        if "add" in kinds and (left or self.free_adds):
            absent = [o for o in S.optional if D.obj[o] == ABSENT]
            for m in range(1, len(absent) + 1):
                def add(D, objs=tuple(absent[:m])):
                    for o in objs:
                        D.obj[o] = START
                    return S.zero[objs[-1]]
                self._atomic(out, f"H adds {', '.join(S.onames[o] for o in absent[:m])}", add,
                             count=not self.free_adds)
        if left and "pass_by" in kinds:
            self._atomic(out, "H passes by", lambda D: NOBODY)
        return out

    def _intervened(self, D: _Dyn, count: bool = True) -> None:
        if count:
            D.used += 1
        self.cut_points(D)

    def _atomic(self, out: list, label: str, act: Callable[[_Dyn], int],
                count: bool = True) -> None:
        """A person's act that ends with the person leaving, or (``linger``) staying still in
        the cell with the hand where the act ended, the robots working on (and h_e)."""
        def leave(D):
            act(D)
            self._intervened(D, count)
        out.append((f"{label} and leaves", leave))
        if self.linger:
            def stay(D):
                hand = act(D)
                D.human = ("still",)
                D.hkey = hand
                self._intervened(D, count)
            out.append((f"{label} and stays", stay))

    def _leave(self, D: _Dyn) -> None:
        D.human = None
        D.hkey = NOBODY
        D.frozen = frozenset()
        self.cut_points(D)

    def covered(self, D: _Dyn, o: int) -> bool:
        """interventions.Geometry.covered: another object rests on it (known positions)."""
        S = self.S
        p = S.opos(o, D.obj)
        if p is None:
            return False
        h = [v / 2 for v in S.ospec[o].size]
        for q in range(len(S.ospec)):
            if q == o or D.obj[q] in (ABSENT,):
                continue
            pq = S.opos(q, D.obj)
            if pq is None:
                continue
            hq = [v / 2 for v in S.ospec[q].size]
            if (abs(pq[0] - p[0]) < h[0] + hq[0] - 1e-3 and abs(pq[1] - p[1]) < h[1] + hq[1] - 1e-3
                    and pq[2] > p[2] + 1e-3):
                return True
        return False

    def _placed(self, D: _Dyn, o: int) -> bool:
        """interventions._Draw.placed: at the target of a subtask already manipulated, no robot
        busy with it or holding it, nothing resting on it."""
        S = self.S
        if self.holders(D, o):
            return False
        for m, rs in enumerate(D.R):
            if rs.done or rs.i < 1:
                continue
            if S.robots[m].subs[rs.i - 1].obj == o:
                return False
        ok = False
        for m, rob in enumerate(S.robots):
            rs = D.R[m]
            for s in rob.subs:
                if s.obj != o or D.obj[o] != s.group:
                    continue
                if rs.done or rs.i > s.i or (rs.i == s.i and (rs.between or rs.j == 3)):
                    ok = True
        return ok and not self.covered(D, o)

    # -- exploration ---------------------------------------------------------------------------

    def expand(self, key: tuple) -> tuple[_Dyn, str, list[tuple[str, tuple]]]:
        """The state's settled decisions, its status (:meth:`status`) and its successors
        (label, state), in a fixed order: motions by robot, the stall, the person."""
        D = self.decode(key)
        self.settle(D)
        before = [self.place(rs) for rs in D.R]
        status = self.status(D)
        out = []

        def add(label: str, N: _Dyn) -> None:
            ch = self._changes(before, N)
            out.append((label + (f" | {ch}" if ch else ""), self.encode(N)))

        events = self.motions(D)
        for label, fn in events:
            N = self.decode(key)
            self.settle(N)
            fn(N)
            self.settle(N)
            add(label, N)
        if status == "stall":
            N = self.decode(key)
            self.settle(N)
            redos = self.unblock(N)
            if redos:
                self.settle(N)
                S = self.S
                add("stall: " + "; ".join(
                    f"{S.rnames[x]} redoes S{m} for {S.rnames[k]} (wait on {S.rnames[x]}.{n})"
                    for k, x, n, m in redos), N)
            else:
                status = "blocked"
        for label, fn in self.human_events(D):
            N = self.decode(key)
            self.settle(N)
            fn(N)
            self.settle(N)
            add(label, N)
        return D, status, out

    # -- description ---------------------------------------------------------------------------

    def describe(self, D: _Dyn) -> tuple[str, ...]:
        S = self.S
        out = []
        for k, rs in enumerate(D.R):
            what = self.place(rs)
            if rs.redo is not None:
                what += f", to redo S{rs.redo}"
            if rs.waiting:
                what += " (waiting" + (f": {rs.reason}" if rs.reason else "") + ")"
            out.append(f"{S.rnames[k]}: {what}, at {S.loc_name(D.rloc[k])}; completed "
                       f"{sorted(rs.completed)}")
        for o, loc in enumerate(D.obj):
            out.append(f"{S.onames[o]}: {S.oloc_name(o, loc)}")
        if D.human is not None:
            if D.human[0] == "handout":
                out.append(f"H: holds {S.onames[D.human[1]]} out")
            else:
                out.append("H: in the cell, hand "
                           + (f"at {S.key_name[D.hkey]}" if D.hkey >= 0 else "touching nothing"))
        if D.frozen:
            out.append(f"in HM (h_e): {', '.join(S.rnames[k] for k in sorted(D.frozen))}")
        return tuple(out)

    def deadlock(self, D: _Dyn, status: str, trace: tuple[str, ...]) -> Finding:
        S = self.S
        G = nx.DiGraph()
        waits = []
        for k, rs in enumerate(D.R):
            if rs.done:
                continue
            G.add_node(k)
            where, term = self.wait_term(D, k)
            if rs.zone_of is not None:
                G.add_edge(k, rs.zone_of)
                waits.append(f"{S.rnames[k]} {where}: waits outside {S.rnames[rs.zone_of]}'s "
                             "zone")
                continue
            if rs.reason not in ("", "zone"):
                waits.append(f"{S.rnames[k]} {where}: {rs.reason}")
            if term is None:
                continue
            refs = sorted(term.refs)
            for x, _ in refs:
                if x != k:
                    G.add_edge(k, x)
            on = ", ".join(f"{S.rnames[x]}.{n}" for x, n in refs) or "nothing"
            waits.append(f"{S.rnames[k]} {where}: {term.show()} (refers to {on})")
        cyc = sorted({m for c in nx.simple_cycles(G) for m in c})
        if cyc:
            robots = tuple(S.rnames[m] for m in cyc)
        else:
            robots = tuple(S.rnames[m] for m in sorted(G.nodes)
                           if not D.R[m].done or any(G.has_edge(x, m) for x in G.nodes))
        how = ("no redo of the engine's ends it (Engine._awaited_again as a robot chooses, "
               "Engine._unblock at the stall): the task is blocked"
               if status == "blocked" else
               "no robot can move, and the engine sees no stall (a wait it does not read as "
               "one): it waits for ever")
        msg = (f"{', '.join(robots)} wait on each other" if cyc
               else f"{', '.join(robots)} wait on conditions no robot makes true")
        return Finding("deadlock", f"{msg}; {how}", trace, robots, tuple(waits), self.describe(D))


# -- the entry points --------------------------------------------------------------------------


def _kinds_for(spec: TaskSpec, kinds: tuple[str, ...] | None) -> tuple[str, ...]:
    allowed = tuple(k for k in KINDS if k != "add" or any(not o.present for o in spec.objects))
    if kinds is None:
        return allowed
    bad = [k for k in kinds if k not in KINDS]
    if bad:
        raise ValueError(f"unknown intervention kinds {bad}; kinds are {', '.join(KINDS)}")
    return tuple(k for k in KINDS if k in kinds)


def verify(spec: TaskSpec, *, interventions: int = 1, max_states: int = 200_000,
           kinds: tuple[str, ...] | None = None, transit: bool = False,
           free_adds: bool = True, linger: bool = True) -> VerifyReport:
    """Explore ``spec``'s abstract state space (module docstring) and report its deadlocks,
    zone overlaps and phases that never become active.

    interventions: the most person interventions on one trace (the Monte-Carlo draws one per
        episode). Adding an object declared ``present: false`` does not count when
        ``free_adds`` (the spec says a person will add it: part of the nominal flow).
    max_states: the most abstract states explored; reaching it sets ``truncated`` (and then no
        phase is reported unreachable: nothing is proved about the states not explored).
    kinds: the intervention kinds to draw from (default: every kind the Monte-Carlo allows for
        the task, :data:`KINDS`).
    transit: split each motion of an end effector into leaving and arriving (more interleavings;
        the conditions see the robot neither at its point nor at home in between).
    linger: a person may stay still in the cell after an act while the robots work on, and h_e
        may stop a waiting robot meanwhile (module docstring); off, every act ends with the
        person leaving at once.

    Deterministic: the same spec and options give the same report.
    """
    if interventions < 0:
        raise ValueError(f"interventions must be >= 0, got {interventions}")
    if max_states < 1:
        raise ValueError(f"max_states must be >= 1, got {max_states}")
    ks = _kinds_for(spec, kinds)
    V = _Verifier(spec, interventions, ks, transit, free_adds, linger)
    S = V.S
    init = V.encode(V.initial())
    index = {init: 0}
    parent: list[tuple[int, str]] = [(-1, "")]
    queue = deque([init])
    truncated = False
    transitions = 0
    dead: dict[tuple, Finding] = {}
    pairs = [(a, b, tuple(max(x, y) for x, y in zip(la, lb)),
              tuple(min(x, y) for x, y in zip(ha, hb)))
             for n, (a, la, ha) in enumerate(S.zones) for (b, lb, hb) in S.zones[n + 1:]]
    pairs = [(a, b, lo, hi) for a, b, lo, hi in pairs if all(x < y for x, y in zip(lo, hi))]
    overlap: dict[tuple[int, int], Finding] = {}

    def trace(n: int) -> tuple[str, ...]:
        out = []
        while n > 0:
            n, label = parent[n]
            out.append(label)
        return tuple(reversed(out))

    while queue:
        key = queue.popleft()
        n = index[key]
        D, status, succ = V.expand(key)
        transitions += len(succ)
        if status in ("blocked", "stuck"):
            f = V.deadlock(D, status, ())
            sig = (f.robots, f.conditions)
            if sig not in dead:
                dead[sig] = V.deadlock(D, status, trace(n))
        for a, b, lo, hi in pairs:
            if (a, b) in overlap:
                continue
            if _works_in(V, D, a, lo, hi) and _works_in(V, D, b, lo, hi):
                overlap[(a, b)] = Finding(
                    "zone-overlap", f"the zones of {S.rnames[a]} and {S.rnames[b]} overlap in "
                    f"[{list(lo)}, {list(hi)}], and both robots work inside the overlap",
                    trace(n), (S.rnames[a], S.rnames[b]), (), V.describe(D))
        for label, nxt in succ:
            if nxt in index:
                continue
            if len(index) >= max_states:
                truncated = True
                continue
            index[nxt] = len(parent)
            parent.append((n, label))
            queue.append(nxt)
    findings = list(dead.values())
    for a, b, lo, hi in pairs:
        findings.append(overlap.get((a, b)) or Finding(
            "zone-overlap", f"the zones of {S.rnames[a]} and {S.rnames[b]} overlap in "
            f"[{list(lo)}, {list(hi)}]; no explored state has both robots working inside it "
            "(each would wait outside the other's zone: Engine._zoned)", (),
            (S.rnames[a], S.rnames[b])))
    if not truncated:
        for k, rob in enumerate(S.robots):
            for s in rob.subs:
                for j in (1, 2, 3):
                    if (k, s.i, j) not in V.entered:
                        findings.append(_unreachable(rob, s, j, len(index), interventions))
    return VerifyReport(spec.name, len(index), truncated, tuple(findings), interventions,
                        max_states, transitions, ks)


def _unreachable(rob: _Robot, s: _Sub, j: int, states: int, interventions: int) -> Finding:
    """A phase never entered; its condition is the r̄ that holds the phase before it (the
    gate of an approach: the start, or the previous subtask's leave)."""
    if j == 1:
        before = rob.start if s.i == 1 else rob.subs[s.i - 2].terms[2]
        where = "start" if s.i == 1 else f"S{s.i - 1} leave"
    else:
        before = s.terms[j - 2]
        where = f"S{s.i} {PHASES[j - 2]}"
    cond = () if before is None else (f"{rob.name} {where}: {before.show()}",)
    return Finding("unreachable-phase", f"{rob.name} S{s.i} ({s.label}) {PHASES[j - 1]} never "
                   f"becomes active in {states} states (interventions <= {interventions})", (),
                   (rob.name,), cond)


def _works_in(V: _Verifier, D: _Dyn, k: int, lo, hi) -> bool:
    """Robot k's end effector, or where its decision sends it, lies in the box [lo, hi]."""
    S = V.S
    here = S.rpos(D.rloc[k], D.obj)
    if here is not None and in_aabb(here, lo, hi):
        return True
    rs = D.R[k]
    if rs.motion is not None:
        there = V._target_pos(D, rs.motion)
        return there is not None and in_aabb(there, lo, hi)
    if rs.reason == "zone" and not rs.between:
        s = S.robots[k].subs[rs.i - 1]
        there = S.kpos(s.key, D.obj)
        return there is not None and in_aabb(there, lo, hi)
    return False


def replay(spec: TaskSpec, trace: tuple[str, ...] | list[str], *, interventions: int = 1,
           kinds: tuple[str, ...] | None = None, transit: bool = False,
           free_adds: bool = True, linger: bool = True) -> Replayed:
    """Replay a trace of :func:`verify` (same options) event by event from the initial state;
    raise ValueError at an event that is not one of the state's successors."""
    V = _Verifier(spec, interventions, _kinds_for(spec, kinds), transit, free_adds, linger)
    key = V.encode(V.initial())
    for n, label in enumerate(trace):
        _, _, succ = V.expand(key)
        nxt = [t for lab, t in succ if lab == label]
        if len(nxt) != 1:
            raise ValueError(f"event {n + 1} {label!r} is not a successor here; successors are "
                             f"{[lab for lab, _ in succ]}")
        key = nxt[0]
    D, status, _ = V.expand(key)
    return Replayed(V.describe(D), status in ("blocked", "stuck"), status == "done")

