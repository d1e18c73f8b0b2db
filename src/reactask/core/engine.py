"""The reactive task planner: one call per control tick, one decision per robot.

State is small and explicit (:class:`EngineState`): per robot its place in the monitor, its mode,
where it grasped what, and the estimators of the trigger; per human the motion estimator. The
same spec, the same state and the same observation always give the same decisions.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .geometry import (box_distance, in_aabb, push_reaches, segment_distance,
                       segment_hits_aabb)
from .model import (ENGAGE_HYSTERESIS, FAR_AWAY, CompiledRobot, CompiledSubtask, Ctx, TaskModel,
                    rotate)
from .monitor import environmental_features, monitor_at
from .presence import ARRAY_ROWS, HumanJudge, HumanView, row_faults, row_faults_arrays
from .ssm import (HANDOVER_SHARE, person_segments, protective_separation, robot_parts,
                  speed_limit)
from .support import SupportModel
from .task import TaskSpec
from .trigger import RateEstimator, contribution_trigger
from .types import (Decision, Mode, ModeSwitch, Observation, ObservationError, Phase,
                    Presence, Tick, Vec3)

_PHASES = (None, Phase.APPROACH, Phase.MANIPULATE, Phase.LEAVE)
_INF = math.inf

TRIGGERS = ("human-aware", "presence", "ssm", "none")


# m: a robot stopped by ssm starts again once the separation exceeds S_p by this much (no chatter
# at the boundary)
SSM_HYSTERESIS = 0.05
# m: the separation the ssm trigger measures is the hand point's distance to the robot's line
# from base to TCP, less this for the arm's and the palm's radii (links 4-6 cm, palm 4.5 cm)
SSM_BODY = 0.10
# m/s: the method's own speed and separation monitoring (EngineOptions.separation) makes a
# protective stop (HM, "separation") when the limit falls below the first, and lets the robot go
# on once it is back above the second: a robot that creeps at a few mm/s toward a still hand
# only stands closer, and one that chatters between stop and go is worse than either.
SEPARATION_STOP = 0.02
SEPARATION_RESUME = 0.10
# m: the part of a person's arm, from the object a hand holds out, that the hand-over exception
# covers with the hand (a gripper closing on the object comes this near the wrist, N22)
HANDOVER_ARM = 0.15
# m: a hand on what a gripper holds that has moved it this far from where the gripper closed on
# it is pulling it (the gripper yields: it opens). Below a tick of a hand's slowest pull, and
# above a closed grip's slip and a tracker's jitter on an object (objects are measured, not
# tracked like hands).
YIELD_SLIP = 0.004
# A gripper whose pads hold firm is not pulled out of: the person drags the object and the arm
# with it (MuJoCo: the servos give way). So a robot that stands still, holding what a hand is
# on, also yields when its own TCP has been moved YIELD_SLIP from where it came to rest (the
# arm's tracking error: what a real arm reports as its actual against its commanded pose). At
# rest: slower than DRAG_REST m/s for DRAG_SETTLE s (a stop takes a few ticks; a pull from rest
# is slower than this for its first tens of milliseconds only).
DRAG_REST = 0.02
DRAG_SETTLE = 0.05
# m: how far straight up a robot with an open gripper departs when a person is too close for it
# to go its way (reason "retreat")
RETREAT_RISE = 0.05
ARM_TAU = 0.1  # s: the averaging of tracked arm points (Engine._arm)
# m: a palm this close to an object's box is on it (may hold it), not only near it (f3 reads
# ``tolerances.contact``, 6 cm, for a noisy hand anywhere by the object). A grasping hand's palm
# point is at the object or within a finger's width of it.
HAND_ON = 0.02
# m: a held object that may not be let go where it is, with nobody in the cell, is lowered onto
# the surface under it if that is at most this far down (N28), to this gap above it
SET_DOWN_MAX = 0.3
SET_DOWN_GAP = 0.002


@dataclass(frozen=True)
class EngineOptions:
    """Which parts of the method run: the defaults are the paper's method. The others are the
    ablations of Sec. V.F and the baselines a cell would use instead.

    collaboration: the collaboration vectors r̄ take part in the task progress tracking (f1 at
        a cut-point, and h_e's watched features). False is Fig. 11's "without": only the
        geometry 1(d_k^{i2}) says whether an interrupted subtask still has to happen.
    trigger: ``human-aware`` is Eq. (10), h = h_s ∨ h_e; ``presence`` stops every robot while
        any person is in the cell, moving or not (Fig. 14's "without", the usual safety-only
        practice); ``ssm`` is ISO/TS 15066 speed and separation monitoring as a protective stop
        (:mod:`reactask.core.ssm`): a robot stops while a tracked person is closer to it than the
        protective separation distance at the robot's speed and the person's measured one (an
        unknown person stops every robot), and starts again once the separation exceeds it by
        :data:`SSM_HYSTERESIS`; ``none`` never stops for a person (Fig. 13's "without").
    cut_points: False resumes the interrupted phase where it was (no Ω_H, no cut-point): with
        ``trigger="presence"`` that is the industrial stop-on-human baseline.
    separation: the method's physical safety (issue 12, paper-notes N22): each robot's speed
        is limited by speed and separation monitoring to every tracked point of every person
        (``Decision.speed_scale``, a protective stop below :data:`SEPARATION_STOP`), a gripper
        opens only on a supported object or one a hand pulls, and a robot does not pull what a
        hand holds. False is the paper's method as printed (and the baselines, which have their
        own stops).
    """

    collaboration: bool = True
    trigger: str = "human-aware"
    cut_points: bool = True
    separation: bool = True

    def __post_init__(self) -> None:
        if self.trigger not in TRIGGERS:
            raise ValueError(f"trigger must be one of {', '.join(TRIGGERS)}, got "
                             f"{self.trigger!r}")


@dataclass
class Cut:
    """A cut-point being executed: phase j of subtask i, ranked by when it first ran."""

    rank: float
    i: int
    j: int


@dataclass
class RobotState:
    # Every robot starts stopped: the engine knows nothing of the cell before its first ticks,
    # and the people count as absent only once that has lasted trigger.absent_hold (presence.py).
    mode: Mode = Mode.HM
    started: bool = False  # has been in AM (its first switch to AM is "start", not "resume")
    i: int = 0  # subtask; 0 is S^0, the start (Eq. 5)
    j: int = 3
    between: bool = True  # the leave of subtask i is complete; the next one has not started
    idle: bool = False  # between, and no subtask is active (Eq. 8 gives none)
    withdraw: bool = False
    grip: bool = False
    ssm_stop: bool = False  # trigger "ssm": a person within the protective separation
    protective: bool = False  # separation: in a protective stop (HM, "separation")
    stop_aim: Vec3 | None = None  # ... where it was going when it stopped
    holding: tuple[int, tuple[float, float, float]] | None = None  # object, offset from the TCP
    yielded: int | None = None  # an object a hand pulled out of the gripper, while a hand has it
    # where the TCP came to rest holding what a hand is on, and the tracking toward it:
    # (last TCP, its time, time at rest since) (Engine._dragged)
    rest_at: tuple[float, float, float] | None = None
    rest_hands: tuple = ()  # ... and where the hands were then (human rows)
    rest_track: tuple[tuple[float, ...], float, float | None] | None = None
    grasp: dict[int, tuple[tuple[float, ...], tuple[float, ...]]] = field(default_factory=dict)
    completed: set[int] = field(default_factory=set)  # manipulate phase ended since activation
    activated: dict[int, int] = field(default_factory=dict)  # subtask -> activation number
    first_entry: dict[tuple[int, int], float] = field(default_factory=dict)
    stop: Vec3 | None = None  # where the robot holds in HM
    # h_e's estimators while the robot stands still: (subtask, [(estimator, feature, sign)])
    watch: tuple[int, list[tuple[RateEstimator, Callable[[Ctx], float], bool]]] | None = None
    hm_last_contrib: float = -_INF
    cut: Cut | None = None
    waiting: bool = False  # the last decision in AM was a wait
    # a finished subtask to do again because a partner that waits on it cannot go on otherwise
    # (an out-of-order redo, N16 and N22); taken when the robot next chooses a subtask
    redo: int | None = None
    gate_refs: frozenset = frozenset()  # what the start gate it waits at refers to
    # the start gate has opened once: S^0's leave is over, the robot waits at the gate of the
    # subtask it chooses (S1's approach is still gated by the start condition; N24)
    gate_passed: bool = False
    zone_of: int | None = None  # the robot whose zone the last decision waited outside of


@dataclass
class EngineState:
    robots: list[RobotState]
    humans: list[HumanJudge]
    # object -> (activation number, target key, robot, subtask) of the subtask that last took it
    # on (Eq. 8's "latest target")
    latest_target: dict[int, tuple[int, tuple, int, int]] = field(default_factory=dict)
    activations: int = 0
    seen: set[int] = field(default_factory=set)  # objects that have been present
    time: float = -_INF
    ticks: int = 0
    stalled_since: float | None = None  # every robot waiting on r̄, nobody in the cell (N16)
    # the robots' waits, when they wait on each other and no finished subtask done again can end
    # it: (robot, where, whom it waits on) each (N22); None while the task can go on
    blocked: tuple[tuple[str, str, tuple[str, ...]], ...] | None = None
    redone: set = field(default_factory=set)  # (wait, robot, subtask) redos already asked for
    arms: list = field(default_factory=list)  # per human: (time, averaged arm points) or None


def _numbers(what: str, value: Any, n: int) -> list[float]:
    """``n`` real numbers for ``Engine.observation`` (NaN and ±inf pass: they make the row
    unusable, not the observation malformed)."""
    try:
        if isinstance(value, (str, bytes)):
            raise TypeError
        out = [float(v) for v in value]
        if any(isinstance(v, (bool, np.bool_)) for v in value):
            raise TypeError
    except (TypeError, ValueError, OverflowError):
        raise ObservationError(f"{what}: expected {n} numbers, got {value!r:.60}") from None
    if len(out) != n:
        raise ObservationError(f"{what}: expected {n} numbers, got {len(out)}")
    return out


class Engine:
    """Human-aware reactive task planning for one task (Sec. III-IV).

    Example::

        engine = Engine(spec)
        tick = engine.step(engine.observation(t, {"A1": ee, "H": hand, "O1": block}))
        for d in tick.decisions:
            send(d.agent, d.target, d.grip)
    """

    def __init__(self, spec: TaskSpec, options: EngineOptions | None = None) -> None:
        self.spec = spec
        self.options = options or EngineOptions()
        self.model = TaskModel(spec)
        m = self.model
        self._optional = [m.index[o.name] for o in spec.objects if not o.present]
        self._n_ent = len(m.entities)
        self._human_rows = range(m.n_robots, m.n_robots + len(m.human_names))
        self._n_humans = len(m.human_names)
        self._tol = spec.tolerances
        self._trig = spec.trigger
        self._now = 0.0  # the time of the tick being stepped
        self._matrix = spec.reaction
        self._support = SupportModel(m)
        self._sizes = {m.index[o.name]: o.size for o in spec.objects}
        self._zones = [(k, r.zone[0], r.zone[1]) for k, r in enumerate(spec.robots)
                       if r.zone is not None]
        # objects a robot never lets go of to a person (Sec. V.D; safety.release_mass)
        self._heavy = frozenset(m.index[o.name] for o in spec.objects
                                if o.weight > spec.safety.release_mass)
        self._bases = [r.base for r in spec.robots]
        # A protective stop and its end never above the hand-over exception's speed: with the
        # resume threshold above it, a robot stopped beside an object held out would never go
        # on to take it (and with contact_speed low, the stop would forbid every hand-over).
        floor = HANDOVER_SHARE * spec.safety.contact_speed
        self._stop_below = min(SEPARATION_STOP, 0.5 * floor)
        self._resume = min(SEPARATION_RESUME, floor * (1.0 - 1e-9))
        self._people: list = []  # this tick's (v_h, segments) of the tracked people
        self._people_rows: list[int] = []  # ... and their rows
        self._anyone = True  # a person is (or may be) in the cell: read each step
        self.reset()

    # -- public API ------------------------------------------------------------------------

    def reset(self) -> None:
        """Back to the start of the task: every robot before its first subtask, stopped (HM)
        until the cell is known to be clear (it resumes as after any stop)."""
        m = self.model
        self.state = EngineState(
            # (trigger "none", the ablation that never stops for a person, starts in AM)
            robots=[RobotState(mode=Mode.AM if self.options.trigger == "none" else Mode.HM,
                               started=self.options.trigger == "none") for _ in m.robots],
            humans=[HumanJudge(self._trig) for _ in m.human_names],
            arms=[None for _ in m.human_names],
            seen={m.index[o.name] for o in self.spec.objects if o.present},
        )
        self._views: list[tuple[Presence, bool, str]] = []

    def snapshot(self) -> EngineState:
        """A deep copy of the state (restore it with :meth:`restore`)."""
        return copy.deepcopy(self.state)

    def restore(self, state: EngineState) -> None:
        self.state = copy.deepcopy(state)
        self._views = []  # human_views() speaks of the next tick

    @property
    def entities(self) -> list[str]:
        """Row order of :attr:`Observation.positions`."""
        return self.model.entities

    def observation(
        self,
        time: float,
        positions: Mapping[str, Sequence[float]],
        *,
        humans: Mapping[str, Presence | str] | None = None,
        orientations: Mapping[str, Sequence[float]] | None = None,
        stamps: Mapping[str, float] | None = None,
        body: Mapping[str, Sequence[Sequence[float]]] | None = None,
    ) -> Observation:
        """Build an observation by name. An entity missing from ``positions`` is invalid
        (for an object with ``present: false``, not yet added). A human missing from ``humans``
        is TRACKED if it has a position, else UNKNOWN — never absent: only a person reported
        absent is (see :mod:`reactask.core.presence`). ``body`` gives a human's tracked arm
        points (:attr:`Observation.body`). A name the task does not know, or a value of the
        wrong kind, raises :class:`ObservationError` naming it."""
        m = self.model
        names = m.entities
        index = m.index
        for what, given in (("positions", positions), ("orientations", orientations),
                            ("stamps", stamps)):
            if given is None:
                continue
            if not isinstance(given, Mapping):
                raise ObservationError(f"{what} must map entity names to values, got "
                                       f"{type(given).__name__}")
            unknown = [str(k) for k in given if k not in index]
            if unknown:
                raise ObservationError(f"{what}: unknown entities {sorted(unknown)}; this task "
                                       f"has {names}")
        pos = np.full((len(names), 3), np.nan)
        valid = np.zeros(len(names), dtype=bool)
        for n, v in positions.items():
            k = index[n]
            pos[k] = _numbers(f"positions[{n!r}]", v, 3)
            valid[k] = True
        if humans is not None and not isinstance(humans, Mapping):
            raise ObservationError(f"humans must map human names to a presence, got "
                                   f"{type(humans).__name__}")
        given_h = dict(humans or {})
        extra = [str(h) for h in given_h if h not in m.human_names]
        if extra:
            raise ObservationError(f"humans: unknown humans {sorted(extra)}; this task has "
                                   f"{m.human_names}")
        pres = []
        for h in m.human_names:
            p = given_h.get(h)
            if p is None:
                pres.append(Presence.TRACKED if h in positions else Presence.UNKNOWN)
                continue
            try:
                pres.append(Presence(p))
            except ValueError:
                raise ObservationError(f"humans[{h!r}]: expected tracked, absent or unknown, "
                                       f"got {p!r}") from None
        quat = None
        if orientations:
            quat = np.tile(np.array([1.0, 0.0, 0.0, 0.0]), (len(names), 1))
            for n, q in orientations.items():
                quat[index[n]] = _numbers(f"orientations[{n!r}]", q, 4)
        st: Any = None
        if stamps:
            st = np.full(len(names), float(time))
            for n, stamp in stamps.items():
                st[index[n]] = _numbers(f"stamps[{n!r}]", (stamp,), 1)[0]
        arms = None
        if body:
            if not isinstance(body, Mapping):
                raise ObservationError(f"body must map human names to points, got "
                                       f"{type(body).__name__}")
            extra = [str(h) for h in body if h not in m.human_names]
            if extra:
                raise ObservationError(f"body: unknown humans {sorted(extra)}; this task has "
                                       f"{m.human_names}")
            arms = tuple(
                None if body.get(h) is None else np.array(
                    [_numbers(f"body[{h!r}]", q, 3) for q in body[h]], dtype=float).reshape(-1, 3)
                for h in m.human_names)
        return Observation(time=time, positions=pos, valid=valid, orientations=quat,
                           humans=tuple(pres), stamps=st, body=arms)

    def human_views(self) -> tuple[HumanView, ...]:
        """How the last tick read each person (presence, moving, why): empty before the first
        tick."""
        return tuple(HumanView(n, *v) for n, v in zip(self.model.human_names, self._views))

    def monitor(self, agent: str) -> tuple[int, ...]:
        """m_k (Eq. 9) of one robot: one-hot at the phase it executes, zeros when idle."""
        k = self.model.robot_names.index(agent)
        rs = self.state.robots[k]
        n = len(self.model.robots[k].subtasks)
        if rs.between:
            return monitor_at(n, None, None)
        return monitor_at(n, rs.i, rs.j)

    def step(self, obs: Observation) -> Tick:
        """Advance one control tick: observation in, one decision per robot out.

        A malformed observation raises :class:`ObservationError` and changes nothing (not even
        the engine's clock); a doubtful one never raises — see :mod:`reactask.core.presence`."""
        s = self.state
        m = self.model
        t = self._admit(obs)
        self._now = t
        trig = self._trig
        max_age = trig.max_pose_age
        gap = s.ticks > 0 and t - s.time > max_age
        s.time = t
        s.ticks += 1
        P = obs.positions.tolist()
        Q = obs.orientations.tolist() if obs.orientations is not None else None
        if len(P) > ARRAY_ROWS:
            faults = row_faults_arrays(obs.positions, obs.valid, obs.orientations, obs.stamps,
                                       t, m.bounds, self._human_rows, max_age)
        else:
            faults = row_faults(P, obs.valid.tolist() if obs.valid is not None else None, Q,
                                obs.stamps.tolist() if obs.stamps is not None else None, t,
                                m.bounds, self._human_rows, max_age)
        hr = self._human_rows
        bad: set | frozenset = frozenset()
        if faults:
            # Humans are judged by their presence and pose below, not as missing dependencies
            # of a subtask.
            bad = {b for b in faults if b not in hr}
            for b in bad:
                P[b] = FAR_AWAY
        if self._optional:
            for o in self._optional:
                if o not in bad:
                    s.seen.add(o)
        # h_s: any human moving, or unknown (Eq. 10 with the fail-safe reading).
        moving = False
        present = False
        unknown = False
        presence = obs.humans
        views = []
        arms = obs.body
        people = []
        rows = []
        for h, idx in enumerate(m.human_idx):
            rep = presence[h] if presence is not None else Presence.TRACKED
            f = faults.get(idx) if faults else None
            arm = arms[h] if arms is not None else None
            if f is None and arm is not None and not np.isfinite(arm).all():
                f = "arm point not finite"
            v = s.humans[h].judge(t, rep, P[idx] if f is None else None, f, gap)
            views.append(v)
            pr = v[0]
            if pr is not Presence.TRACKED:
                P[idx] = FAR_AWAY
                s.arms[h] = None
                if pr is Presence.ABSENT:
                    continue
                unknown = True
            present = True
            if v[1]:
                moving = True
            if pr is Presence.TRACKED:
                sp = self.spec.safety
                speed = s.humans[h].motion.speed
                v_h = max(speed, sp.human_speed_floor) if math.isfinite(speed) else sp.hand_speed
                people.append((v_h, person_segments(P[idx], self._arm(h, arm, t))))
                rows.append(idx)
        self._views = views
        self._people = people
        self._people_rows = rows
        self._anyone = present
        if self.options.trigger == "ssm":
            self._ssm_step(P, unknown)
        E = None
        if m.uses_contact:
            E = [None if (rs.between or rs.j != 2) else cr.subtasks[rs.i - 1].engage_key
                 for rs, cr in zip(s.robots, m.robots)]
        ctx = Ctx(P, Q, E)
        switches: list[ModeSwitch] = []
        why = "human-unknown" if unknown else "human-moving"
        decisions = tuple(self._robot(k, ctx, t, moving, why, present, bad, switches)
                          for k in range(m.n_robots))
        if m.n_robots > 1:
            self._stall(decisions, t, present or moving or bool(bad), ctx)
            if s.blocked is not None:
                decisions = tuple(d._replace(reason="blocked") if d.waiting and not d.reason
                                  and d.mode is Mode.AM else d for d in decisions)
        return Tick(decisions, tuple(switches))

    def _arm(self, h: int, arm, t: float) -> list:
        """Person ``h``'s tracked arm points, averaged over :data:`ARM_TAU` (a tracker's noise
        on a still arm is millimetres, and S_p's margins are a few centimetres: unaveraged, it
        stops and starts a robot beside a still person; a moving arm moves its hand, and a
        moving hand stops the robots anyway). Points that change in number start again."""
        if arm is None:
            self.state.arms[h] = None
            return []
        pts = arm.tolist()
        prev = self.state.arms[h]
        if prev is None or len(prev[1]) != len(pts) or not t > prev[0]:
            self.state.arms[h] = (t, pts)
            return pts
        a = 1.0 - math.exp(-(t - prev[0]) / ARM_TAU)
        avg = [[p + a * (q - p) for p, q in zip(old, new)] for old, new in zip(prev[1], pts)]
        self.state.arms[h] = (t, avg)
        return avg

    def _admit(self, obs: Observation) -> float:
        """The checks that make an observation malformed for this task (ObservationError);
        nothing is changed."""
        if not isinstance(obs, Observation):
            raise ObservationError(f"expected an Observation, got {type(obs).__name__}")
        m = self.model
        if obs.positions.shape[0] != self._n_ent:
            raise ObservationError(f"positions has {obs.positions.shape[0]} rows; this task has "
                                   f"{self._n_ent} entities {m.entities}")
        if obs.humans is not None and len(obs.humans) != self._n_humans:
            raise ObservationError(f"humans has {len(obs.humans)} presences; this task has "
                                   f"{self._n_humans} humans {m.human_names}")
        if obs.body is not None and len(obs.body) != self._n_humans:
            raise ObservationError(f"body has {len(obs.body)} entries; this task has "
                                   f"{self._n_humans} humans {m.human_names}")
        t = obs.time
        if not t > self.state.time:
            raise ObservationError(f"time must increase: {t} after {self.state.time}")
        return t

    def _stall(self, decisions: tuple[Decision, ...], t: float, busy: bool, ctx: Ctx) -> None:
        """N16, N22: robots that all wait on each other's r̄ wait forever. When nobody is in
        the cell and every robot has stood in an r̄ wait (or is done) for
        ``trigger.stall_release`` seconds, the waits are read as a wait-for graph: a wait
        whose r̄ refers to a subtask another robot has finished, while that robot is free (done,
        between subtasks, or waiting in an approach, which no partner relies on), makes that
        robot do the subtask again (:attr:`RobotState.redo`): its manipulation is what the
        waiting partner's condition reads. No wait is ever given up, so no phase begins against
        its condition. If no such redo exists, the task is ``blocked``
        (:attr:`EngineState.blocked` names the cycle; the waiting decisions say "blocked").

        This only happens after a subtask was redone out of the sequence the r̄ were written
        for (an object taken from its target after its partners had moved on): in the nominal
        flow some robot is always moving."""
        s = self.state
        waits = []
        for k, (d, rs) in enumerate(zip(decisions, s.robots)):
            if d.mode is not Mode.AM or (not d.waiting and d.reason != "done"):
                break
            if d.waiting:
                # an r̄ wait, or one outside another arm's zone (which no redo ends: if it lasts,
                # the task is blocked on that arm)
                if d.reason and d.reason not in ("blocked", "zone"):
                    break
                waits.append(k)
        else:
            if not busy and waits:
                if s.stalled_since is None:
                    s.stalled_since = t
                elif t - s.stalled_since >= self._trig.stall_release:
                    s.stalled_since = None
                    self._unblock(decisions, waits, ctx)
                return
        s.stalled_since = None
        s.blocked = None

    def _undone(self, x: int, n: int, ctx: Ctx) -> bool:
        """A redo already asked for is asked again only when its object has been moved off
        its target since (a person undid it again; N23): never to repeat a redo that changed
        nothing."""
        st = self.model.robots[x].subtasks[n - 1]
        return math.dist(ctx.P[st.obj], st.target_now(ctx)) > self._tol.target

    def _wait_refs(self, k: int) -> frozenset:
        """The subtasks (robot index, i) robot ``k``'s current r̄ wait refers to."""
        rs = self.state.robots[k]
        cr = self.model.robots[k]
        if rs.between:
            return rs.gate_refs
        return cr.subtasks[rs.i - 1].rbar_refs[rs.j - 1]

    def _unblock(self, decisions: tuple[Decision, ...], waits: list[int], ctx: Ctx) -> None:
        s = self.state
        names = self.model.robot_names
        redo = False
        for k in waits:
            rk = s.robots[k]
            if rk.zone_of is not None:
                continue
            wait = (k, rk.activated.get(rk.i), rk.between, rk.j)
            # The latest finished subtask the wait refers to: the conditions of a sequence
            # read the partner's next step ("far from the last one and touching the next"),
            # and each redo's own wait then asks for the one after (N22).
            for x, n in sorted(self._wait_refs(k), key=lambda r: -r[1]):
                if x == k:
                    continue
                if (wait, x, n) in s.redone and not self._undone(x, n, ctx):
                    continue
                rx = s.robots[x]
                # (an approach that grips its object, waiting to carry it with a partner, is
                # free too: it opens only if the object stays up without it, the release rule)
                free = (decisions[x].reason == "done" or rx.between
                        or (rx.j == 1 and decisions[x].waiting))
                finished = n in rx.completed or n < rx.i or (rx.between and n == rx.i)
                if free and finished and rx.redo is None and (rx.between or rx.i != n):
                    s.redone.add((wait, x, n))
                    m = self._redo_from(x, n, ctx)
                    rx.redo = m
                    rx.completed.discard(n)
                    rx.completed.discard(m)
                    if not rx.between:
                        # an approach that waited for a partner: nobody relies on it (N22)
                        rx.between = True
                        rx.cut = None
                    redo = True
                    break
        if redo:
            s.blocked = None
            return
        out = []
        for k in waits:
            rs = s.robots[k]
            where = (f"before S{rs.i + 1}" if rs.between
                     else f"S{rs.i} {_PHASES[rs.j].label}")  # type: ignore[union-attr]
            on = (((f"{names[rs.zone_of]}.zone",) if rs.zone_of is not None
                   else tuple(sorted({f"{names[x]}.{n}" for x, n in self._wait_refs(k)}))))
            out.append((names[k], where, on))
        s.blocked = tuple(out)

    # -- per robot ----------------------------------------------------------------------------

    def _robot(self, k: int, ctx: Ctx, t: float, moving: bool, why: str, present: bool, bad,
               switches: list) -> Decision:
        rs = self.state.robots[k]
        cr = self.model.robots[k]
        invalid = bool(bad) and self._invalid(k, cr, rs, bad)
        trig = self.options.trigger
        if trig != "human-aware":
            # h = presence (every person, moving or still), SSM's protective stop, or h = 0:
            # no h_e either way.
            moving = (present if trig == "presence"
                      else rs.ssm_stop if trig == "ssm" else False)
            if trig == "ssm" and moving:
                why = "separation"
            present = False
        sep = self.options.separation
        if rs.mode is Mode.AM:
            if moving or invalid:
                reason = "pose-invalid" if invalid else why
                self._enter_hm(cr, rs, ctx, t)
                switches.append(ModeSwitch(cr.name, t, Mode.HM, reason))
                return self._hold(k, cr, rs, ctx, reason)
            d = self._progress(k, cr, rs, ctx, t)
            rs.waiting = d.waiting
            # A robot that holds still (a wait) while a person is in the cell, and whose
            # manipulate features change all the same, is in a collaboration the person takes
            # part in: h_e switches it to HM (paper-notes N6).
            if present and d.waiting and d.subtask and not rs.between:
                if self._contributing(cr, rs, ctx, t):
                    self._enter_hm(cr, rs, ctx, t)
                    switches.append(ModeSwitch(cr.name, t, Mode.HM, "human-contributing"))
                    return self._hold(k, cr, rs, ctx, "human-contributing")
            else:
                rs.watch = None
            return self._zoned(k, rs, ctx, self._safe(k, cr, rs, ctx, d, t, switches)
                               if sep else d)
        if rs.stop is None:  # stopped since the start: hold where it is now
            p = ctx.P[cr.idx]
            rs.stop = (p[0], p[1], p[2]) if p is not FAR_AWAY else None
        h_e = False
        if present and not invalid and not rs.between:
            self._contributing(cr, rs, ctx, t)
            h_e = t - rs.hm_last_contrib < self._trig.settle
        if rs.protective and not invalid:
            aim = rs.stop_aim
            x = ctx.P[k]
            up = (x[0], x[1], x[2] + RETREAT_RISE) if x is not FAR_AWAY else None
            leaving = rs.between or rs.j == 3 or rs.idle
            rs.protective = (self._limit(k, rs, ctx, aim) < self._resume
                             and (rs.grip or not leaving
                                  or self._limit(k, rs, ctx, up) < self._resume))
        if moving or invalid or h_e or rs.protective:
            reason = ("pose-invalid" if invalid else why if moving
                      else "human-contributing" if h_e else "separation")
            return self._hold(k, cr, rs, ctx, reason)
        switches.append(self._cut_point(k, cr, rs, ctx, t))
        d = self._progress(k, cr, rs, ctx, t)
        rs.waiting = d.waiting
        return self._zoned(k, rs, ctx, self._safe(k, cr, rs, ctx, d, t, switches) if sep else d)

    # -- physical safety (EngineOptions.separation, paper-notes N22) -----------------------

    def _zoned(self, k: int, rs: RobotState, ctx: Ctx, d: Decision) -> Decision:
        """An AM decision whose target lies in, or whose way passes through, a zone the spec
        gives to another arm (``robots.*.zone``) waits where it is instead (reason "zone"); a
        TCP already inside such a zone (pushed there) may leave it."""
        rs.zone_of = None
        if not self._zones or d.mode is not Mode.AM or d.target is None:
            return d
        x = ctx.P[k]
        here = tuple(x) if x is not FAR_AWAY else None
        # A target that is not a finite point could lie anywhere, a zone included (fail safe;
        # NaN compares false, so the box tests alone would let it through).
        t = d.target
        isfinite = math.isfinite
        unknown = not (isfinite(t[0]) and isfinite(t[1]) and isfinite(t[2]))
        for m, lo, hi in self._zones:
            if m == k:
                continue
            if unknown or in_aabb(d.target, lo, hi) or (
                    here is not None and not in_aabb(here, lo, hi)
                    and segment_hits_aabb(here, d.target, lo, hi)):
                rs.waiting = True
                rs.zone_of = m
                return d._replace(waiting=True, target=here, reason="zone")
        return d

    def _hands_on(self, o: int, ctx: Ctx, within: float | None = None) -> list[bool]:
        """Per tracked person (``_people`` order): their hand touches object row ``o``, within
        ``within`` (default ``tolerances.contact``) of its box."""
        P = ctx.P
        p = P[o]
        if p is FAR_AWAY:
            return [False] * len(self._people_rows)
        q = ctx.Q[o] if ctx.Q is not None else None
        size = self._sizes[o]
        c = self._tol.contact if within is None else within
        return [box_distance(P[h], p, q, size) <= c for h in self._people_rows]

    def _hand_on(self, o: int, ctx: Ctx) -> bool:
        """Some tracked hand touches object row ``o`` (:meth:`_hands_on`)."""
        return any(self._hands_on(o, ctx))

    def _load(self, rs: RobotState, ctx: Ctx, x) -> tuple | None:
        """The held object as a capsule along its longest side (a, b, radius), or None."""
        if rs.holding is None:
            return None
        o = rs.holding[0]
        p = ctx.P[o]
        if p is FAR_AWAY:
            return (tuple(x), tuple(x), 0.05)
        size = self._sizes[o]
        ax = max(range(3), key=lambda a: size[a])
        half = [0.0, 0.0, 0.0]
        half[ax] = size[ax] / 2
        r = max(size[a] for a in range(3) if a != ax) / 2
        # a capsule's ends are round: shorten it by its radius so that it stays inside the box's
        # length, and widen the radius to the box's corner
        half[ax] = max(0.0, half[ax] - r)
        r *= math.sqrt(2.0)
        if ctx.Q is not None:
            half = list(rotate(ctx.Q[o], half))
        return ((p[0] - half[0], p[1] - half[1], p[2] - half[2]),
                (p[0] + half[0], p[1] + half[1], p[2] + half[2]), r)

    def _limit(self, k: int, rs: RobotState, ctx: Ctx, target) -> float:
        """The TCP speed speed-and-separation monitoring allows robot ``k`` on its way to
        ``target`` (m/s, inf with nobody tracked or nowhere to go), with the hand-over exception
        for a hand on the object of its current approach or manipulation (a grasping subtask)."""
        if not self._people:
            return math.inf
        x = ctx.P[k]
        if x is FAR_AWAY:
            return 0.0
        if target is None:
            return math.inf
        n = math.dist(target, x)
        if n <= 1e-9:
            return math.inf
        u = ((target[0] - x[0]) / n, (target[1] - x[1]) / n, (target[2] - x[2]) / n)
        exempt = None
        if not rs.between and rs.j in (1, 2):
            st = self.model.robots[k].subtasks[rs.i - 1]
            if st.grasps and self._held_out(st.obj, ctx):
                on = self._hands_on(st.obj, ctx)
                if any(on):
                    p, q, size = ctx.P[st.obj], (ctx.Q[st.obj] if ctx.Q is not None else None), \
                        self._sizes[st.obj]

                    def exempt(n: int, pt, hand: bool, on=on) -> bool:
                        # the hand, and the arm within HANDOVER_ARM of the object: a gripper
                        # that closes on an object held out comes that near the wrist whatever
                        # its way (N22)
                        return on[n] and (hand or box_distance(pt, p, q, size) <= HANDOVER_ARM)
        parts = robot_parts(self._bases[k], x, self._load(rs, ctx, x))
        return speed_limit(parts, self._people, self.spec.safety, exempt, u)[0]

    def _pulled(self, rs: RobotState, ctx: Ctx, x, t: float) -> bool:
        """A hand on what the gripper holds pulls it: out of the pads (the object has moved
        YIELD_SLIP off where the gripper closed on it), or along with the arm (:meth:`_dragged`)."""
        o, off = rs.holding  # type: ignore[misc]
        p = ctx.P[o]
        slip = math.dist((p[0] - x[0], p[1] - x[1], p[2] - x[2]), off) > YIELD_SLIP
        return self._dragged(rs, ctx, x, t) or slip

    @staticmethod
    def _unhanded(rs: RobotState, ctx: Ctx, x) -> None:
        """No hand on what the gripper holds: a pull is measured from how it sits in the pads
        now, once a hand comes (pads centre an object after they close: seen in MuJoCo, 5 mm
        off the grasp's offset, read as a pull the tick a hand came near, and the gripper
        opened against the hand)."""
        rs.rest_at = rs.rest_track = None
        rs.rest_hands = ()
        if rs.holding is not None and x is not FAR_AWAY:
            o = rs.holding[0]
            p = ctx.P[o]
            if p is not FAR_AWAY:
                rs.holding = (o, (p[0] - x[0], p[1] - x[1], p[2] - x[2]))

    def _dragged(self, rs: RobotState, ctx: Ctx, x, t: float) -> bool:
        """The TCP, at rest holding what a hand is on, has been moved YIELD_SLIP since
        (DRAG_*), and so has a hand: the person pulls the object and the arm with it. An arm
        that drifts under a still hand is no pull (it would open on an object the hand only
        touches, in mid-air)."""
        track = rs.rest_track
        if track is not None and track[1] == t:
            return rs.rest_at is not None and self._pulled_along(rs, ctx, x)
        since = None
        if track is not None and t > track[1]:
            if math.dist(x, track[0]) <= DRAG_REST * (t - track[1]):
                since = track[2] if track[2] is not None else track[1]
        rs.rest_track = (tuple(x), t, since)
        if rs.rest_at is None:
            if since is not None and t - since >= DRAG_SETTLE - 1e-9:
                rs.rest_at = (x[0], x[1], x[2])
                rs.rest_hands = tuple(ctx.P[h] for h in self.model.human_idx)
            return False
        return self._pulled_along(rs, ctx, x)

    def _pulled_along(self, rs: RobotState, ctx: Ctx, x) -> bool:
        if math.dist(x, rs.rest_at) <= YIELD_SLIP:  # type: ignore[arg-type]
            return False
        for h, was in zip(self.model.human_idx, rs.rest_hands):
            p = ctx.P[h]
            if p is not FAR_AWAY and was is not FAR_AWAY and math.dist(p, was) > YIELD_SLIP:
                return True
        return False

    def _grasped(self, k: int, cr: CompiledRobot, rs: RobotState, ctx: Ctx, grip: bool) -> None:
        """Keep :attr:`RobotState.holding`: what the gripper is closed on, and how."""
        if not grip:
            rs.holding = None
            return
        if rs.holding is not None or rs.between:
            return
        st = cr.subtasks[rs.i - 1]
        x = ctx.P[k]
        p = ctx.P[st.obj]
        if (st.grasps and x is not FAR_AWAY and p is not FAR_AWAY
                and math.dist(x, st.engage(ctx)) <= ENGAGE_HYSTERESIS * self._tol.engage):
            rs.holding = (st.obj, (p[0] - x[0], p[1] - x[1], p[2] - x[2]))

    def _safe(self, k: int, cr: CompiledRobot, rs: RobotState, ctx: Ctx, d: Decision, t: float,
              switches: list) -> Decision:
        """An AM decision made physically safe: no pull on what a hand holds (it yields once
        the hand pulls), no release of an unsupported object, and the speed SSM allows (a
        protective stop below :data:`SEPARATION_STOP`)."""
        x = ctx.P[k]
        here = tuple(x) if x is not FAR_AWAY else None
        if d.grip:
            self._grasped(k, cr, rs, ctx, True)  # a grip closing this tick is checked too
        if rs.holding is not None and x is not FAR_AWAY:
            o = rs.holding[0]
            on = self._hand_on(o, ctx)
            if not on:
                self._unhanded(rs, ctx, x)
            if on and o in self._heavy:
                # Too heavy to give a person (Sec. V.D): whatever the hand does, the gripper
                # stays closed and still; the person lets go, or helps carry nothing.
                rs.grip = True
                d = d._replace(waiting=True, target=here, grip=True, reason="too-heavy")
            elif on and self._yields(rs, ctx, x):
                d = d._replace(waiting=True, target=here, grip=False, reason="yield")
            elif not d.grip:
                if not self._support.supported(o, ctx):
                    rs.grip = True
                    h = (None if self._anyone or self._co_held(rs, o)
                         else self._support.drop(o, ctx))
                    if h is not None and h <= SET_DOWN_MAX:
                        # Nobody in the cell, no other gripper on it, and a surface under it:
                        # set it down there, then let go (held up for ever, it deadlocked two
                        # arms that had to redo a placement under it, paper-notes N28).
                        d = d._replace(waiting=False, target=(x[0], x[1], x[2] - h + SET_DOWN_GAP),
                                       grip=True, reason="set-down")
                    else:
                        d = d._replace(waiting=True, target=here, grip=True, reason="unsupported")
            elif on:
                # Not a pull on what a hand holds: stand still, gripping, until the hand lets
                # go or pulls.
                d = d._replace(waiting=True, target=here, reason="hand-on-object")
        else:
            self._unhanded(rs, ctx, x)
            y = rs.yielded
            if y is not None and not self._hand_on(y, ctx):
                rs.yielded = None
            elif (y is not None and not rs.between and cr.subtasks[rs.i - 1].obj == y
                  and rs.j in (1, 2)):
                # The person has it: no taking it back while a hand is on it.
                rs.grip = False
                d = d._replace(waiting=True, target=here, grip=False, reason="yield")
        self._grasped(k, cr, rs, ctx, d.grip)
        limit = self._limit(k, rs, ctx, d.target)
        speed = self.spec.robots[k].speed
        if limit >= speed:
            return d
        goes = (d.target is not None and here is not None
                and math.dist(d.target, here) > self._tol.engage)
        if (limit < self._stop_below and goes and not d.grip and here is not None
                and (d.phase is Phase.LEAVE or d.phase is None)):
            # Nothing in the gripper and a person too close to go this way: depart straight up
            # first, as a robot program leaves a place (the way home may pass the hand).
            up = (here[0], here[1], here[2] + RETREAT_RISE)
            lim_up = self._limit(k, rs, ctx, up)
            if lim_up >= self._stop_below:
                return d._replace(target=up, waiting=False, reason="retreat",
                                  speed_scale=min(1.0, lim_up / speed))
        if limit < self._stop_below and goes:
            rs.protective = True
            rs.stop_aim = d.target
            self._enter_hm(cr, rs, ctx, t)
            switches.append(ModeSwitch(cr.name, t, Mode.HM, "separation"))
            return self._hold(k, cr, rs, ctx, "separation")
        return d._replace(speed_scale=max(0.0, limit / speed))

    def _ssm_step(self, P: list, unknown: bool) -> None:
        """Which robots SSM stops this tick (``trigger="ssm"``; EngineOptions)."""
        m = self.model
        sp = self.spec.safety
        for k, r in enumerate(self.spec.robots):
            rs = self.state.robots[k]
            if unknown:
                rs.ssm_stop = True
                continue
            tcp = P[k]
            base = r.base if r.base is not None else tcp
            need = -math.inf
            sep = math.inf
            for h, idx in enumerate(m.human_idx):
                p = P[idx]
                if p is FAR_AWAY:
                    continue
                v = self.state.humans[h].motion.speed
                v_h = max(v, sp.human_speed_floor) if math.isfinite(v) else sp.hand_speed
                d = segment_distance(p, p, base, tcp) - SSM_BODY
                s_p = protective_separation(v_h, r.speed, sp)
                if d - s_p < sep - need:
                    sep, need = d, s_p
            rs.ssm_stop = sep < need + (SSM_HYSTERESIS if rs.ssm_stop else 0.0)

    @staticmethod
    def _leave_waits(rs: RobotState) -> bool:
        """r̄^{i3} holds the leave of a manipulation that is done. A leave that gives its
        subtask up (a cut-point with f1 = 1: an earlier subtask active again, the object taken)
        waits on nobody: what the partners' conditions ask of it belongs to the sequence, and
        the subtask comes again (paper-notes N23)."""
        return rs.i in rs.completed

    def _contributing(self, cr: CompiledRobot, rs: RobotState, ctx: Ctx, t: float) -> bool:
        """h_e of Eq. (10) for a robot that stands still: do d_k^{i2} or the φ_l of r̄_k^{i2}
        change the way the task needs? Only the other agents can be changing them."""
        if rs.watch is None or rs.watch[0] != rs.i:
            st = cr.subtasks[rs.i - 1]
            tp = self._trig
            d2 = (lambda c, st=st: math.dist(c.P[st.obj], st.target_now(c)))
            feats: list[tuple[Callable[[Ctx], float], bool]] = [(d2, True)]
            if self.options.collaboration:
                feats += list(st.rbar2_literals)
            rs.watch = (rs.i, [(RateEstimator(fn(ctx), t, tp.tau_fast, tp.tau_slow), fn, dec)
                               for fn, dec in feats])
            return False
        rates = [(est.update(fn(ctx), t), dec) for est, fn, dec in rs.watch[1]]
        if contribution_trigger(rates, self._trig.rate_eps):
            rs.hm_last_contrib = t
            return True
        return False

    def _invalid(self, k: int, cr: CompiledRobot, rs: RobotState, bad) -> bool:
        if k in bad:
            return True
        if rs.between:
            deps = cr.start_deps if rs.i == 0 else frozenset()
        else:
            deps = cr.subtasks[rs.i - 1].deps
        humans = self.model.human_idx
        seen = self.state.seen
        for d in deps:
            if d in bad and d not in humans and (d in seen):
                return True
        return False

    def _yields(self, rs: RobotState, ctx: Ctx, x) -> bool:
        """A hand on what the gripper holds pulls it, and it may be given to a person (no
        heavier than ``safety.release_mass``, Sec. V.D): the gripper lets go (no tug) and does
        not take it back while a hand is on it. The one place the release to a hand is decided."""
        o = rs.holding[0]  # type: ignore[index]
        if o in self._heavy or not self._pulled(rs, ctx, x, self._now):
            return False
        rs.yielded = o
        rs.holding = None
        rs.grip = False
        return True

    def _enter_hm(self, cr: CompiledRobot, rs: RobotState, ctx: Ctx, t: float) -> None:
        """HM holds where the robot is as it enters: with its own pose invalid nobody knows
        where that is, and the stop has no target (a bridge then holds the arm where it is,
        never drives to an older stop point)."""
        rs.mode = Mode.HM
        rs.cut = None
        p = ctx.P[cr.idx]
        rs.stop = (p[0], p[1], p[2]) if p is not FAR_AWAY else None

    def _hold(self, k: int, cr: CompiledRobot, rs: RobotState, ctx: Ctx, reason: str
              ) -> Decision:
        if (self.options.separation and rs.holding is not None and ctx.P[k] is not FAR_AWAY
                and self._hand_on(rs.holding[0], ctx)):
            self._yields(rs, ctx, ctx.P[k])  # a pull on the stopped gripper: no tug
        else:
            self._unhanded(rs, ctx, ctx.P[k])
        if rs.idle:
            return Decision(cr.name, Mode.HM, None, None, True, rs.stop, rs.grip, reason,
                            speed_scale=0.0)
        phase = Phase.LEAVE if rs.between else _PHASES[rs.j]
        return Decision(cr.name, Mode.HM, rs.i, phase, True, rs.stop, rs.grip, reason,
                        speed_scale=0.0)

    def _cut_point(self, k: int, cr: CompiledRobot, rs: RobotState, ctx: Ctx, t: float
                   ) -> ModeSwitch:
        """HM -> AM: the cut-point j_k^* and the next subtask i_k^* (Eq. 11-13, Table I)."""
        rs.mode = Mode.AM
        if not rs.started:
            rs.started = True
            return ModeSwitch(cr.name, t, Mode.AM, "start")
        if rs.between or not self.options.cut_points:
            return ModeSwitch(cr.name, t, Mode.AM, "resume")
        i = rs.i
        st = cr.subtasks[i - 1]
        P = ctx.P
        tol = self._tol
        # f1: S_k^i "has not been completed": 1(d_k^{i2}), or a hold the others still need
        # (paper-notes N5).
        pending = self._pending(st, ctx, rs.completed, self.options.collaboration)
        robot_far = math.dist(P[k], st.engage(ctx)) > ENGAGE_HYSTERESIS * tol.engage
        # f3 to the object's box (N22): a hand anywhere along a bar is at the bar
        humans_far = True
        o = P[st.obj]
        q = ctx.Q[st.obj] if ctx.Q is not None else None
        size = self._sizes[st.obj]
        for h in self.model.human_idx:
            hp = P[h]
            if hp is not FAR_AWAY and box_distance(hp, o, q, size) <= tol.contact:
                humans_far = False
        i_star = self._choose(k, cr, ctx)
        f = environmental_features(pending, robot_far, humans_far, i, i_star)
        if f[3] and self.options.separation and self._engaged(k, cr, rs, st, ctx):
            # f4 = 1 (an earlier subtask to do again) in the middle of a collaboration: this
            # robot's manipulation held by its r̄, or a partner's wait on this very subtask.
            # Leaving it now would begin a phase against the spec (or strand the partner); the
            # earlier subtask comes next, when this one is done (N22).
            f = environmental_features(pending, robot_far, humans_far, i, i)
        diag = self._matrix.diag(f)
        j = self._matrix.phase(f)
        if j == 3 and self._leave_forbidden(rs, st, ctx, robot_far):
            j = 2
        rs.withdraw = (j == 1 and f[1] == 0)
        if rs.withdraw and i not in rs.grasp:
            o = self.spec.objects[self.model.object_names.index(st.obj_name)]
            rs.grasp[i] = (o.position, tuple(a + b for a, b in zip(o.position, st.offset)))
        if not f[0]:
            # f1 = 0: the manipulation is done (by whoever did it), as when manipulate ends in
            # AM; from now on only the geometry can re-open the subtask (N3).
            rs.completed.add(i)
        # Rank: when this phase first ran; a phase never run yet comes after all (N11).
        rank = rs.first_entry.get((i, j), _INF)
        rs.j = j
        rs.first_entry.setdefault((i, j), t)
        rs.cut = Cut(rank, i, j)
        return ModeSwitch(cr.name, t, Mode.AM, "cut-point", f, diag, i, j, i_star)

    def _leave_forbidden(self, rs: RobotState, st: CompiledSubtask, ctx: Ctx,
                         robot_far: bool) -> bool:
        """Ω_H^3 leaves for a hand by the object (f3 = 0), but the manipulation this robot
        stands at is one its r̄^{i2} still holds: leaving would begin a phase against the spec.

        A press or hold (no grasp) is left only when the hand has taken it over: a palm where
        the finger is (N22). A grasp is left when a hand holds the object with the gripper
        (A-(a), P-(b): the person has priority, the leave stands), but not when the object is
        at this subtask's target and no palm is on it (within :data:`HAND_ON` of its box), only
        near it (within ``tolerances.contact``, f3): packing draw 78, a person took c1 where A1
        held it at its target, put it back and let go, and A1's leave left it unheld for 2 s.
        The robot keeps its hold; a person who then takes the object pulls it out of the pads,
        and the gripper yields to the pull (:meth:`_yields`) as to any other (paper-notes N28,
        item 4).
        """
        if not (rs.j == 2 and self.options.separation and self.options.collaboration
                and not robot_far and st.rbar[1] is not None and st.rbar[1](ctx)):
            return False
        if st.grasps:
            return (math.dist(ctx.P[st.obj], st.target_now(ctx)) <= self._tol.target
                    and not any(self._hands_on(st.obj, ctx, HAND_ON)))
        return not self._palm_at(st.engage(ctx), ctx)

    def _carried_together(self, m: int, oc: Cut, obj: int) -> bool:
        """Robot ``m``'s cut-point ``oc`` manipulates object row ``obj`` too: two arms that carry
        one object carry it together, and one that waited for the other's cut-point (N11) would
        hold its end still while the other moved off with it (case A-(b): the bar slipped out
        of A2's pads; paper-notes N28)."""
        return oc.j == 2 and self.model.robots[m].subtasks[oc.i - 1].obj == obj

    def _co_held(self, rs: RobotState, o: int) -> bool:
        """Another robot's gripper holds object row ``o`` too (lowering one end of a carried
        bar would wrench it in the other's pads)."""
        return any(other is not rs and other.holding is not None and other.holding[0] == o
                   for other in self.state.robots)

    def _held_out(self, o: int, ctx: Ctx) -> bool:
        """Object row ``o`` is off every support (:class:`SupportModel`): a hand on it holds it
        out, the hand-over exception's case. A hand resting on the bar where a gripper is to take
        it holds nothing out; with the exception the gripper came down onto the hand at the
        contact speed (assembly draw 24; paper-notes N28)."""
        return not self._support.supported(o, ctx)

    def _palm_at(self, point, ctx: Ctx) -> bool:
        """A tracked hand is within ``tolerances.contact`` of ``point``."""
        c = self._tol.contact
        return any(ctx.P[h] is not FAR_AWAY and math.dist(ctx.P[h], point) <= c
                   for h in self.model.human_idx)

    def _held_waits(self, k: int, ctx: Ctx):
        """(m, state, subtask, r̄^{i2}) of every other robot that stands in AM at a manipulate,
        waiting, with its r̄^{i2} holding: a manipulation held for a partner's step."""
        for m, (cm, other) in enumerate(zip(self.model.robots, self.state.robots)):
            if (m == k or other.between or other.j != 2 or other.mode is not Mode.AM
                    or not other.waiting):
                continue
            ost = cm.subtasks[other.i - 1]
            fn = ost.rbar[1]
            if fn is not None and fn(ctx):
                yield m, other, ost, fn

    def _awaited(self, k: int, rs: RobotState, nxt: int, ctx: Ctx) -> int | None:
        """A later subtask of robot ``k`` than ``nxt`` that a partner's manipulation waits on
        now (its held r̄^{i2} refers to it: a hold or a press it cannot leave) and ``k`` has not
        done: done first, since an earlier subtask re-opened by a person (``nxt``) would wait on
        that very partner (N22: an order the conditions allow). A partner waiting in an approach
        is not served first: nothing holds it there."""
        best = None
        for m, other, ost, fn in self._held_waits(k, ctx):
            refs = ost.rbar_refs[1]
            if (k, nxt) in refs:
                return None  # the re-opened subtask is itself what the partner waits for
            for x, n in refs:
                if x == k and n > nxt and n not in rs.completed and (best is None or n < best):
                    best = n
        return best

    def _awaited_again(self, k: int, rs: RobotState, nxt: int | None, ctx: Ctx) -> int | None:
        """A finished subtask of robot ``k`` before ``nxt`` (Eq. 8's choice; None: done) that a
        partner's held manipulation waits for again: the partner stands in AM at its manipulate,
        its r̄^{i2} holds, and would not if ``k`` stood at that subtask's contact point. The
        latest such subtask, once per wait (as :meth:`_unblock` redoes one, but when ``k``
        chooses, not after the cell has stalled, and only where the redo ends the wait).

        Packing draw 70: a person moved the packed c1 out; A1 placed it again and, for A2's
        fix of c1 ("until A1 touches c2"), touched c2 again, whose r̄ ("until A2 touches c2")
        then waited on A2's S2, finished long before. A2, choosing by Eq. (8), went on to S4,
        whose press waits for A1 at home: each held a manipulation for the other, `blocked`.
        Doing S2 again first lets the chain of holds run down the sequence in the order its
        conditions allow (paper-notes N29).
        """
        cr = self.model.robots[k]
        s = self.state
        for m, other, ost, fn in self._held_waits(k, ctx):
            wait = (m, other.activated.get(other.i), other.between, other.j)
            for n in sorted({n for x, n in ost.rbar_refs[1] if x == k}, reverse=True):
                if n not in rs.completed or (nxt is not None and n >= nxt):
                    continue
                if (wait, k, n) in s.redone and not self._undone(k, n, ctx):
                    continue
                point = cr.subtasks[n - 1].engage(ctx)
                if point is FAR_AWAY or not all(math.isfinite(v) for v in point):
                    continue
                P = list(ctx.P)
                P[k] = tuple(point)
                if not fn(Ctx(P, ctx.Q, ctx.E)):
                    s.redone.add((wait, k, n))
                    return n
        return None

    def _engaged(self, k: int, cr: CompiledRobot, rs: RobotState, st: CompiledSubtask,
                 ctx: Ctx) -> bool:
        """Subtask ``st`` of robot ``k`` is part of a collaboration in progress: the robot was
        manipulating and r̄^{i2} holds it, or another robot waits in a phase whose r̄ refers
        to this subtask and holds."""
        if rs.j == 2 and st.rbar[1] is not None and st.rbar[1](ctx):
            return True
        me = (k, st.i)
        for m, (cm, other) in enumerate(zip(self.model.robots, self.state.robots)):
            if m == k or other.between:
                continue
            ost = cm.subtasks[other.i - 1]
            fn = ost.rbar[other.j - 1]
            if fn is not None and me in ost.rbar_refs[other.j - 1] and fn(ctx):
                return True
        return False

    # -- automatic mode ---------------------------------------------------------------------

    def _pending(self, st: CompiledSubtask, ctx: Ctx, completed: set[int],
                 use_rbar: bool = True) -> bool:
        """r_k^{i2} ∨ r̄_k^{i2}: the manipulation of S_k^i still has to happen.

        r̄ only keeps a subtask pending until its manipulate phase has ended once: a hold that
        the other arm no longer needs is not re-opened when that arm moves on; only the
        geometry (the object off its target) re-opens a finished subtask (paper-notes N3).
        """
        if math.dist(ctx.P[st.obj], st.target_now(ctx)) > self._tol.target:
            return True
        fn = st.rbar[1]
        return fn is not None and use_rbar and st.i not in completed and fn(ctx)

    def _choose(self, k: int, cr: CompiledRobot, ctx: Ctx) -> int | None:
        """i_k^* = argmax_i a_k^i (Eq. 8, 13): the first subtask whose goal is pending while
        the one before it is met. An object not yet added takes no part; nor does a subtask
        whose object a subtask activated after it has given another target (it is silenced)."""
        s = self.state
        rs = s.robots[k]
        completed = rs.completed
        prev = False
        for st in cr.subtasks:
            o = st.obj
            if o not in s.seen:
                prev = False
                continue
            if self._silenced(k, rs, st, ctx):
                prev = False
                continue
            if st.i in completed and math.dist(ctx.P[o], st.target_now(ctx)) > self._tol.target:
                # The geometry re-opens a finished subtask, and it stays open until its
                # manipulation ends again: r̄ counts again once the object is back (N16).
                completed.discard(st.i)
            pending = self._pending(st, ctx, completed)
            if pending and not prev:
                return st.i
            prev = pending
        return None

    def _silenced(self, k: int, rs: RobotState, st: CompiledSubtask, ctx: Ctx) -> bool:
        """Eq. (8)'s second case: the object's goal "has been updated in the future".

        True when a subtask started after this one last ran gave the object another target,
        or when a later subtask of this robot on the same object has already started or already
        has its goal met (somebody else did it)."""
        last = self.state.latest_target.get(st.obj)
        if last is not None and last[1] != st.target_key:
            mine = rs.activated.get(st.i)
            own_earlier = last[2] == k and last[3] < st.i
            # (N17) this robot redoing an earlier subtask on the object (a placement before a
            # push) does not silence the later one: its sequence comes back to it.
            if not own_earlier and (
                    (last[0] > mine) if mine is not None else (last[2] == k and last[3] > st.i)):
                later = self.model.robots[last[2]].subtasks[last[3] - 1]
                if not self._beyond(st, later, ctx):
                    return True
        for later in self.model.robots[k].later_same_object[st.i - 1]:
            if later.target_key != st.target_key and (
                    later.i in rs.activated
                    or math.dist(ctx.P[later.obj], later.target_now(ctx)) <= self._tol.target):
                if not self._beyond(st, later, ctx):
                    return True
        return False

    def _redo_from(self, x: int, n: int, ctx: Ctx) -> int:
        """Where robot x's redo of its subtask n starts: a push whose object a person moved
        where the push cannot bring it back (N17's :meth:`_beyond`) starts from the placement
        before it; the push follows in its order (seen: a push asked again for a block moved
        19 cm off the bar chattered between approach and manipulate until the time ran out)."""
        subs = self.model.robots[x].subtasks
        st = subs[n - 1]
        if st.grasps:
            return n
        for m in range(n - 1, 0, -1):
            p = subs[m - 1]
            if p.obj == st.obj and p.grasps:
                return m if self._beyond(p, st, ctx) else n
        return n

    def _beyond(self, st: CompiledSubtask, later: CompiledSubtask, ctx: Ctx) -> bool:
        """N17: a later subtask that does not grasp (a push) only corrects what the placement
        before it left: with the object much farther from the push's target than the
        placement's target is, the push cannot bring it back, and the placement is redone."""
        if later.grasps:
            return False
        goal = later.target_now(ctx)
        axis = later.push_axis
        if axis is not None:
            # N30: a push moves its object only forward along its axis; off that line (a block
            # moved sideways off the bar) or past its target, the placement comes first.
            if ctx.Q is not None:
                axis = rotate(ctx.Q[later.obj], axis)
            if not push_reaches(ctx.P[later.obj], goal, axis, self._tol.target):
                return True
        reach = math.dist(st.target_now(ctx), goal)
        return math.dist(ctx.P[st.obj], goal) > 1.5 * reach + self._tol.target

    def _set(self, rs: RobotState, j: int, t: float) -> None:
        rs.j = j
        rs.first_entry.setdefault((rs.i, j), t)
        rs.cut = None  # a cut-point is done once its phase is

    def _progress(self, k: int, cr: CompiledRobot, rs: RobotState, ctx: Ctx, t: float
                  ) -> Decision:
        """Eq. (6)-(9) in AM, from the robot's place in the monitor."""
        P = ctx.P
        x = P[k]
        tol = self._tol
        dist = math.dist
        if rs.cut is not None:
            cut = rs.cut
            if rs.between or rs.i != cut.i or rs.j != cut.j:
                rs.cut = None
            else:
                # Wait for an earlier cut-point only of a robot the collaboration conditions
                # relate to this one, and only while that robot is moving to do it: one held by
                # r̄ may be waiting for this very robot (paper-notes N11).
                related = self.model.related[k]
                mine = cr.subtasks[rs.i - 1].obj
                for m, other in enumerate(self.state.robots):
                    oc = other.cut
                    if (m != k and m in related and oc is not None and oc.rank < cut.rank
                            and other.mode is Mode.AM and not other.waiting
                            and not (cut.j == 2 and self._carried_together(m, oc, mine))):
                        return Decision(cr.name, Mode.AM, rs.i, _PHASES[rs.j], True,
                                        rs.stop, rs.grip, "cut-point-order", False)
        for _ in range(12):
            if rs.between:
                c = rs.i
                if c == 0 and not rs.gate_passed:
                    if cr.start is not None and cr.start(ctx):
                        rs.grip = False
                        # (what the start gate waits on, for the stall's wait-for graph, as
                        # for any gate between subtasks)
                        rs.gate_refs = cr.start_refs
                        return Decision(cr.name, Mode.AM, 0, Phase.LEAVE, True, cr.home, False)
                    # Open once, open: S^0's leave is over once its r̄ has let the robot go
                    # (a partner passing its home, for one tick), even if the subtask it then
                    # chooses waits at its own gate (a person did the first one, N24). S1's
                    # approach, whenever it comes, is still gated by the start condition.
                    rs.gate_passed = True
                nxt = rs.redo if rs.redo is not None else self._choose(k, cr, ctx)
                if (nxt is not None and rs.redo is None and self.options.separation
                        and nxt < max(rs.activated, default=0)):
                    # (a subtask it had gone past: re-opened by a person)
                    later = self._awaited(k, rs, nxt, ctx)
                    if later is not None:
                        nxt = later
                if rs.redo is None and self.options.separation and self.options.collaboration:
                    again = self._awaited_again(k, rs, nxt, ctx)
                    if again is not None:
                        nxt = rs.redo = self._redo_from(k, again, ctx)
                        rs.completed.discard(again)
                        rs.completed.discard(nxt)
                home = cr.home if c == 0 else cr.subtasks[c - 1].home
                if nxt is None:
                    rs.grip = False
                    rs.idle = True
                    return Decision(cr.name, Mode.AM, None, None, False, home, False, "done")
                rs.idle = False
                gate = cr.start if nxt == 1 else cr.subtasks[nxt - 2].rbar[2]
                if gate is not None and gate(ctx):
                    rs.grip = False
                    rs.j = 3
                    rs.gate_refs = cr.start_refs if nxt == 1 else \
                        cr.subtasks[nxt - 2].rbar_refs[2]
                    return Decision(cr.name, Mode.AM, c, Phase.LEAVE, True, home, False)
                rs.i, rs.between, rs.withdraw = nxt, False, False
                redo = rs.redo is not None
                rs.redo = None
                # The sequence has moved on: what r̄ asked of the subtasks before this one no
                # longer re-opens them (only their geometry can), N3.
                rs.completed.update(range(1, nxt))
                rs.completed.discard(nxt)
                es = self.state
                es.activations += 1
                rs.activated[nxt] = es.activations
                st = cr.subtasks[nxt - 1]
                if not redo:
                    # (a redo for a partner gives its object no new goal: it is at it already)
                    es.latest_target[st.obj] = (es.activations, st.target_key, k, nxt)
                self._set(rs, 1, t)
                continue
            st = cr.subtasks[rs.i - 1]
            j = rs.j
            if j == 1:
                if rs.withdraw:
                    obj_at = rs.grasp[rs.i][0]
                    if dist(P[st.obj], obj_at) <= tol.target:
                        rs.withdraw = False
                        self._set(rs, 3, t)
                        continue
                    rs.grip = True
                    # As in manipulate: drive the object back to where it was grasped (the grip
                    # may have slipped meanwhile), not the hand.
                    o = P[st.obj]
                    aim = (x[0] + obj_at[0] - o[0], x[1] + obj_at[1] - o[1],
                           x[2] + obj_at[2] - o[2])
                    return Decision(cr.name, Mode.AM, rs.i, Phase.APPROACH, False, aim, True,
                                    "", True)
                eng = st.engage(ctx)
                r1 = dist(x, eng) > tol.engage
                rb = st.rbar[0]
                rb1 = rb is not None and rb(ctx)
                if not r1 and not rb1:
                    rs.grasp[rs.i] = (tuple(P[st.obj]), tuple(x))
                    self._set(rs, 2, t)
                    continue
                rs.grip = st.grasps and not r1
                if not r1 and st.grasps:
                    # Engaged and gripping while r̄ holds the phase (a two-arm carry waits for
                    # the other arm): this is where it took the object, for a later withdraw.
                    rs.grasp.setdefault(rs.i, (tuple(P[st.obj]), tuple(x)))
                # Engaged and held by r̄: stay put. Chasing the grasp point of an object one is
                # holding would drag it along (the grasp is never exactly at the point).
                aim = (eng[0], eng[1], eng[2]) if r1 else (x[0], x[1], x[2])
                return Decision(cr.name, Mode.AM, rs.i, Phase.APPROACH, not r1, aim, rs.grip)
            if j == 2:
                r1 = dist(x, st.engage(ctx)) > ENGAGE_HYSTERESIS * tol.engage
                rb = st.rbar[0]
                if r1 or (rb is not None and rb(ctx)):
                    # Ω_22 closed again: the robot lost the object (Eq. 6 without the latch).
                    self._set(rs, 1, t)
                    continue
                r2 = dist(P[st.obj], st.target_now(ctx)) > tol.target
                rb = st.rbar[1]
                rb2 = rb is not None and rb(ctx)
                if not r2 and not rb2:
                    rs.completed.add(rs.i)
                    self._set(rs, 3, t)
                    continue
                rs.grip = st.grasps
                # Drive the object, not the hand, to its target: the grasp is never exactly at
                # the grasp point, and d^{i2} is what the phase has to bring to zero.
                o = P[st.obj]
                tg = st.target_now(ctx)
                aim = (x[0] + tg[0] - o[0], x[1] + tg[1] - o[1], x[2] + tg[2] - o[2])
                return Decision(cr.name, Mode.AM, rs.i, Phase.MANIPULATE, not r2, aim, rs.grip)
            # j == 3
            if (rs.holding is not None and rs.holding[0] == st.obj and self.options.separation
                    and not self._support.supported(st.obj, ctx)
                    and not self._hand_on(st.obj, ctx)):
                # A leave chosen because a hand was by the object it carries (f3 = 0, Ω_H^3),
                # while nobody took it: the robot still has it, and the task still needs it
                # placed. Opening here would drop it (N22).
                self._set(rs, 2, t)
                continue
            r3 = dist(x, st.home) > tol.home
            rb = st.rbar[2] if self._leave_waits(rs) else None
            rb3 = rb is not None and rb(ctx)
            if not r3 and not rb3:
                rs.between = True
                rs.withdraw = False
                rs.cut = None
                continue
            rs.grip = False
            return Decision(cr.name, Mode.AM, rs.i, Phase.LEAVE, not r3, st.home, False)
        raise RuntimeError(f"{cr.name}: the monitor did not settle in one tick (spec loop?)")
