"""A task's structure as a graph: who waits on whom, before any cell runs.

:func:`task_graph` turns a :class:`~reactask.core.task.TaskSpec` into a :class:`TaskGraph`:

* **nodes**: per robot its start gate r̄^{03} (if it has one, id ``"A2.start"``) and, for each
  subtask i, its three phases (ids ``"A1.2.approach"``, ``"A1.2.manipulate"``,
  ``"A1.2.leave"``); plus one node per human (id: the human's name) and, where a condition needs
  them, ``"any"`` (any agent other than the robot that waits) and whole robots (id: the robot's
  name, for a condition that reads a robot's pose but no phase of it).
* **conditions**: one per r̄ term (and start gate), numbered 1, 2, ... in lane order: the phase
  that waits, the expression as written, ``until`` or ``while``, and every node the expression
  reads (its own robot's phases included).
* **edges**: for every condition, one edge from each node of *another* agent that it reads to
  the phase that waits, labelled with the expression and the predicates behind the edge.
* **matrix**: the human agent coefficient matrix Ω_H as rows ``feature pattern -> j*``
  (Table I's rows for the built-ins, a compact cover of the truth table for any other).
* per robot its ``zone`` (the box no other arm is sent into), if the spec gives one.

Which phase a predicate reads (its argument ``R.i`` is subtask i of robot R):

=============================================  =================================================
predicate                                      node read
=============================================  =================================================
``at_target(R.i)``, ``off_target(R.i)``        ``R.i.manipulate``: its end puts the object there
``at_home(R.i)``, ``away_from_home(R.i)``      ``R.i.leave``: its end brings the robot home
``c(R, i)``                                    ``R.i.manipulate``: contact during manipulation
``r(R, i, j)``                                 ``R.i`` phase j (``r(R, 0, j)`` is 0: reads none)
``near(R, X.i)``, ``far(R, X.i)``              if R is X: ``X.i.approach`` (near) or
                                               ``X.i.leave`` (far: R has left it); else the
                                               approach of every subtask of R that engages the
                                               same point (object and handle), or the whole R
``near(R, O)``, ``near(R, O.handle)``          the approach of every subtask of R engaging that
                                               point, or the whole robot R
``near(R, A)`` (A an agent)                    the whole robots/humans R and A
``near(H, ...)``, ``near(human, ...)``         the human H (every human, for ``human``)
``touched(P)``, ``untouched(P)``               ``any``: any agent other than the one waiting
=============================================  =================================================

The expressions are parsed with :func:`reactask.core.expr.parse` and walked with
:func:`reactask.core.expr.calls`; the spec is already resolved and validated (a
:class:`TaskSpec` compiles its :class:`~reactask.core.model.TaskModel` on construction), so every
name here exists. The subtasks found are those :attr:`CompiledSubtask.rbar_refs` and
:attr:`CompiledRobot.start_refs` hold; this module adds which *phase* of them is read.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Any

from ..core.expr import calls, parse
from ..core.reaction import TABLE_I, CoefficientMatrix, MatrixError
from ..core.task import CollabTerm, RobotSpec, SubtaskSpec, TaskSpec
from ..core.types import Phase

__all__ = ["Condition", "Edge", "Lane", "MatrixRow", "MatrixInfo", "Node", "TaskGraph",
           "FEATURES", "matrix_info", "task_graph"]

PHASES: tuple[str, ...] = tuple(p.label for p in Phase)
"""approach, manipulate, leave: the phases of a subtask, j = 1, 2, 3."""

FEATURES: tuple[str, ...] = (
    "S_k^i not completed",
    "A_k not engaged with O_k^i",
    "the human not engaged with O_k^i",
    "a previous subtask is active again",
)
"""What f1..f4 = 1 mean (Sec. IV.B)."""


@dataclass(frozen=True)
class Node:
    """One node of the graph.

    Attributes:
        id: ``"A1.2.manipulate"`` (a phase), ``"A2.start"`` (a start gate), a human's or a
            robot's name (the whole agent), or ``"any"`` (any agent other than the one waiting).
        kind: ``"phase"``, ``"start"``, ``"human"``, ``"robot"`` or ``"any"``.
        robot: the robot a phase or start gate belongs to (None for the others).
        subtask: 1-based subtask index of a phase, 0 for a start gate, None for the others.
        phase: ``"approach"``, ``"manipulate"`` or ``"leave"`` for a phase, None for the others.
        label: the subtask's label, ``"S2 place YL on the bar"`` (a start gate: ``"start"``;
            an agent: its name).
        pattern: the subtask's manipulation pattern (``"pick-and-place"``, ...), or None.
        object: the object the subtask manipulates, or None.
        handle: the handle it engages the object at, or None (its centre).
        present: False for an object a person adds at run time (``present: false``).
    """

    id: str
    kind: str
    robot: str | None = None
    subtask: int | None = None
    phase: str | None = None
    label: str = ""
    pattern: str | None = None
    object: str | None = None
    handle: str | None = None
    present: bool = True


@dataclass(frozen=True)
class Condition:
    """One r̄ term (or start gate): what holds the phase ``target``.

    Attributes:
        number: 1-based, in lane order (robots, start gate first, then subtasks and phases):
            the ``[n]`` of a drawing's footnotes.
        target: the node id of the phase that waits (or of the start gate).
        text: the expression as written in the spec.
        mode: ``"until"`` (the phase may end once ``text`` holds) or ``"while"`` (it goes on
            while ``text`` holds).
        reads: every node id the expression reads, its own robot's included, in the order first
            read.
    """

    number: int
    target: str
    text: str
    mode: str
    reads: tuple[str, ...]


@dataclass(frozen=True)
class Edge:
    """The waiting phase ``target`` reads the node ``source`` of another agent.

    Attributes:
        source: node id read (a phase of another robot, a human, ``"any"``, a whole robot).
        target: node id of the phase (or start gate) that waits.
        text: the whole expression of the condition.
        mode: ``"until"`` or ``"while"``.
        predicates: the calls of ``text`` that read ``source``, as written back
            (``"c(A2, 3)"``).
        condition: the number of the :class:`Condition` the edge belongs to.
    """

    source: str
    target: str
    text: str
    mode: str
    predicates: tuple[str, ...]
    condition: int


@dataclass(frozen=True)
class Lane:
    """One robot: its start gate and phases in sequence, and its zone.

    Attributes:
        robot: the robot's name.
        start: node id of the start gate, or None when the robot starts at once.
        phases: node ids of its phases, S1 approach, manipulate, leave, S2 approach, ...
        subtasks: the subtask labels, ``"S1 lay bar"``, ... (one per subtask).
        zone: ``(min, max)`` corners of the box given to this arm, or None.
    """

    robot: str
    start: str | None
    phases: tuple[str, ...]
    subtasks: tuple[str, ...]
    zone: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None


@dataclass(frozen=True)
class MatrixRow:
    """One row of Ω_H's truth table: features (``"1,0,-,0"``, ``-`` for either) -> phase j*.

    ``phase`` is 0 (``phase_label`` ``"none"``) where the matrix selects no phase (only a
    printed Eq. (15)/(16) can).
    """

    pattern: str
    phase: int
    phase_label: str


@dataclass(frozen=True)
class MatrixInfo:
    """The human agent coefficient matrix of the task.

    Attributes:
        name: the matrix's name (``"omega3"``, ``"custom"``, ...).
        n_features: how many of f1..f4 it reads.
        builtin: k when the table is Ω_H^k of Table I, else None.
        features: what each feature it reads means when it is 1.
        rows: the truth table, Table I's rows for a built-in.
    """

    name: str
    n_features: int
    builtin: int | None
    features: tuple[str, ...]
    rows: tuple[MatrixRow, ...]


@dataclass(frozen=True)
class TaskGraph:
    """What each phase of a task waits on, and the human agent matrix (:func:`task_graph`)."""

    task: str
    lanes: tuple[Lane, ...]
    humans: tuple[str, ...]
    nodes: tuple[Node, ...]
    conditions: tuple[Condition, ...]
    edges: tuple[Edge, ...]
    matrix: MatrixInfo
    description: str = ""
    _index: dict[str, Node] = field(default_factory=dict, init=False, repr=False,
                                    compare=False)

    def __post_init__(self) -> None:
        self._index.update({n.id: n for n in self.nodes})

    def node(self, node_id: str) -> Node:
        """The node with id ``node_id`` (KeyError if none)."""
        return self._index[node_id]

    def edges_into(self, node_id: str) -> tuple[Edge, ...]:
        """The edges whose target is ``node_id``."""
        return tuple(e for e in self.edges if e.target == node_id)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able data (lists, dicts, str, int, float, bool, None): what
        :mod:`reactask.viz.taskgraph` draws and ``reactask graph --json`` prints."""
        return {
            "task": self.task,
            "description": self.description,
            "lanes": [{"robot": ln.robot, "start": ln.start, "phases": list(ln.phases),
                       "subtasks": list(ln.subtasks),
                       "zone": None if ln.zone is None else {"min": list(ln.zone[0]),
                                                             "max": list(ln.zone[1])}}
                      for ln in self.lanes],
            "humans": list(self.humans),
            "nodes": [{"id": n.id, "kind": n.kind, "robot": n.robot, "subtask": n.subtask,
                       "phase": n.phase, "label": n.label, "pattern": n.pattern,
                       "object": n.object, "handle": n.handle, "present": n.present}
                      for n in self.nodes],
            "conditions": [{"number": c.number, "target": c.target, "text": c.text,
                            "mode": c.mode, "reads": list(c.reads)} for c in self.conditions],
            "edges": [{"source": e.source, "target": e.target, "text": e.text, "mode": e.mode,
                       "predicates": list(e.predicates), "condition": e.condition}
                      for e in self.edges],
            "matrix": {"name": self.matrix.name, "n_features": self.matrix.n_features,
                       "builtin": self.matrix.builtin, "features": list(self.matrix.features),
                       "rows": [{"pattern": r.pattern, "phase": r.phase,
                                 "phase_label": r.phase_label} for r in self.matrix.rows]},
        }


# -- the human agent matrix ---------------------------------------------------------------------


def _phase_of(m: CoefficientMatrix, bits: tuple[int, ...]) -> int:
    try:
        return m.phase(bits)
    except MatrixError:
        return 0


def _compact_rows(m: CoefficientMatrix) -> list[tuple[str, int]]:
    """A small cover of the truth table: cubes (``1,-,0``) of equal j*, merged as far as they go
    (prime implicants), taken greedily, in the order of the first combination each covers."""
    n = m.n_features
    combos = list(itertools.product((0, 1), repeat=n))
    phase = {b: _phase_of(m, b) for b in combos}
    cubes: set[tuple[tuple[str, ...], int]] = {(tuple(map(str, b)), phase[b]) for b in combos}
    primes: set[tuple[tuple[str, ...], int]] = set()
    while cubes:
        merged: set[tuple[tuple[str, ...], int]] = set()
        used: set[tuple[tuple[str, ...], int]] = set()
        for a, b in itertools.combinations(sorted(cubes), 2):
            if a[1] != b[1]:
                continue
            diff = [k for k in range(n) if a[0][k] != b[0][k]]
            if len(diff) == 1 and "-" not in (a[0][diff[0]], b[0][diff[0]]):
                cells = list(a[0])
                cells[diff[0]] = "-"
                merged.add((tuple(cells), a[1]))
                used |= {a, b}
        primes |= cubes - used
        cubes = merged

    def covers(cube: tuple[str, ...], b: tuple[int, ...]) -> bool:
        return all(c == "-" or int(c) == v for c, v in zip(cube, b))

    left = set(combos)
    chosen: list[tuple[tuple[str, ...], int]] = []
    while left:
        best = max(sorted(primes), key=lambda p: sum(covers(p[0], b) for b in left))
        chosen.append(best)
        left -= {b for b in left if covers(best[0], b)}
    # Table I's order: f4 = 0 before f4 = 1, then f1, f2, f3 descending ("-" between 1 and 0)
    def order(p: tuple[tuple[str, ...], int]) -> tuple[float, ...]:
        v = [0.5 if c == "-" else float(c) for c in p[0]]
        return tuple([v[3]] if n == 4 else []) + tuple(-x for x in v[:3])

    chosen.sort(key=order)
    return [(",".join(cells), ph) for cells, ph in chosen]


def matrix_info(m: CoefficientMatrix) -> MatrixInfo:
    """The rows of a human agent coefficient matrix: Table I's for Ω_H^1..3 (recognised by
    their truth table, whatever their name), a compact cover of the table for any other."""
    builtin = None
    rows: list[tuple[str, int]] | None = None
    for k, table_rows in TABLE_I.items():
        ref = CoefficientMatrix.from_truth_table(f"omega{k}", table_rows)
        if ref.n_features == m.n_features and ref.table == m.table:
            builtin, rows = k, [(p, ph) for p, ph in table_rows]
            break
    if rows is None:
        rows = _compact_rows(m)
    return MatrixInfo(
        name=m.name, n_features=m.n_features, builtin=builtin,
        features=FEATURES[:m.n_features],
        rows=tuple(MatrixRow(p, ph, PHASES[ph - 1] if ph else "none") for p, ph in rows))


# -- the graph ---------------------------------------------------------------------------------


def _subtask_label(i: int, s: SubtaskSpec) -> str:
    what = s.label or f"{s.pattern.value} {s.object}"
    return f"S{i} {what}"


def _phase_id(robot: str, i: int, j: int) -> str:
    return f"{robot}.{i}.{PHASES[j - 1]}"


class _Reader:
    """Maps the predicate calls of one spec's expressions to the nodes they read."""

    def __init__(self, spec: TaskSpec, any_id: str) -> None:
        self.spec = spec
        self.robots: dict[str, RobotSpec] = {r.name: r for r in spec.robots}
        self.humans = [h.name for h in spec.humans]
        self.objects = {o.name: o for o in spec.objects}
        self.any_id = any_id

    def _key(self, obj: str, handle: str | None) -> tuple[str, tuple[float, ...]]:
        """What "the same point" means: the object and the offset of the handle (the key of
        :meth:`TaskModel._contact_leaf`)."""
        o = self.objects[obj]
        off = o.handles[handle] if handle else (0.0, 0.0, 0.0)
        return obj, tuple(round(v, 6) for v in off)

    def _subtask_ref(self, ref: str) -> tuple[str, int] | None:
        parts = ref.split(".")
        if len(parts) == 2 and parts[0] in self.robots and parts[1].isdigit():
            return parts[0], int(parts[1])
        return None

    def _point_key(self, ref: str) -> tuple[str, tuple[float, ...]] | None:
        """The key of a point written as ``X.i``, ``O`` or ``O.handle`` (None for an agent)."""
        sub = self._subtask_ref(ref)
        if sub is not None:
            s = self.robots[sub[0]].subtasks[sub[1] - 1]
            return self._key(s.object, s.handle)
        parts = ref.split(".")
        if parts[0] in self.objects:
            return self._key(parts[0], parts[1] if len(parts) == 2 else None)
        return None

    def _agent(self, name: str) -> list[str]:
        if name == "human":
            return list(self.humans)
        return [name] if name in self.robots or name in self.humans else []

    def _engaging(self, robot: str, key: tuple[str, tuple[float, ...]]) -> list[str]:
        """The approach of every subtask of ``robot`` that engages the point ``key``."""
        return [_phase_id(robot, i, 1) for i, s in enumerate(self.robots[robot].subtasks, 1)
                if self._key(s.object, s.handle) == key]

    def reads(self, name: str, args: tuple[str, ...]) -> list[str]:
        """The node ids one call reads (see the module's table)."""
        if name in ("at_target", "off_target", "at_home", "away_from_home"):
            sub = self._subtask_ref(args[0])
            if sub is None:
                return []
            return [_phase_id(sub[0], sub[1], 2 if name in ("at_target", "off_target") else 3)]
        if name == "c":
            return [_phase_id(args[0], int(args[1]), 2)]
        if name == "r":
            if args[1] == "0":  # r_k^0 = 0 (Sec. III.B): a constant
                return []
            return [_phase_id(args[0], int(args[1]), int(args[2]))]
        if name in ("touched", "untouched"):
            return [self.any_id]
        if name in ("near", "far"):
            agent, point = args
            if agent not in self.robots:
                return self._agent(agent)
            sub = self._subtask_ref(point)
            if sub is not None and sub[0] == agent:
                # near: the approach brought R there; far: R is away again only once its
                # leave began (packing's "far(A2, A2.1)": A2 has left c1)
                return [_phase_id(agent, sub[1], 1 if name == "near" else 3)]
            key = self._point_key(point)
            if key is None:  # a point that is an agent: both agents, whole
                return [agent] + [a for a in self._agent(point) if a != agent]
            return self._engaging(agent, key) or [agent]
        return []

    def robot_of(self, node_id: str) -> str | None:
        """The robot a node belongs to (a phase, a start gate, a whole robot), else None."""
        head = node_id.split(".")[0]
        return head if head in self.robots else None


def _call_text(name: str, args: tuple[str, ...]) -> str:
    return f"{name}({', '.join(args)})"


def task_graph(spec: TaskSpec) -> TaskGraph:
    """The structure of ``spec`` as a :class:`TaskGraph`: phases in sequence per robot, the
    edges of its collaboration vectors r̄ and start gates, its Ω_H and its zones.

    See the module's docstring for which phase each predicate reads. Edges only join different
    agents; a condition that reads only its own robot has no edge but is still listed in
    :attr:`TaskGraph.conditions` (with ``reads``).
    """
    names = {r.name for r in spec.robots} | {h.name for h in spec.humans} | \
        {o.name for o in spec.objects}
    any_id = "any" if "any" not in names else "*"
    reader = _Reader(spec, any_id)
    nodes: list[Node] = []
    lanes: list[Lane] = []
    terms: list[tuple[str, str, CollabTerm]] = []  # (waiting node id, robot, term)
    for r in spec.robots:
        start_id = None
        if r.start is not None:
            start_id = f"{r.name}.start"
            nodes.append(Node(start_id, "start", robot=r.name, subtask=0, label="start"))
            terms.append((start_id, r.name, r.start))
        phase_ids: list[str] = []
        labels: list[str] = []
        for i, s in enumerate(r.subtasks, start=1):
            label = _subtask_label(i, s)
            labels.append(label)
            present = reader.objects[s.object].present
            for j, term in enumerate(s.collaboration, start=1):
                pid = _phase_id(r.name, i, j)
                phase_ids.append(pid)
                nodes.append(Node(pid, "phase", robot=r.name, subtask=i, phase=PHASES[j - 1],
                                  label=label, pattern=s.pattern.value, object=s.object,
                                  handle=s.handle, present=present))
                if term is not None:
                    terms.append((pid, r.name, term))
        lanes.append(Lane(r.name, start_id, tuple(phase_ids), tuple(labels), r.zone))
    for h in spec.humans:
        nodes.append(Node(h.name, "human", label=h.name))

    conditions: list[Condition] = []
    edges: list[Edge] = []
    extra: dict[str, Node] = {}
    for number, (target, robot, term) in enumerate(terms, start=1):
        mode = "until" if term.until else "while"
        reads: dict[str, list[str]] = {}
        for call, _neg in calls(parse(term.text)):
            for nid in reader.reads(call.name, call.args):
                preds = reads.setdefault(nid, [])
                text = _call_text(call.name, call.args)
                if text not in preds:
                    preds.append(text)
        conditions.append(Condition(number, target, term.text, mode, tuple(reads)))
        for nid, preds in reads.items():
            if reader.robot_of(nid) == robot:
                continue  # the robot's own phases: no cross-agent edge
            if nid == any_id and any_id not in extra:
                extra[any_id] = Node(any_id, "any", label="any agent")
            elif nid in reader.robots and nid not in extra:
                extra[nid] = Node(nid, "robot", robot=nid, label=nid)
            edges.append(Edge(nid, target, term.text, mode, tuple(preds), number))
    nodes.extend(extra.values())
    return TaskGraph(task=spec.name, lanes=tuple(lanes), humans=tuple(reader.humans),
                     nodes=tuple(nodes), conditions=tuple(conditions), edges=tuple(edges),
                     matrix=matrix_info(spec.reaction), description=spec.description)
