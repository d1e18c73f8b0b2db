"""The same reactive task logic as a py_trees behaviour tree: what a user would otherwise build.

This is the baseline of the benchmark (:mod:`reactask.eval.bench`). It reads the engine's compiled
model (:class:`reactask.core.model.TaskModel`), so both planners evaluate exactly the same
distance features and the same compiled collaboration closures ``CompiledSubtask.rbar[j]``; only
the control structure differs.

Tree (one child of the root per robot)::

    Parallel(SuccessOnAll(synchronise=False))
    └── Selector(memory=False)                       one per robot
        ├── Sequence(memory=False)
        │   ├── HumanMoving                          condition
        │   └── Stop                                 hold still (RUNNING)
        └── Sequence(memory=True)                    the robot's subtasks, in order
            ├── [Start]                              only if the robot has r̄^{03} (Eq. 5)
            ├── Sequence(memory=True)  S^1           Approach, Manipulate, Leave
            ├── Sequence(memory=True)  S^2
            └── ...

Leaves:

* ``Approach`` / ``Manipulate`` / ``Leave`` return RUNNING (and write the robot's subtask and
  phase, target and grip to its output record) until their distance feature is within tolerance
  — ||x_robot − grasp point|| ≤ tol.engage, ||object − target|| ≤ tol.target,
  ||x_robot − home|| ≤ tol.home — *and* their collaboration closure ``rbar[j]`` (when not None)
  evaluates False on ``Ctx(P, Q)``; then SUCCESS.
* When a subtask's Approach is entered it decides whether the subtask takes part at all, the
  behaviour-tree form of the active coefficient of Eq. (8): a subtask is skipped (its three leaves
  succeed at once) when its object has never been seen (``present: false`` and not added yet),
  when a later-activated subtask gave its object another target (silenced), or when its goal is
  already met (object at target and, for a not yet completed activation, r̄^{i2} False).
* ``Start`` (only for robots with a ``start`` term) is RUNNING while r̄^{03} holds, reported as
  subtask 0, phase leave, like the engine; once it has opened it stays open (the engine, too,
  checks r̄^{03} only before the first subtask).
* ``HumanMoving`` reads a flag computed once per tick by :meth:`PyTreesPlanner.step` with the
  engine's own fail-safe reading of the observation (:mod:`reactask.core.presence`: unusable
  rows, and each person ABSENT, TRACKED or UNKNOWN, moving or not): a cell builder would use the
  same input rule whatever the planner. (The engine also enters HM on a robot's or its object's
  invalid pose; the tree does not.)

Shared state: the leaves read the current observation from a plain Python object
(:class:`Shared`, one attribute lookup), not from the py_trees blackboard: a blackboard client
read goes through key remapping and access-permission checks and costs several times more per
read, which would make the baseline slower for reasons that have nothing to do with behaviour
trees as such. That is the fairer baseline.

What the baseline does *not* have: the cut-point logic (Eq. 11-13, Table I). When a human
moves, the Selector switches to the Stop branch and, as py_trees does, invalidates the robot's
subtask Sequence; once the human is still the Sequence restarts from the first subtask and every
subtask whose goal is met is skipped, so the interrupted subtask restarts from its Approach.
Nor does it re-open a finished subtask mid-sequence (the engine's i_k^* is re-chosen from the
first subtask every time a robot is between subtasks; the tree only revisits earlier subtasks
when its Sequence restarts), it has no human-contribution trigger h_e, no withdraw, and no
"lost the object" return from Manipulate to Approach.
"""

from __future__ import annotations

import math

import py_trees
from py_trees.common import ParallelPolicy, Status

from ..core.model import FAR_AWAY, CompiledRobot, CompiledSubtask, Ctx, TaskModel
from ..core.presence import HumanJudge, observation_faults
from ..core.task import TaskSpec
from ..core.types import Observation, ObservationError, Presence

__all__ = ["PyTreesPlanner", "Shared", "RobotOut", "build_tree"]

_SUCCESS = Status.SUCCESS
_RUNNING = Status.RUNNING
_FAILURE = Status.FAILURE
_dist = math.dist


class Shared:
    """What every leaf reads: this tick's geometry and the tree-wide activation bookkeeping."""

    __slots__ = ("ctx", "t", "moving", "seen", "latest", "activations")

    def __init__(self) -> None:
        self.ctx: Ctx = Ctx([], None)
        self.t = -math.inf
        self.moving = False
        self.seen: set[int] = set()  # objects that have been present
        self.latest: dict[int, tuple[int, tuple]] = {}  # object -> (activation, target key)
        self.activations = 0


class RobotOut:
    """One robot's output of the current tick (written by the RUNNING leaf)."""

    __slots__ = ("name", "subtask", "phase", "target", "grip", "mode")

    def __init__(self, name: str, home) -> None:
        self.name = name
        self.subtask: int | None = None
        self.phase: int | None = None
        self.target = tuple(home)
        self.grip = False
        self.mode = "AM"


class _Gate:
    """Per subtask: whether this entry skips it, its activation number, manipulate done."""

    __slots__ = ("skip", "activation", "completed")

    def __init__(self) -> None:
        self.skip = False
        self.activation: int | None = None
        self.completed = False


def _pending(st: CompiledSubtask, c: Ctx, completed: bool, tol_target: float) -> bool:
    if _dist(c.P[st.obj], st.target_now(c)) > tol_target:
        return True
    fn = st.rbar[1]
    return fn is not None and not completed and bool(fn(c))


class HumanMoving(py_trees.behaviour.Behaviour):
    """Condition: SUCCESS when some human moves (flag computed once per tick), else FAILURE."""

    def __init__(self, name: str, shared: Shared) -> None:
        super().__init__(name)
        self.shared = shared

    def update(self) -> Status:
        return _SUCCESS if self.shared.moving else _FAILURE


class Stop(py_trees.behaviour.Behaviour):
    """Hold still where the robot was when the human started moving (always RUNNING)."""

    def __init__(self, name: str, shared: Shared, k: int, out: RobotOut) -> None:
        super().__init__(name)
        self.shared, self.k, self.out = shared, k, out
        self.at: tuple | None = None

    def initialise(self) -> None:
        p = self.shared.ctx.P[self.k]
        self.at = tuple(p) if p is not FAR_AWAY else self.at

    def update(self) -> Status:
        out = self.out
        out.mode = "HM"
        out.target = self.at  # subtask and phase stay what they were
        return _RUNNING


class Start(py_trees.behaviour.Behaviour):
    """r̄^{03} (Eq. 5): wait at home, reported as subtask 0 / leave, while the start term holds."""

    def __init__(self, name: str, shared: Shared, cr: CompiledRobot, out: RobotOut) -> None:
        super().__init__(name)
        self.shared, self.fn, self.home, self.out = shared, cr.start, tuple(cr.home), out
        self.passed = False  # the start gate opens once (the engine checks it only at S^0)

    def update(self) -> Status:
        if self.passed or not self.fn(self.shared.ctx):
            self.passed = True
            return _SUCCESS
        out = self.out
        out.subtask, out.phase, out.target, out.grip = 0, 3, self.home, False
        return _RUNNING


class _PhaseLeaf(py_trees.behaviour.Behaviour):
    def __init__(self, name: str, shared: Shared, st: CompiledSubtask, gate: _Gate,
                 out: RobotOut, tol) -> None:
        super().__init__(name)
        self.shared, self.st, self.gate, self.out = shared, st, gate, out
        self.k = st.robot
        self.i = st.i
        self.tol = tol


class Approach(_PhaseLeaf):
    """Phase 1: RUNNING until ||x − grasp point|| ≤ tol.engage and r̄^{i1} is False."""

    def initialise(self) -> None:
        # Entering the subtask: does it take part at all (Eq. 8 as a guard)?
        sh, st, g = self.shared, self.st, self.gate
        o = st.obj
        skip = o not in sh.seen
        if not skip:
            last = sh.latest.get(o)
            skip = (last is not None and g.activation is not None and last[0] > g.activation
                    and last[1] != st.target_key)
        if not skip:
            skip = not _pending(st, sh.ctx, g.completed, self.tol.target)
        g.skip = skip
        if not skip:
            g.completed = False
            sh.activations += 1
            g.activation = sh.activations
            sh.latest[o] = (sh.activations, st.target_key)

    def update(self) -> Status:
        if self.gate.skip:
            return _SUCCESS
        st = self.st
        c = self.shared.ctx
        eng = st.engage(c)
        far = _dist(c.P[self.k], eng) > self.tol.engage
        if not far:
            rb = st.rbar[0]
            if rb is None or not rb(c):
                return _SUCCESS
        out = self.out
        out.subtask, out.phase = self.i, 1
        out.target = tuple(eng) if far else tuple(c.P[self.k])
        out.grip = st.grasps and not far
        return _RUNNING


class Manipulate(_PhaseLeaf):
    """Phase 2: RUNNING until ||object − target|| ≤ tol.target and r̄^{i2} is False."""

    def update(self) -> Status:
        g = self.gate
        if g.skip:
            return _SUCCESS
        st = self.st
        c = self.shared.ctx
        P = c.P
        o = P[st.obj]
        tg = st.target_now(c)
        if _dist(o, tg) <= self.tol.target:
            rb = st.rbar[1]
            if rb is None or not rb(c):
                g.completed = True
                return _SUCCESS
        x = P[self.k]
        out = self.out
        out.subtask, out.phase = self.i, 2
        out.target = (x[0] + tg[0] - o[0], x[1] + tg[1] - o[1], x[2] + tg[2] - o[2])
        out.grip = st.grasps
        return _RUNNING


class Leave(_PhaseLeaf):
    """Phase 3: RUNNING until ||x − home|| ≤ tol.home and r̄^{i3} is False."""

    def update(self) -> Status:
        if self.gate.skip:
            return _SUCCESS
        st = self.st
        c = self.shared.ctx
        if _dist(c.P[self.k], st.home) <= self.tol.home:
            rb = st.rbar[2]
            if rb is None or not rb(c):
                return _SUCCESS
        out = self.out
        out.subtask, out.phase, out.target, out.grip = self.i, 3, st.home, False
        return _RUNNING


class PyTreesPlanner:
    """A py_trees tree for a whole task; :meth:`step` is one control tick (see module doc)."""

    def __init__(self, spec: TaskSpec) -> None:
        self.spec = spec
        self.model = m = TaskModel(spec)
        self.shared = sh = Shared()
        self._n_ent = len(m.entities)
        self._trig = spec.trigger
        self._optional = [m.index[o.name] for o in spec.objects if not o.present]
        tol = spec.tolerances
        self.outputs: list[RobotOut] = []
        self._subtask_seqs: list[py_trees.composites.Sequence] = []
        robots = []
        for cr in m.robots:
            out = RobotOut(cr.name, cr.home)
            self.outputs.append(out)
            steps: list[py_trees.behaviour.Behaviour] = []
            if cr.start is not None:
                steps.append(Start(f"{cr.name}.start", sh, cr, out))
            for st in cr.subtasks:
                g = _Gate()
                name = f"{cr.name}.{st.i}"
                steps.append(py_trees.composites.Sequence(name, memory=True, children=[
                    Approach(f"{name}.approach", sh, st, g, out, tol),
                    Manipulate(f"{name}.manipulate", sh, st, g, out, tol),
                    Leave(f"{name}.leave", sh, st, g, out, tol),
                ]))
            seq = py_trees.composites.Sequence(f"{cr.name}.subtasks", memory=True,
                                               children=steps)
            self._subtask_seqs.append(seq)
            hm = py_trees.composites.Sequence(f"{cr.name}.hm", memory=False, children=[
                HumanMoving(f"{cr.name}.human_moving", sh),
                Stop(f"{cr.name}.stop", sh, cr.idx, out),
            ])
            robots.append(py_trees.composites.Selector(cr.name, memory=False,
                                                       children=[hm, seq]))
        self.root = py_trees.composites.Parallel(
            spec.name, policy=ParallelPolicy.SuccessOnAll(synchronise=False), children=robots)
        self.reset()

    def reset(self) -> None:
        m = self.model
        sh = self.shared
        sh.t = -math.inf
        sh.moving = False
        sh.seen = {m.index[o.name] for o in self.spec.objects if o.present}
        sh.latest = {}
        sh.activations = 0
        self._judges = [HumanJudge(self._trig) for _ in m.human_idx]
        self._ticks = 0
        self.root.stop(Status.INVALID)
        for node in self.root.iterate():
            if isinstance(node, Start):
                node.passed = False
        for out, cr in zip(self.outputs, m.robots):
            out.subtask = out.phase = None
            out.target, out.grip, out.mode = tuple(cr.home), False, "AM"

    def _human_moving(self, P: list, presence, faults, t: float, gap: bool) -> bool:
        moving = False
        for h, idx in enumerate(self.model.human_idx):
            pr = presence[h] if presence is not None else Presence.TRACKED
            f = faults.get(idx)
            seen, mv, _ = self._judges[h].judge(t, pr, P[idx] if f is None else None, f, gap)
            if seen is not Presence.TRACKED:
                P[idx] = FAR_AWAY
            moving = moving or mv
        return moving

    def step(self, obs: Observation) -> list[tuple[str, int | None, int | None]]:
        """Tick the tree once: (agent, subtask, phase) per robot, phase 1/2/3 (None: idle)."""
        sh = self.shared
        pos = obs.positions
        if pos.shape[0] != self._n_ent:
            raise ObservationError(f"positions has {pos.shape[0]} rows; this task has "
                                   f"{self._n_ent} entities")
        t = obs.time
        if not t > sh.t:
            raise ObservationError(f"time must increase: {t} after {sh.t}")
        P = pos.tolist()
        Q = obs.orientations.tolist() if obs.orientations is not None else None
        m = self.model
        hr = range(m.n_robots, m.n_robots + len(m.human_idx))
        faults = observation_faults(m, obs, P, Q)
        bad = {b for b in faults if b not in hr}
        for b in bad:
            P[b] = FAR_AWAY
        for o in self._optional:
            if o not in bad:
                sh.seen.add(o)
        gap = self._ticks > 0 and t - sh.t > self._trig.max_pose_age
        self._ticks += 1
        sh.moving = self._human_moving(P, obs.humans, faults, t, gap)
        sh.ctx = Ctx(P, Q)
        sh.t = t
        outs = self.outputs
        for out in outs:
            out.mode = "AM"
        self.root.tick_once()
        result = []
        for out, seq in zip(outs, self._subtask_seqs):
            if seq.status is _SUCCESS:  # every subtask done or skipped: idle
                out.subtask = out.phase = None
            result.append((out.name, out.subtask, out.phase))
        return result


def build_tree(spec: TaskSpec) -> PyTreesPlanner:
    """The py_trees baseline planner for ``spec`` (see the module docstring)."""
    return PyTreesPlanner(spec)
