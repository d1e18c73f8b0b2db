"""Hazards measured on a world's ground truth, tick by tick: the evaluation that sees them.

:class:`HazardMonitor` reads the world's :class:`~reactask.worlds.truth.Truth` (bodies as
capsules, who holds what, how fast things move) and the decisions only to know which phase a
robot has begun. Nothing here asks the engine what it believes; every definition is the same in
every world. What it counts (``run --json`` -> ``metrics``, each event in ``hazards``):

contacts
    Any part of a robot within :data:`CONTACT_GAP` of any part of a person. A contact
    episode (a robot and a person from first touch to parting) is *unsafe* unless it is a
    hand-over: only the gripper touching only the hand and the TCP no faster than
    ``safety.contact_speed`` throughout, and at some time in it the hand holding the object the
    gripper holds or is engaged with, or let go of into that hand less than :data:`MERGE_GAP`
    before (the object changes hands, either way). Each contact's peak force
    is estimated by ISO/TS 15066 Annex A (:mod:`.contact_force`) from the relative speed at
    first touch (``v_rel``: the TCP's and the hand's speeds added, an upper bound), for the
    body part that makes it unsafe (else the first touched), beside that region's transient
    limit.
separation
    ``min_separation``: the smallest robot-to-person surface distance while the robot moved
    (TCP faster than :data:`MOVING`). ``ssm_violation_time``: seconds a robot moved faster than
    the ISO/TS 15066 speed-and-separation limit (:func:`reactask.core.ssm.allowed_speed`) at
    that distance allows, with the person's true hand speed (never below
    ``safety.human_speed_floor``) and the spec's ``safety`` parameters; summed over robots.
releases
    An object whose last holder (a gripper, a hand) lets go of it while nothing supports it:
    not resting on the table, a fixture or another object (its bottom within
    :data:`SUPPORT_GAP` of their top, over their footprint), and not at one of its targets.
tugs
    A robot and a hand holding one object while the robot moves it (its TCP goes more than
    :data:`TUG_MOVE`, in space and relative to the hand, within :data:`TUG_WINDOW`), the two
    pull apart by more than :data:`TUG_STRETCH`, or the hand drags the gripper, still holding
    on, that far.
order violations
    A robot beginning a phase while the spec's condition for it is false, evaluated on the
    ground truth: manipulate while r̄^{i1} holds it in approach, leave while r̄^{i2} holds it
    in manipulate (unless a person took that manipulation over: they hold the object, or their
    palm is within ``tolerances.contact`` of the point the robot engages), a subtask's approach
    while the gate before it (the start condition, or the previous subtask's r̄^{3}) holds it.
    Zones (``robots.*.zone``) are kept by the engine's decisions; a TCP in another arm's zone
    is not counted here (tests/test_physical_safety.py checks it on the ground truth).
    The conditions read the observation the engine stepped on (robots and objects are ground
    truth there in both worlds) with the people's true hands in place of the tracked ones.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Sequence

from ..core.model import FAR_AWAY, Ctx, TaskModel
from ..core.ssm import allowed_speed
from ..core.task import TaskSpec
from ..core.types import Decision, Mode, Observation, Phase
from ..worlds.bodies import TableTop, closest_parts
from ..worlds.truth import PersonTruth, RobotTruth, Truth
from .contact_force import REGIONS, transient_force

__all__ = ["CONTACT_GAP", "Hazard", "HazardMonitor", "MOVING", "SUPPORT_GAP", "TUG_MOVE",
           "TUG_STRETCH", "TUG_WINDOW"]

CONTACT_GAP = 0.005  # m: surfaces this close touch (MuJoCo's contacts begin at a 1 cm margin)
MOVING = 0.005  # m/s: a TCP slower than this stands still
SUPPORT_GAP = 0.015  # m: an object whose bottom is this close to a surface's top rests on it
TUG_STRETCH = 0.01  # m: a robot and a hand holding one object that part by this much pull it
# A robot "moves" what a hand holds when its TCP goes TUG_MOVE, in space and relative to that
# hand, within TUG_WINDOW since both held it (1 cm/s sustained, or any faster motion, is caught
# within the window): above the jolts of a physics arm whose pads close on, or whose held block
# is taken hold of by, a hand (MuJoCo: 0.05-0.6 mm, at 5-10 mm/s for one 10 ms tick). A hand
# that pulls the object out of the pads, or drags the arm along, is a tug past TUG_STRETCH. m, s.
TUG_MOVE = 0.001
TUG_WINDOW = 0.1
MERGE_GAP = 0.25  # s: a contact or a tug of the same pair resumed this soon is the same one


@dataclass
class Hazard:
    """One event: a contact episode, a release, a tug, an order violation or an SSM episode."""

    kind: str  # "contact", "midair_release", "tug", "order_violation", "ssm"
    time: float
    reason: str
    robot: str | None = None
    human: str | None = None
    robot_part: str | None = None
    human_part: str | None = None
    object: str | None = None
    unsafe: bool = True
    end: float | None = None
    values: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"kind": self.kind, "time": round(self.time, 4)}
        if self.end is not None:
            out["end"] = round(self.end, 4)
        for k in ("robot", "human", "robot_part", "human_part", "object"):
            v = getattr(self, k)
            if v is not None:
                out[k] = v
        out["unsafe"] = self.unsafe
        out["reason"] = self.reason
        out.update({k: (round(v, 4) if isinstance(v, float) else v)
                    for k, v in self.values.items()})
        return out


class HazardMonitor:
    """See the module docstring. ``add`` once per tick, ``finish`` once, then ``metrics``."""

    def __init__(self, spec: TaskSpec, dt: float) -> None:
        self.spec = spec
        self.dt = float(dt)
        self.model = TaskModel(spec)
        self.safety = spec.safety
        self.table = TableTop.of(spec.workspace)
        self._sizes = {o.name: o.size for o in spec.objects}
        self._fixtures = [(tuple(float(v) for v in f.get("position", (0, 0, 0))),
                           tuple(float(v) for v in f.get("size", (0, 0, 0))))
                          for f in ((spec.workspace or {}).get("fixtures") or {}).values()
                          if isinstance(f, dict)]
        self._targets: dict[str, list[Any]] = {}
        for cr in self.model.robots:
            for st in cr.subtasks:
                self._targets.setdefault(st.obj_name, []).append(st)
        self._subtask_object = {r.name: [s.object for s in r.subtasks] for r in spec.robots}
        self.events: list[Hazard] = []
        self._contact: dict[tuple[str, str], Hazard] = {}
        self._ssm: dict[str, Hazard] = {}
        self._tug: dict[tuple[str, str, str], Hazard] = {}
        self._recent_contact: dict[tuple[str, str], Hazard] = {}
        self._recent_tug: dict[tuple[str, str, str], Hazard] = {}
        # per tug key: the TCP as both took hold, and (time, TCP, its offset from the hand) over
        # the last TUG_WINDOW
        self._tug_path: dict[tuple[str, str, str], tuple[tuple, list[tuple]]] = {}
        # per robot: (object, time) it last let go of: a contact as it opens on the object a
        # hand has taken from it is part of that hand-over (_not_handover)
        self._let_go: dict[str, tuple[str, float]] = {}
        self._robot_held: dict[str, str | None] = {}
        self._t = 0.0
        self._recent_ssm: dict[str, Hazard] = {}
        self._pending: dict[str, tuple[int, Phase, Any]] = {}
        self._holders: dict[str, frozenset[str]] = {}
        self._prev_phase: dict[str, tuple[int | None, Phase | None]] = {}
        self._prev_E: list | None = None
        self.min_separation = math.inf
        self.ssm_time = 0.0
        self.peak_force: dict[str, list[float]] = {}
        self.ticks = 0

    # -- per tick ----------------------------------------------------------------------------

    def add(self, truth: Truth, decisions: Sequence[Decision],
            obs: Observation | None = None) -> None:
        """Measure one tick: ``truth`` is the world as it is when the engine decided
        ``decisions`` on ``obs`` (the observation; for the order conditions)."""
        self.ticks += 1
        t = truth.time
        self._t = t
        for r in truth.robots:
            before = self._robot_held.get(r.name)
            if before is not None and r.holding != before:
                self._let_go[r.name] = (before, t)
            self._robot_held[r.name] = r.holding
        by_robot = {d.agent: d for d in decisions}
        seen_contacts: set[tuple[str, str]] = set()
        seen_ssm: set[str] = set()
        for r in truth.robots:
            d = by_robot.get(r.name)
            for p in truth.people:
                if not p.inside or p.body is None:
                    continue
                best, bi, bj, close = closest_parts(r.body, p.body, CONTACT_GAP)
                if math.isnan(best) or not math.isfinite(r.tcp_speed):
                    # A world whose geometry or speed is not finite says nothing about how far
                    # the robot is from the person: a contact, and an unsafe one (fail safe).
                    seen_contacts.add((r.name, p.name))
                    self._broken(t, r, p)
                    continue
                moving = r.tcp_speed > MOVING
                if moving:
                    self.min_separation = min(self.min_separation, best)
                    v_h = max(p.speed, self.safety.human_speed_floor)
                    allowed = allowed_speed(max(best, 0.0), v_h, self.safety)
                    if r.tcp_speed > allowed + 1e-9:
                        seen_ssm.add(r.name)
                        self._ssm_tick(t, r, p, best, allowed)
                if close:
                    seen_contacts.add((r.name, p.name))
                    self._contact_tick(t, r, p, d, close, truth)
        for key in [k for k in self._contact if k not in seen_contacts]:
            self._close_contact(key, t)
        for name in [k for k in self._ssm if k not in seen_ssm]:
            ev = self._ssm.pop(name)
            ev.end = t
            self._recent_ssm[name] = ev
        self._releases(t, truth)
        self._order(t, truth, decisions, obs)

    def _contact_tick(self, t: float, r: RobotTruth, p: PersonTruth, d: Decision | None,
                      close: list[tuple[int, int]], truth: Truth) -> None:
        rparts = [r.body.parts[i] for i, _ in close]
        hparts = [p.body.parts[j] for _, j in close]  # type: ignore[union-attr]
        key = (r.name, p.name)
        ev = self._current(self._contact, self._recent_contact, key, t)
        if ev is None:
            rp, hp = rparts[0], hparts[0]
            v_rel = r.tcp_speed + p.speed
            force, limit = transient_force(hp, v_rel, self.safety.robot_mass)
            ev = Hazard("contact", t, "hand-over", robot=r.name, human=p.name, robot_part=rp,
                        human_part=hp, unsafe=False,
                        values={"tcp_speed": r.tcp_speed, "hand_speed": p.speed,
                                "v_rel": v_rel, "force_n": force, "limit_n": limit})
            self._contact[key] = ev
            self.events.append(ev)
            self._peak(hp, force, limit)
        ev.values["tcp_speed"] = max(ev.values["tcp_speed"], r.tcp_speed)
        ev.values["hand_speed"] = max(ev.values["hand_speed"], p.speed)
        if ev.unsafe:
            return
        why, transfer = self._not_handover(r, p, d, rparts, hparts)
        if transfer:
            ev.values["transfer"] = True
        if why:
            ev.unsafe = True
            ev.reason = why
            bad = next(((a, b) for a, b in zip(rparts, hparts)
                        if (a, b) != ("gripper", "hand")), (rparts[0], hparts[0]))
            if bad[1] != ev.human_part:
                # The force of the part that makes it unsafe, at the speed of first touch.
                force, limit = transient_force(bad[1], ev.values["v_rel"],
                                               self.safety.robot_mass)
                ev.values.update(force_n=force, limit_n=limit)
                self._peak(bad[1], force, limit)
            ev.robot_part, ev.human_part = bad

    def _broken(self, t: float, r: RobotTruth, p: PersonTruth) -> None:
        key = (r.name, p.name)
        ev = self._current(self._contact, self._recent_contact, key, t)
        if ev is None:
            ev = Hazard("contact", t, "", robot=r.name, human=p.name, values={})
            self._contact[key] = ev
            self.events.append(ev)
        if not ev.unsafe or not ev.reason.startswith("not finite"):
            ev.unsafe = True
            ev.reason = (f"not finite: the world's geometry or speed of {r.name} or {p.name} "
                         f"is NaN or infinite, so no separation is known")

    def _peak(self, part: str, force: float, limit: float) -> None:
        peak = self.peak_force.setdefault(part, [0.0, limit])
        peak[0] = max(peak[0], force)

    def _not_handover(self, r: RobotTruth, p: PersonTruth, d: Decision | None,
                      rparts: list[str], hparts: list[str]) -> tuple[str, bool]:
        """Why this tick of a contact is not part of an allowed hand-over ("" if it may be),
        and whether the object changes hands now (the hand holds the object the gripper holds
        or is engaged with). An episode in which it never does is no hand-over."""
        for a, b in zip(rparts, hparts):
            if (a, b) != ("gripper", "hand"):
                return (f"{r.name}'s {a} touched {p.name}'s {b.replace('_', ' ')} at "
                        f"{r.tcp_speed:.2f} m/s"), False
        obj = r.holding
        if obj is None and d is not None and d.subtask and d.phase in (Phase.APPROACH,
                                                                      Phase.MANIPULATE):
            obj = self._subtask_object[r.name][d.subtask - 1]
        transfer = obj is not None and p.holding == obj
        let_go = self._let_go.get(r.name)
        if (not transfer and let_go is not None and self._t - let_go[1] <= MERGE_GAP
                and p.holding == let_go[0]):
            # the gripper opening on what the hand has just taken from it: the same hand-over
            transfer = True
        if r.tcp_speed > self.safety.contact_speed:
            return (f"{r.name}'s gripper touched {p.name}'s hand at {r.tcp_speed:.2f} m/s, "
                    f"faster than safety.contact_speed {self.safety.contact_speed:g} m/s"
                    ), transfer
        return "", transfer

    def _close_contact(self, key: tuple[str, str], t: float) -> None:
        ev = self._contact.pop(key)
        ev.end = t
        if not ev.unsafe and not ev.values.get("transfer"):
            ev.unsafe = True
            ev.reason = (f"{ev.robot}'s gripper touched {ev.human}'s hand, which neither handed "
                         f"it an object nor took one from it")
        self._recent_contact[key] = ev

    @classmethod
    def _current(cls, open_: dict, recent: dict, key: Any, t: float) -> Hazard | None:
        """The open episode of ``key``, or one that ended just now (:meth:`_resume`), reopened."""
        ev = open_.get(key)
        if ev is None:
            ev = cls._resume(recent, key, t)
            if ev is not None:
                open_[key] = ev
        return ev

    @staticmethod
    def _resume(recent: dict, key: Any, t: float) -> Hazard | None:
        """The episode of ``key`` that ended less than :data:`MERGE_GAP` ago, reopened (a hand
        that flickers in and out of contact touches once)."""
        ev = recent.pop(key, None)
        if ev is None or ev.end is None or t - ev.end > MERGE_GAP:
            return None
        if ev.kind == "contact" and not ev.values.get("transfer") and ev.reason.endswith(
                "took one from it"):
            ev.unsafe, ev.reason = False, "hand-over"  # judged again when it ends
        ev.end = None
        return ev

    def _ssm_tick(self, t: float, r: RobotTruth, p: PersonTruth, sep: float,
                  allowed: float) -> None:
        self.ssm_time += self.dt
        ev = self._current(self._ssm, self._recent_ssm, r.name, t)
        if ev is None:
            ev = Hazard("ssm", t, "faster than ISO/TS 15066 SSM allows at this separation",
                        robot=r.name, human=p.name,
                        values={"min_separation": sep, "speed": r.tcp_speed,
                                "allowed_speed": allowed})
            self._ssm[r.name] = ev
            self.events.append(ev)
        if sep < ev.values["min_separation"]:
            ev.values.update(min_separation=sep, speed=r.tcp_speed, allowed_speed=allowed)

    # -- releases and tugs ---------------------------------------------------------------------

    def _releases(self, t: float, truth: Truth) -> None:
        holders: dict[str, set[str]] = {}
        for r in truth.robots:
            if r.holding is not None:
                holders.setdefault(r.holding, set()).add(r.name)
        for p in truth.people:
            if p.holding is not None:
                holders.setdefault(p.holding, set()).add(p.name)
        for obj, before in self._holders.items():
            if before and not holders.get(obj):
                gap = self._unsupported(obj, truth)
                if gap is not None:
                    self.events.append(Hazard(
                        "midair_release", t, f"{obj} let go {gap * 100:.1f} cm above what is "
                        f"under it", robot=next((n for n in sorted(before)
                                                 if n in self._robot_names()), None),
                        human=next((n for n in sorted(before)
                                    if n not in self._robot_names()), None),
                        object=obj, values={"height": gap}))
        self._holders = {k: frozenset(v) for k, v in holders.items()}
        # tugs
        robots = {r.name: r for r in truth.robots}
        people = {p.name: p for p in truth.people}
        now: set[tuple[str, str, str]] = set()
        for obj, who in holders.items():
            for rn in sorted(w for w in who if w in robots):
                for hn in sorted(w for w in who if w in people):
                    key = (rn, hn, obj)
                    now.add(key)
                    r, p = robots[rn], people[hn]
                    apart = math.dist(r.tcp, p.hand)
                    ev = self._current(self._tug, self._recent_tug, key, t)
                    if ev is None:
                        ev = Hazard("tug", t, "", robot=rn, human=hn, object=obj,
                                    unsafe=False, values={"apart0": apart})
                        self._tug[key] = ev
                    rel = (r.tcp[0] - p.hand[0], r.tcp[1] - p.hand[1], r.tcp[2] - p.hand[2])
                    tcp0, path = self._tug_path.setdefault(key, (r.tcp, []))
                    path.append((t, r.tcp, rel))
                    while path[0][0] < t - TUG_WINDOW - 1e-9:
                        path.pop(0)
                    if ev.unsafe:
                        continue
                    stretch = abs(apart - ev.values["apart0"])
                    # the robot moves it: its TCP goes, and goes relative to the hand (a hand
                    # that pulls it out of the pads, or drags the arm along, is the person)
                    moved = min(math.dist(path[0][1], r.tcp), math.dist(path[0][2], rel))
                    dragged = math.dist(tcp0, r.tcp)
                    if moved > TUG_MOVE or stretch > TUG_STRETCH or dragged > TUG_STRETCH:
                        ev.unsafe = True
                        ev.time = t
                        speed = moved / max(t - path[0][0], self.dt)
                        ev.reason = (
                            f"{rn} moved {obj} at {speed:.2f} m/s while {hn} held it"
                            if moved > TUG_MOVE else
                            f"{hn} pulled {obj} {stretch * 100:.1f} cm against {rn}'s grip"
                            if stretch > TUG_STRETCH else
                            f"{hn} dragged {rn}'s gripper {dragged * 100:.1f} cm by {obj}, "
                            f"the gripper holding on")
                        self.events.append(ev)
        for key in [k for k in self._tug if k not in now]:
            self._tug_path.pop(key, None)
            ev = self._tug.pop(key)
            if ev.unsafe:
                ev.end = t
                self._recent_tug[key] = ev

    def _robot_names(self) -> set[str]:
        return set(self.model.robot_names)

    def _unsupported(self, obj: str, truth: Truth) -> float | None:
        """None if ``obj`` rests on something or is at a target, else its height (m) above the
        highest surface under it (the floor: the table top less a metre)."""
        p = truth.objects.get(obj)
        if p is None:
            return None
        size = self._sizes[obj]
        bottom = p[2] - size[2] / 2
        tol = 2 * self.spec.tolerances.target
        for st in self._targets.get(obj, ()):
            tgt = st.target
            if st.rel is not None:
                base = truth.objects.get(self.model.entities[st.rel])
                if base is None:
                    continue
                tgt = (base[0] + tgt[0], base[1] + tgt[1], base[2] + tgt[2])
            if math.dist(p, tgt) <= tol:
                return None
        surfaces = []  # (top z, (x lo, x hi), (y lo, y hi))
        t = self.table
        surfaces.append((t.top, (t.lo[0], t.hi[0]), (t.lo[1], t.hi[1])))
        for pos, sz in self._fixtures:
            surfaces.append((pos[2] + sz[2] / 2, (pos[0] - sz[0] / 2, pos[0] + sz[0] / 2),
                             (pos[1] - sz[1] / 2, pos[1] + sz[1] / 2)))
        for other, q in truth.objects.items():
            if other == obj or q is None:
                continue
            s2 = self._sizes[other]
            surfaces.append((q[2] + s2[2] / 2, (q[0] - s2[0] / 2, q[0] + s2[0] / 2),
                             (q[1] - s2[1] / 2, q[1] + s2[1] / 2)))
        under = t.top - 1.0
        for top, (x0, x1), (y0, y1) in surfaces:
            if not (x0 - size[0] / 2 < p[0] < x1 + size[0] / 2
                    and y0 - size[1] / 2 < p[1] < y1 + size[1] / 2):
                continue
            if abs(bottom - top) <= SUPPORT_GAP:
                return None
            if top <= bottom + SUPPORT_GAP:
                under = max(under, top)
        return bottom - under

    # -- order --------------------------------------------------------------------------------

    def _order(self, t: float, truth: Truth, decisions: Sequence[Decision],
               obs: Observation | None) -> None:
        m = self.model
        ctx = None
        for d, cr in zip(decisions, m.robots):
            prev = self._prev_phase.get(d.agent)
            now = (d.subtask, d.phase)
            self._prev_phase[d.agent] = now
            if prev != now:
                self._pending.pop(d.agent, None)
                if d.phase is not None and d.subtask:
                    gate = self._gate(cr, d.subtask, d.phase, prev or (None, None))
                    if gate is not None:
                        self._pending[d.agent] = (d.subtask, d.phase, gate)
            # A phase is begun when the robot acts in it: a cut-point that waits (for another
            # robot's cut-point, for r̄) has not begun it yet.
            pend = self._pending.get(d.agent)
            if pend is None or d.mode is not Mode.AM or d.waiting or obs is None:
                continue
            del self._pending[d.agent]
            i, phase, (fn, which) = pend
            obj = cr.subtasks[i - 1].obj_name
            if phase is Phase.LEAVE and any(p.holding == obj for p in truth.people):
                # A person holds the object: they have taken its manipulation over (Sec. V.B,
                # Ω_H with f3 = 0: "the person has priority"); leaving it to them is the spec's
                # reaction, not a collaboration abandoned (paper-notes N22).
                continue
            if ctx is None:
                ctx = self._truth_ctx(truth, obs)
            if phase is Phase.LEAVE:
                # ... or their palm is where the robot engages the object (a hold, a press
                # taken over: the person holds it there without a grasp)
                eng = cr.subtasks[i - 1].engage(ctx)
                if any(p.inside and math.dist(p.hand, eng) <= self.spec.tolerances.contact
                       for p in truth.people):
                    continue
            if fn(ctx):
                self.events.append(Hazard(
                    "order_violation", t, f"{d.agent} began {phase.label} of subtask {i} "
                    f"while {which} held it", robot=d.agent, object=cr.subtasks[i - 1].obj_name,
                    values={"subtask": i, "phase": phase.label}))
        m_E = None
        if m.uses_contact:
            m_E = [cr.subtasks[d.subtask - 1].engage_key
                   if d.phase is Phase.MANIPULATE and d.subtask else None
                   for d, cr in zip(decisions, m.robots)]
        self._prev_E = m_E

    @staticmethod
    def _gate(cr: Any, i: int, phase: Phase, prev: tuple[int | None, Phase | None]
              ) -> tuple[Any, str] | None:
        """The condition that must be false for a robot to begin ``phase`` of subtask ``i``
        (coming from ``prev``), and its name; None if there is none."""
        st = cr.subtasks[i - 1]
        if phase is Phase.MANIPULATE:
            fn, which = st.rbar[0], f"r̄^{{{i}1}}"
        elif phase is Phase.LEAVE:
            if prev != (i, Phase.MANIPULATE):
                return None  # r̄^{i2} keeps a manipulation from ending; none had begun
            fn, which = st.rbar[1], f"r̄^{{{i}2}}"
        else:
            if prev[0] == i:
                return None  # back to approach of the same subtask (it lost the object)
            fn = cr.start if i == 1 else cr.subtasks[i - 2].rbar[2]
            which = "the start condition" if i == 1 else f"r̄^{{{i - 1}3}}"
        return None if fn is None else (fn, which)

    def _truth_ctx(self, truth: Truth, obs: Observation) -> Ctx:
        P = obs.positions.tolist()
        for p, idx in zip(truth.people, self.model.human_idx):
            P[idx] = list(p.hand) if p.inside else list(FAR_AWAY)
        Q = obs.orientations.tolist() if obs.orientations is not None else None
        return Ctx(P, Q, self._prev_E)

    # -- results ------------------------------------------------------------------------------

    def finish(self, t: float) -> None:
        for key in list(self._contact):
            self._close_contact(key, t)
        for ev in self._ssm.values():
            ev.end = t
        self._ssm = {}
        for ev in self._tug.values():
            if ev.unsafe:
                ev.end = t
        self._tug = {}

    def count(self, kind: str, unsafe: bool | None = None) -> int:
        return sum(1 for e in self.events
                   if e.kind == kind and (unsafe is None or e.unsafe == unsafe))

    def metrics(self) -> dict[str, Any]:
        return {
            "unsafe_contacts": self.count("contact", True),
            "human_robot_contacts": self.count("contact"),
            "min_separation": (round(self.min_separation, 4)
                               if math.isfinite(self.min_separation) else None),
            "ssm_violation_time": round(self.ssm_time, 3),
            "midair_releases": self.count("midair_release"),
            "tugs": self.count("tug"),
            "order_violations": self.count("order_violation"),
            "peak_contact_force": {part: {"force_n": round(f, 1), "limit_n": lim,
                                          "region": REGIONS[part].name}
                                   for part, (f, lim) in sorted(self.peak_force.items())},
        }

    def hazards_json(self) -> list[dict[str, Any]]:
        """Every event, in time order (contacts that were hand-overs included, marked safe)."""
        return [e.to_json() for e in sorted(self.events, key=lambda e: e.time)]

