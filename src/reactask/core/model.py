"""A task spec compiled for ticking: entity indices, grasp points and r̄ as closures.

Predicates available in r̄ expressions (``S`` is a subtask reference ``ROBOT.i``, ``P`` a point:
an object ``name``, an object handle ``name.handle``, a subtask ``ROBOT.i`` (its object's grasp
point), a robot or a human; ``AGENT`` is a robot, a human, or ``human`` for any human):

    far(AGENT, P) / near(AGENT, P)       1(||x - p||) and its negation
    off_target(S) / at_target(S)         1(d^{i2}) of S and its negation
    away_from_home(S) / at_home(S)       1(d^{i3}) of S and its negation
    touched(P) / untouched(P)            some agent other than the robot evaluating is at P
    r(ROBOT, i, j)                       r_k^{ij} of Eq. (2), in the paper's notation
    c(ROBOT, i)                          c(o_k^i) of Eq. (17), read as "touched" (paper-notes)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable

from . import expr as E
from .geometry import box_distance
from .task import Pattern
from .types import _short

if TYPE_CHECKING:
    from .task import RobotSpec, SubtaskSpec, TaskSpec

Vec3 = tuple[float, float, float]
FAR_AWAY: Vec3 = (1e9, 1e9, 1e9)  # where an absent human is: every distance to it is "far"
# A robot reaches an object within tolerances.engage, and is only taken to have let go of it
# beyond this many times that: a grasp is never exactly at the grasp point, the object shifts in
# the hand, and a feature that switches at one threshold chatters (paper-notes N7). Predicates
# about another agent's contact (near, far, touched, c) use the "still engaged" threshold.
ENGAGE_HYSTERESIS = 2.0
# m: how far beyond everything the spec places (table, fixtures, robots, objects, targets, the
# people's start points) the cell reaches when ``workspace.bounds`` does not say. A pose outside
# the cell is implausible (a tracker fault): a robot or an object there is invalid, a person
# tracked there is unknown (reactask.core.presence).
CELL_MARGIN = 1.0


class Ctx:
    """Per-tick geometry: positions (and orientations) as Python lists, for cheap access;
    ``E[k]`` is the point robot k is engaged with (manipulating), as a point key, or None."""

    __slots__ = ("P", "Q", "E")

    def __init__(self, P: list, Q: list | None, E: list | None = None) -> None:
        self.P = P
        self.Q = Q
        self.E = E


PointFn = Callable[[Ctx], "list[float] | tuple[float, ...]"]
DistFn = Callable[[Ctx], float]
BoolFn = Callable[[Ctx], bool]


def rotate(q, v) -> tuple[float, float, float]:
    """Rotate vector v by unit quaternion q = (w, x, y, z)."""
    w, x, y, z = q
    vx, vy, vz = v
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    return (vx + w * tx + (y * tz - z * ty),
            vy + w * ty + (z * tx - x * tz),
            vz + w * tz + (x * ty - y * tx))


def _point(idx: int, offset: Vec3) -> PointFn:
    if offset == (0.0, 0.0, 0.0):
        return lambda c: c.P[idx]

    def fn(c: Ctx):
        p = c.P[idx]
        off = offset if c.Q is None else rotate(c.Q[idx], offset)
        return (p[0] + off[0], p[1] + off[1], p[2] + off[2])

    return fn


def _dist(a: PointFn, b: PointFn) -> DistFn:
    dist = math.dist
    return lambda c: dist(a(c), b(c))


def _box_dist(a: int, o: int, size: Vec3) -> DistFn:
    """Entity ``a``'s distance to the surface of object ``o``'s box (0 inside)."""
    def fn(c: Ctx) -> float:
        return box_distance(c.P[a], c.P[o], c.Q[o] if c.Q is not None else None, size)

    return fn


def _dist_fixed(a: PointFn, b: Vec3) -> DistFn:
    dist = math.dist
    return lambda c: dist(a(c), b)


# Compiled Boolean trees: ("const", v) | ("leaf", dist, tol, far) | ("not", t) | ("and", ts) |
# ("or", ts). A leaf is 1(dist - tol) when far, its negation otherwise.
Tree = tuple


def _to_fn(t: Tree) -> BoolFn:
    kind = t[0]
    if kind == "const":
        v = bool(t[1])
        return lambda c: v
    if kind == "leaf":
        _, d, tol, far = t
        if far:
            return lambda c: d(c) > tol
        return lambda c: d(c) <= tol
    if kind == "touch":
        _, d, tol, tol2, q, key, far = t

        def touching(c: Ctx) -> bool:
            v = d(c)
            return v <= tol or (v <= tol2 and c.E is not None and c.E[q] == key)

        if far:
            return lambda c: not touching(c)
        return touching
    if kind == "not":
        f = _to_fn(t[1])
        return lambda c: not f(c)
    fs = tuple(_to_fn(x) for x in t[1])
    if kind == "and":
        if len(fs) == 2:
            a, b = fs
            return lambda c: a(c) and b(c)

        def all_(c: Ctx) -> bool:
            for f in fs:
                if not f(c):
                    return False
            return True

        return all_
    if len(fs) == 2:
        a, b = fs
        return lambda c: a(c) or b(c)

    def any_(c: Ctx) -> bool:
        for f in fs:
            if f(c):
                return True
        return False

    return any_


def _literals(t: Tree, negated: bool, out: list, skip: frozenset | set = frozenset()) -> None:
    """Distances in t, each with whether a *decrease* of it is the 'contributing' change;
    none of ``skip``.

    Eq. (10) counts 1(-φ̇) for a feature that enters positively; the note after it flips the sign
    for a feature under a NOT.
    """
    kind = t[0]
    if kind == "leaf":
        if t[1] not in skip:
            out.append((t[1], t[3] != negated))
    elif kind == "touch":
        out.append((t[1], t[6] != negated))
    elif kind == "not":
        _literals(t[1], not negated, out, skip)
    elif kind in ("and", "or"):
        for x in t[1]:
            _literals(x, negated, out, skip)


@dataclass
class CompiledSubtask:
    """S_k^i with everything resolved to indices and closures."""

    robot: int  # entity index of the robot
    i: int  # 1-based
    spec: "SubtaskSpec"
    obj: int  # entity index of the object
    obj_name: str
    offset: Vec3
    engage: PointFn  # grasp/contact point of the object: o_k^i in d^{i1}
    target: Vec3  # o_k^{i*} (object origin); an offset in ``rel``'s frame when that is set
    target_engage: Vec3  # where the end effector is when the object is at its target
    home: Vec3  # y_k^i
    grasps: bool
    rbar: tuple[BoolFn | None, BoolFn | None, BoolFn | None]
    rbar2_literals: tuple[tuple[DistFn, bool], ...]  # φ_l of r̄^{i2}, for h_e (Eq. 10)
    deps: frozenset[int]  # entity indices whose poses the features read
    rel: int | None = None  # entity index of the object the target is relative to
    engage_key: tuple = ()  # identifies the grasp point (object, offset) for contact tests
    target_key: tuple = ()  # what "the same target" means for Eq. (8)'s silencing
    # per phase, the subtasks (robot index, i) its r̄ refers to: whom a wait in it waits on
    rbar_refs: tuple[frozenset, frozenset, frozenset] = (frozenset(), frozenset(), frozenset())

    @property
    def push_axis(self) -> Vec3 | None:
        """For a push: the way it presses, from its contact point toward the object's centre,
        in the object's frame (paper-notes N30); None for every other pattern."""
        if self.spec.pattern is not Pattern.PUSH:
            return None
        ox, oy, oz = self.offset
        return (-ox, -oy, -oz)

    def target_now(self, c: Ctx) -> Vec3:
        """o_k^{i*} at this tick (moves with ``rel`` when the target is relative)."""
        if self.rel is None:
            return self.target
        p = c.P[self.rel]
        off = self.target if c.Q is None else rotate(c.Q[self.rel], self.target)
        return (p[0] + off[0], p[1] + off[1], p[2] + off[2])

    def target_engage_now(self, c: Ctx) -> Vec3:
        if self.rel is None:
            return self.target_engage
        t = self.target_now(c)
        d = self.target_engage
        base = self.target
        return (t[0] + d[0] - base[0], t[1] + d[1] - base[1], t[2] + d[2] - base[2])


@dataclass
class CompiledRobot:
    name: str
    idx: int
    home: Vec3
    subtasks: list[CompiledSubtask]
    start: BoolFn | None  # r̄^{03}
    start_deps: frozenset[int] = field(default_factory=frozenset)
    start_refs: frozenset = field(default_factory=frozenset)  # subtasks r̄^{03} refers to
    # per subtask, the later subtasks of this robot on the same object
    later_same_object: list[list[CompiledSubtask]] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.later_same_object = [[u for u in self.subtasks[n + 1:] if u.obj == st.obj]
                                  for n, st in enumerate(self.subtasks)]


class TaskModel:
    """A :class:`TaskSpec` resolved to entity indices (robots, then humans, then objects)."""

    def __init__(self, spec: "TaskSpec") -> None:
        from .task import SpecError

        self.spec = spec
        self.robot_names = [r.name for r in spec.robots]
        self.human_names = [h.name for h in spec.humans]
        self.object_names = [o.name for o in spec.objects]
        self.entities: list[str] = self.robot_names + self.human_names + self.object_names
        self.index = {name: k for k, name in enumerate(self.entities)}
        self.n_robots = len(self.robot_names)
        self.human_idx = list(range(self.n_robots, self.n_robots + len(self.human_names)))
        self.object_idx = list(range(self.n_robots + len(self.human_names), len(self.entities)))
        self.objects = {o.name: o for o in spec.objects}
        self._robot_specs = {r.name: r for r in spec.robots}
        self._SpecError = SpecError
        self.uses_contact = False  # some r̄ asks whether a robot is engaged with a point
        self._refs: set | None = None  # subtasks the term being compiled refers to
        self.last_refs: frozenset = frozenset()
        self._named: set[int] = set()  # robots a term names (far(A2, O1), ...)
        self._robot_only: set = set()  # distances only robots change (at_home, away_from_home)
        self._links: list[set[int]] = [set() for _ in spec.robots]  # robot -> robots its r̄ read
        tol = spec.tolerances
        self.tol = tol
        self.bounds = cell_bounds(spec)
        # Pass 1: geometry of every subtask (needed to resolve references in pass 2).
        self._geom: dict[tuple[str, int], tuple[PointFn, Vec3, Vec3, Vec3, int, tuple]] = {}
        for r in spec.robots:
            for i, s in enumerate(r.subtasks, start=1):
                o = self.objects[s.object]
                off = o.handles[s.handle] if s.handle else (0.0, 0.0, 0.0)
                oi = self.index[s.object]
                tgt_eng: Vec3 = tuple(a + b for a, b in  # type: ignore[assignment]
                                      zip(s.target, rotate(o.orientation, off)))
                self._geom[(r.name, i)] = (_point(oi, off), s.target, tgt_eng,
                                           s.home or r.home, oi, (oi, tuple(off)))
        self.robots: list[CompiledRobot] = []
        for k, r in enumerate(spec.robots):
            subs = []
            for i, s in enumerate(r.subtasks, start=1):
                subs.append(self._compile_subtask(k, r, i, s))
            start_fn: Callable | None = None
            start_deps: frozenset[int] = frozenset()
            start_refs: frozenset = frozenset()
            if r.start is not None:
                tree, deps = self._compile_term(k, r.start, f"robots.{r.name}.start")
                start_fn, start_deps, start_refs = _to_fn(tree), frozenset(deps), self.last_refs
            self.robots.append(CompiledRobot(r.name, k, r.home, subs, start_fn, start_deps,
                                             start_refs=start_refs))
        self.related = self._relate(spec)

    def _relate(self, spec: "TaskSpec") -> tuple[frozenset[int], ...]:
        """Per robot, the robots its collaboration conditions connect it to (itself included):
        the connected component of "an r̄ of one names the other or one of its subtasks", and of
        "both handle the same object". Cut-points are ordered only within one (paper-notes N11).
        """
        n = self.n_robots
        parent = list(range(n))

        def find(a: int) -> int:
            while parent[a] != a:
                parent[a] = parent[parent[a]]
                a = parent[a]
            return a

        def join(a: int, b: int) -> None:
            parent[find(a)] = find(b)

        for k, linked in enumerate(self._links):
            for m in linked:
                join(k, m)
        handled: dict[str, int] = {}
        for k, r in enumerate(spec.robots):
            for s in r.subtasks:
                for name in (s.object, s.relative_to):
                    if name is not None:
                        join(k, handled.setdefault(name, k))
        return tuple(frozenset(m for m in range(n) if find(m) == find(k)) for k in range(n))

    # -- compilation -----------------------------------------------------------------------

    def _compile_subtask(self, k: int, r: "RobotSpec", i: int, s: "SubtaskSpec"
                         ) -> CompiledSubtask:
        engage, target, tgt_eng, home, oi, key = self._geom[(r.name, i)]
        o = self.objects[s.object]
        off = o.handles[s.handle] if s.handle else (0.0, 0.0, 0.0)
        deps = {k, oi}
        fns: list[BoolFn | None] = []
        lits: list[tuple[DistFn, bool]] = []
        refs: list[frozenset] = []
        for j, term in enumerate(s.collaboration, start=1):
            if term is None:
                fns.append(None)
                refs.append(frozenset())
                continue
            name = ("approach", "manipulate", "leave")[j - 1]
            tree, d = self._compile_term(k, term, f"robots.{r.name}.subtasks[{i}].{name}")
            refs.append(self.last_refs)
            deps |= d
            fns.append(_to_fn(tree))
            if j == 2:
                _literals(tree, False, lits, self._robot_only)
        rel = None
        if s.relative_to is not None:
            rel = self.index[s.relative_to]
            deps.add(rel)
        return CompiledSubtask(
            robot=k, i=i, spec=s, obj=oi, obj_name=s.object, offset=off, engage=engage,
            target=target, target_engage=tgt_eng, home=home, grasps=s.pattern.grasps,
            rbar=(fns[0], fns[1], fns[2]), rbar2_literals=tuple(lits), deps=frozenset(deps),
            rel=rel, engage_key=key, rbar_refs=(refs[0], refs[1], refs[2]),
            target_key=(s.relative_to, tuple(round(v, 4) for v in s.target)))

    def _compile_term(self, k: int, term, path: str) -> tuple[Tree, set[int]]:
        try:
            tree = E.parse(term.text)
        except E.ExprError as e:
            raise self._SpecError(path, f"bad expression {_short(term.text)} at column "
                                        f"{e.column + 1}: {e.message}") from None
        deps: set[int] = set()
        self._refs = set()
        self._named = set()
        compiled = self._compile(tree, k, deps, path, term.text)
        self.last_refs = frozenset(self._refs)
        self._links[k] |= {m for m, _ in self._refs} | self._named
        self._refs = None
        if term.until:
            compiled = ("not", compiled)
        return compiled, deps

    def _compile(self, e: E.Expr, k: int, deps: set[int], path: str, text: str) -> Tree:
        if isinstance(e, E.Const):
            return ("const", e.value)
        if isinstance(e, E.Not):
            inner = self._compile(e.item, k, deps, path, text)
            if inner[0] == "leaf":
                return ("leaf", inner[1], inner[2], not inner[3])
            if inner[0] == "touch":
                return inner[:6] + (not inner[6],)
            return ("not", inner)
        if isinstance(e, (E.And, E.Or)):
            kind = "and" if isinstance(e, E.And) else "or"
            return (kind, tuple(self._compile(x, k, deps, path, text) for x in e.items))
        try:
            return self._call(e, k, deps)
        except _RefError as err:
            raise self._SpecError(path, f"in {_short(text)} at column {e.column + 1}: {err}"
                                  ) from None

    def _call(self, e: E.Call, k: int, deps: set[int]) -> Tree:
        name, args = e.name, e.args
        tol = self.tol

        def need(n: int) -> None:
            if len(args) != n:
                raise _RefError(f"{name}() takes {n} argument{'s' if n > 1 else ''}, "
                                f"got {len(args)}")

        if name in ("far", "near"):
            need(2)
            return self._agent_near(args[0], *self._resolve_point(args[1], deps), deps,
                                    far=(name == "far"))
        if name in ("off_target", "at_target"):
            need(1)
            rk, i = self._resolve_subtask(args[0])
            engage, target, _, _, oi, _ = self._geom[(rk, i)]
            deps.add(oi)
            s = self._robot_specs[rk].subtasks[i - 1]
            if s.relative_to is None:
                d = _dist_fixed(_point(oi, (0.0, 0.0, 0.0)), target)
            else:
                deps.add(self.index[s.relative_to])
                d = _dist(_point(oi, (0.0, 0.0, 0.0)), _point(self.index[s.relative_to], target))
            return ("leaf", d, tol.target, name == "off_target")
        if name in ("away_from_home", "at_home"):
            need(1)
            rk, i = self._resolve_subtask(args[0])
            ri = self.index[rk]
            deps.add(ri)
            home = self._geom[(rk, i)][3]
            d = _dist_fixed(_point(ri, (0.0, 0.0, 0.0)), home)
            # only a robot moves a robot to or from its home: no person contributes to it
            # (h_e, Eq. 10; paper-notes N25)
            self._robot_only.add(d)
            return ("leaf", d, tol.home, name == "away_from_home")
        if name in ("touched", "untouched"):
            need(1)
            return self._touched(*self._resolve_point(args[0], deps), k, deps,
                                 touched=(name == "touched"))
        if name == "c":
            need(2)
            rk, i = self._resolve_subtask(f"{args[0]}.{args[1]}")
            deps.add(self._geom[(rk, i)][4])
            g = self._geom[(rk, i)]
            return self._touched(g[0], g[5], k, deps, touched=True)
        if name == "r":
            need(3)
            if args[2] not in ("1", "2", "3"):
                raise _RefError(f"r() phase must be 1, 2 or 3, got {args[2]!r}")
            if args[1] == "0":  # r_k^0 = 0 by definition (Sec. III.B)
                return ("const", False)
            ref = f"{args[0]}.{args[1]}"
            j = int(args[2])
            if j == 1:
                return self._agent_near(args[0], *self._resolve_point(ref, deps), deps, far=True)
            return self._call(E.Call("off_target" if j == 2 else "away_from_home", (ref,),
                                     e.column), k, deps)
        raise _RefError(f"unknown predicate {name!r}; known: far, near, off_target, "
                        f"at_target, away_from_home, at_home, touched, untouched, r, c")

    def _contact_leaf(self, a: int, point: PointFn, key: tuple | None, far: bool) -> Tree:
        d = _dist(_point(a, (0.0, 0.0, 0.0)), point)
        if a >= self.n_robots:
            if key is not None and key[1] == (0.0, 0.0, 0.0):
                # A person touches an object anywhere on it, not at its centre: the distance
                # is to its box (paper-notes N22). A handle stays a point.
                d = _box_dist(a, key[0], self.objects[self.entities[key[0]]].size)
            return ("leaf", d, self.tol.contact, far)
        if key is None:
            return ("leaf", d, self.tol.engage, far)
        self.uses_contact = True
        return ("touch", d, self.tol.engage, ENGAGE_HYSTERESIS * self.tol.engage, a, key, far)

    def _agent_near(self, agent: str, point: PointFn, key: tuple | None, deps: set[int],
                    far: bool) -> Tree:
        if agent == "human":
            idxs = self.human_idx
            if not idxs:
                raise _RefError("this task has no human")
        elif agent in self.index and self.index[agent] < self.n_robots + len(self.human_names):
            idxs = [self.index[agent]]
            if idxs[0] < self.n_robots:
                self._named.add(idxs[0])
        else:
            raise _RefError(f"{agent!r} is not a robot or a human of this task")
        leaves = []
        for a in idxs:
            deps.add(a)
            leaves.append(self._contact_leaf(a, point, key, far))
        if len(leaves) == 1:
            return leaves[0]
        return ("and" if far else "or", tuple(leaves))

    def _touched(self, point: PointFn, key: tuple | None, k: int, deps: set[int],
                 touched: bool) -> Tree:
        leaves = []
        for a in range(self.n_robots + len(self.human_names)):
            if a == k:
                continue
            deps.add(a)
            leaves.append(self._contact_leaf(a, point, key, not touched))
        if not leaves:
            return ("const", not touched)
        if len(leaves) == 1:
            return leaves[0]
        return ("or" if touched else "and", tuple(leaves))

    def _resolve_subtask(self, ref: str) -> tuple[str, int]:
        parts = ref.split(".")
        if len(parts) == 2 and parts[0] in self._robot_specs and parts[1].isdigit():
            i = int(parts[1])
            n = len(self._robot_specs[parts[0]].subtasks)
            if not 1 <= i <= n:
                raise _RefError(f"{ref!r}: robot {parts[0]} has subtasks 1..{n}")
            if self._refs is not None:
                self._refs.add((self.robot_names.index(parts[0]), i))
            return parts[0], i
        raise _RefError(f"{ref!r} is not a subtask reference ROBOT.i")

    def _resolve_point(self, ref: str, deps: set[int]) -> tuple[PointFn, tuple | None]:
        """A point and its key (object, offset), or None for an agent's own point."""
        parts = ref.split(".")
        if len(parts) == 2 and parts[0] in self._robot_specs and parts[1].isdigit():
            rk, i = self._resolve_subtask(ref)
            g = self._geom[(rk, i)]
            deps.add(g[4])
            return g[0], g[5]
        if parts[0] in self.objects:
            o = self.objects[parts[0]]
            oi = self.index[parts[0]]
            deps.add(oi)
            if len(parts) == 1:
                return _point(oi, (0.0, 0.0, 0.0)), (oi, (0.0, 0.0, 0.0))
            if len(parts) == 2 and parts[1] in o.handles:
                off = o.handles[parts[1]]
                return _point(oi, off), (oi, tuple(off))
            have = ", ".join(sorted(o.handles)) or "none"
            raise _RefError(f"{ref!r}: object {parts[0]} has no handle {parts[-1]!r} "
                            f"(it has: {have})")
        if len(parts) == 1 and parts[0] in self.index:
            a = self.index[parts[0]]
            deps.add(a)
            if a < self.n_robots:
                self._named.add(a)
            return _point(a, (0.0, 0.0, 0.0)), None
        raise _RefError(f"{ref!r} is not an object, object.handle, ROBOT.i, robot or human")


class _RefError(Exception):
    pass


def cell_bounds(spec: "TaskSpec") -> tuple[Vec3, Vec3]:
    """The cell as an axis-aligned box (lo, hi), metres: ``workspace.bounds: {min, max}``, or
    everything the spec places, grown by :data:`CELL_MARGIN` on every side."""
    from .task import SpecError, _vec

    ws = spec.workspace if isinstance(spec.workspace, dict) else {}
    given = ws.get("bounds")
    if given is not None:
        if not isinstance(given, dict) or set(given) != {"min", "max"}:
            raise SpecError("workspace.bounds", "expected {min: [x, y, z], max: [x, y, z]}")
        lo = _vec("workspace.bounds.min", given["min"])
        hi = _vec("workspace.bounds.max", given["max"])
        if not all(a < b for a, b in zip(lo, hi)):
            raise SpecError("workspace.bounds", "min must be below max on every axis")
        return lo, hi  # type: ignore[return-value]
    pts: list[tuple[float, ...]] = []
    for r in spec.robots:
        pts.append(r.home)
        if r.base is not None:
            pts.append(r.base)
        for st in r.subtasks:
            if st.home is not None:
                pts.append(st.home)
            if st.relative_to is None:
                pts.append(st.target)
    for o in spec.objects:
        half = max(o.size) / 2.0
        pts += [tuple(v - half for v in o.position), tuple(v + half for v in o.position)]
    for h in spec.humans:
        if h.start is not None:
            pts.append(h.start)
    # The table and fixtures are not validated yet (free-form workspace): a malformed entry
    # adds no point rather than failing here.
    boxes = [ws.get("table")] + list((ws.get("fixtures") or {}).values()
                                     if isinstance(ws.get("fixtures"), dict) else [])
    for b in boxes:
        try:
            c = _vec("", b.get("center", b.get("position")))  # type: ignore[union-attr]
            halves = [v / 2.0 for v in
                      _vec("", b.get("size", (0.0, 0.0, 0.0)))]  # type: ignore[union-attr]
        except (SpecError, AttributeError):
            continue
        pts += [tuple(a - h for a, h in zip(c, halves)),
                tuple(a + h for a, h in zip(c, halves))]
    lo = tuple(min(p[a] for p in pts) - CELL_MARGIN for a in range(3))
    hi = tuple(max(p[a] for p in pts) + CELL_MARGIN for a in range(3))
    return lo, hi  # type: ignore[return-value]
