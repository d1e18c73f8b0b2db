"""A scripted hand that plays a :class:`~reactask.specs.scenario.Scenario` in a world."""

from __future__ import annotations

import math
from typing import NamedTuple, Sequence

from ..core.geometry import box_distance
from ..core.task import HumanSpec, SpecError, TaskSpec
from ..core.types import Decision
from ..specs.scenario import Action, Scenario, Trigger, resolve_point
from .bodies import Body, TableTop, arm_body, closest_parts, person_body
from .motion import step_toward

DEFAULT_START = (0.0, 0.8, 0.25)
STOPPED = 0.01  # m/s: a robot slower than this looks stopped
GRIPPER_ON = 0.02  # m past an object's half size: a closed gripper this close is on it
# m: a hand holds an object at its side toward the person, the palm point (the hand capsule's
# end, reactask.worlds.bodies) this far out from the object's box: the palm and fingers are
# around it, not in it (paper-notes N22: with the palm point at the object's centre, a gripper
# that closes on a handed-over object could not miss the person's forearm)
GRIP_GAP = 0.04
# The person keeps out of the way of the robot arms they see (what they see: the arms where they
# are, not what the engine will do). m: the gap a reach keeps between the person's body and a
# robot arm; a step that would come closer is not taken: the hand backs off to BACK_OFF and waits
# there, still, until its way on is clear, straight or round / over the arm (VIA_*). After
# GIVE_UP s of waiting a reach for an object is given up (the person leaves), a carry drops the
# way point it waits for if a later one leads on, a way out goes up over the arms first; no move
# pushes past an arm (a person who then waits for ever is a stuck episode, measured as one).
# The exceptions are what the person
# means to touch: the gripper that holds the object they take over, and an open gripper that
# comes for the object they carry (HANDOVER_NEAR) — the hand may touch those, the rest of the
# person's arm still keeps clear (paper-notes N22).
CLEAR = 0.03
# m: within FINAL_REACH of where it goes, a hand comes as close as the object needs, and never
# closer to a robot than FINAL_CLEAR (twice the evaluation's contact gap)
FINAL_CLEAR = 0.01
FINAL_REACH = 0.06
HANDOVER_NEAR = 0.15  # m: an open gripper this close to the object a person carries comes for it
BACK_OFF = 0.10
GIVE_UP = 8.0
WAY_STEP = 0.02  # m: how finely the way on is checked
LOOK_EVERY = 10  # ticks: how often a waiting person looks for a way on
# a way around: a way point beside the straight way (m to either side), or over it
VIA_OFFSETS = (0.0, 0.15, -0.15, 0.3, -0.3)
VIA_RISE = 0.15
VIA_TOP = 0.5  # m above the table: as high as a reach goes
# s: the shortest a deliberate reach takes, however short (Fitts' law's intercept: a person does
# not move a few millimetres in one control tick; seen: a 4 mm "lift" of a block a gripper held
# done in 20 ms jerked the arm along, a tug)
MIN_MOVE_TIME = 0.2
HANDBACK_REACTION = 0.4  # s: a person's reaction to a gripper closed on what they carry
# A person puts an object where a subtask puts it (a move to ``R.i.target`` before a release)
# from above: over the point first (PLACE_ABOVE higher), then
# straight down to where they aimed as the descent began (an arch goes over a bar, not into its
# side; seen in MuJoCo: a block carried sideways into the bar it goes on shoved bar and block
# 12 cm, and a target that moved with the shoved bar kept the hand pushing). m; a hand within
# PLACE_XY of the point, sideways, is over it already; one within FINAL_REACH of it, or whose
# way over it stays blocked for GIVE_UP s, puts it down the straight way.
PLACE_ABOVE = 0.05
PLACE_XY = 0.01


class RobotSeen(NamedTuple):
    """What a person can see of one robot: where its gripper is, whether it is closed, how fast
    it moves and what it holds. The worlds pass one per robot to :meth:`ScriptedHuman.step`."""

    name: str
    tcp: tuple[float, float, float]
    closed: bool
    speed: float
    holding: str | None
    # its fingers are closed around what it holds (a grasp), not a closed finger that presses
    # or pushes (which looks closed too)
    grasping: bool = False
    # the arm's shape as the world has it (MuJoCo: its collision capsules); None: the person
    # pictures a UR5e-class arm from its base to the gripper (bodies.arm_body)
    body: Body | None = None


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
        self._table = TableTop.of(spec.workspace)
        self._bases = {r.name: r.base for r in spec.robots}
        self._seen: Sequence[RobotSeen] | None = None  # this tick's view of the robots
        self._last_tcp: dict[str, tuple[float, float, float]] = {}  # ... and the last tick's
        self._toward: dict[str, bool] = {}  # each gripper is not going away from the load
        self._taken_since: float | None = None  # a gripper closed on what it carries, since
        self._grip_dir: tuple[float, float] | None = None  # the side this reach takes an object
        self._blocked = 0.0  # s this move has waited for a robot in its way
        self._waiting = False  # backing off / waiting for a robot to get out of the way
        self._via: list[float] | None = None  # a way point around a robot in the way
        self._looked = 0  # ticks since a waiting person last looked for a way on
        self._detour = False  # the move left its straight line: go on at constant speed

    def grip_offset(self, name: str, o: Sequence[float],
                    toward: tuple[float, float] | None = None) -> list[float]:
        """Where object ``name`` at ``o`` is relative to the palm point of a hand that holds it:
        beyond the palm, away from the person (horizontally, from where they stand), or with
        the palm on the side ``toward`` (a horizontal unit vector from the object)."""
        size = next(x.size for x in self.spec.objects if x.name == name)
        if toward is None:
            ux, uy = self.start[0] - o[0], self.start[1] - o[1]
            n = math.hypot(ux, uy)
            ux, uy = (ux / n, uy / n) if n > 1e-9 else (0.0, 1.0)
        else:
            ux, uy = toward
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
                if not any(r.closed and self._at(r, arg, o) for r in seen):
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
        self._seen = seen
        self._watch(objects, seen)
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
        self._grip_dir = None
        self._blocked = 0.0
        self._waiting = False
        self._via = None
        self._detour = False
        self._place: str | None = None  # a put-down's leg: "over", then "down"
        self._place_goal: list[float] | None = None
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
            to_object = self.held is None and isinstance(act.arg, str) and act.arg in objects
            if to_object:
                # To an object, to take it: the palm goes beside it (GRIP_GAP), on a side clear
                # of the robots the person sees, chosen as the reach begins.
                if self._grip_dir is None:
                    self._grip_dir = self._clear_side(act.arg, goal, objects)
                off = self.grip_offset(act.arg, goal, self._grip_dir)
                goal = [goal[i] - off[i] for i in range(3)]
            if self.held is not None:
                # Moving a held object to a point means putting the object there.
                off = self.held[1]
                if isinstance(act.arg, list) or str(act.arg).endswith(".target"):
                    goal = [goal[i] - off[i] for i in range(3)]
                    acts = self._actions()
                    if (isinstance(act.arg, str) and self.a + 1 < len(acts)
                            and acts[self.a + 1].kind == "release"):
                        # to where a subtask puts it, and let go there: set down from above (a
                        # point of the script's own is its author's way: A-(c) slides YR along
                        # the bar, which lifting would lift)
                        goal = self._put_down(goal, t)
            # the object the hand carries, or goes to take (an object or one of its handles,
            # and a grasp next: a take-over; a hand that only goes to touch or hold an object
            # keeps clear of the gripper on it)
            acts = self._actions()
            takes = (self.a + 1 < len(acts) and acts[self.a + 1].kind == "grasp"
                     and isinstance(act.arg, str)
                     and str(acts[self.a + 1].arg) == str(act.arg).split(".")[0])
            near = (self.held[0] if self.held is not None
                    else str(act.arg).split(".")[0] if takes else None)
            done = self._move(goal, speed, t, dt, near, objects)
            if done and self._place == "over":
                # over the point: now straight down, a new reach
                self._place, self._from, self.t_action = "down", list(self.pos), t + dt
                done = False
            if not (self.held is not None and self._waiting):
                self._taken_since = None
            elif self._taken_back(objects, t):
                # Waiting with what they carry while a gripper closes on it: the robot wants
                # it back, and the person lets it have it (the rest of the carry is moot).
                self.log.append((round(t, 6), self.k + 1, "handed back"))
                self.held = None
                after = [n for n in range(self.a + 1, len(acts)) if acts[n].kind == "release"]
                if after and after[0] + 1 < len(acts):
                    self._begin(after[0] + 1, t, objects)
                else:
                    self._finish_step(t)
                return False
            if self._blocked >= GIVE_UP and self._place == "over":
                # over the point is blocked: put it down the straight way, as a person who
                # cannot reach above does (the looks for a way on go on)
                self._place, self._blocked = "down", 0.0
                self._from, self.t_action = list(self.pos), t + dt
                return False
            if self._blocked >= GIVE_UP:
                if to_object:
                    self._give_up(t, objects)
                    return False
                if self.held is None:
                    return True  # a hand to hold a point holds where it waited
                # Carrying: the way point is dropped if a later one leads on to where the
                # object goes; the last one is waited for, never pushed through.
                later = self._later_move()
                if later is not None:
                    self.log.append((round(t, 6), self.k + 1, "way round"))
                    self._begin(later, t, objects)
                    return False
                self._blocked = 0.0
            return done
        if act.kind == "wait":
            return t - self.t_action >= float(act.arg) - 1e-9
        if act.kind == "exit":
            self.held = None
            goal = self.start
            if self._blocked >= GIVE_UP and self._via is None:
                # A way out that stays blocked: up, over the arms, first (the looks for a way
                # go on; a person does not push past a robot arm to leave).
                up = [self.pos[0], self.pos[1], self._table.top + VIA_TOP]
                if self._leg_clear(self.pos, up, self._robot_bodies(frozenset())):
                    self._via, self._waiting, self._detour = up, False, True
                self._blocked = 0.0
            arrived = self._move(goal, speed, t, dt, objects=objects)
            if arrived:
                self.inside = False
            return arrived
        return True

    def _put_down(self, goal: list[float], t: float) -> list[float]:
        """Where the hand goes this tick to put what it holds at ``goal`` (the hand's point):
        over it first, then down to where ``goal`` was as the descent began (PLACE_*)."""
        if self._place is None:
            # (beside the point already, within a final reach of it: straight there)
            far = (math.hypot(goal[0] - self.pos[0], goal[1] - self.pos[1]) > PLACE_XY
                   and math.dist(goal, self.pos) > FINAL_REACH)
            self._place = "over" if far else "down"
        if self._place == "over":
            return [goal[0], goal[1], goal[2] + PLACE_ABOVE]
        if self._place_goal is None:
            self._place_goal = list(goal)
        return self._place_goal

    def _move(self, goal: Sequence[float], speed: float, t: float, dt: float,
              near: str | None = None, objects=None) -> bool:
        """One tick of a move toward ``goal`` (which may itself move): at ``speed`` throughout,
        or along a minimum-jerk profile from where the move began, ``speed`` at its peak; out
        of the way of the robots the person sees, except one at object ``near`` (the one the
        hand goes to take, or carries): see :data:`CLEAR`."""
        robots = self._robot_bodies(self._skip(near, objects))
        if self._waiting:
            self._blocked += dt
            self._looked += 1
            if self._looked >= LOOK_EVERY:
                # look again: is the way on clear now, straight or around the robot?
                self._looked = 0
                straight = self._leg_clear(self.pos, goal, robots)
                via = None if straight else self._find_via(goal, robots)
                if straight or via is not None:
                    self._waiting, self._detour = False, True
                    self._via = via
            if self._waiting:
                c = self._clearance(self.pos, robots)
                # (an open gripper comes for what the person carries: they hold it out, still,
                # and back off only from a touch)
                handing = self.held is not None and any(may for _, may in robots)
                if c < (FINAL_CLEAR if handing else BACK_OFF):
                    self._back_off(speed * dt, robots, c)
                return False
        aim = self._via if self._via is not None else goal
        if self.motion != "minimum_jerk" or self._detour:
            nxt, arrived = step_toward(self.pos, aim, speed * dt)
        else:
            a = self._from
            d = math.dist(a, goal)
            duration = max(1.875 * d / speed, MIN_MOVE_TIME, 2 * dt)
            tau = (t + dt - self.t_action) / duration
            s = minimum_jerk(tau)
            nxt, arrived = [a[i] + s * (goal[i] - a[i]) for i in range(3)], tau >= 1.0
        if robots:
            c_next = self._clearance(nxt, robots)
            need = FINAL_CLEAR if math.dist(nxt, goal) <= FINAL_REACH else CLEAR
            if c_next < need and c_next < self._clearance(self.pos, robots) - 1e-6:
                self._waiting, self._via, self._looked = True, None, LOOK_EVERY
                self._blocked += dt
                return False
        self.pos = nxt
        if self._via is not None and arrived:
            self._via = None
            return False
        return arrived

    def _taken_back(self, objects, t: float) -> bool:
        """A gripper has been closed around the object the person carries (a finger that
        presses on it is not taking it, nor is a gripper that holds another object beside it)
        for HANDBACK_REACTION: the person sees it want the object back, or not let go of it, and
        lets it have it. At once, they would let go just as a gripper that was about to yield
        opened (seen in MuJoCo: the block fell 5 cm)."""
        name = self.held[0]  # type: ignore[index]
        o = objects.get(name)
        if o is None or not self._seen or not any(
                r.grasping and r.holding == name and self._at(r, name, o) for r in self._seen):
            self._taken_since = None
            return False
        if self._taken_since is None:
            self._taken_since = t
        return t - self._taken_since >= HANDBACK_REACTION - 1e-9

    def _at(self, r: RobotSeen, name: str, o: Sequence[float]) -> bool:
        """Robot ``r``'s gripper is on object ``name`` at ``o`` (within GRIPPER_ON of it)."""
        half = max(next(x.size for x in self.spec.objects if x.name == name)) / 2
        return math.dist(r.tcp, o) <= half + GRIPPER_ON

    def _later_move(self) -> int | None:
        """The next move of this step's actions after the current one, if one comes before the
        object is let go (a way point the person may drop)."""
        acts = self._actions()
        for n in range(self.a + 1, len(acts)):
            if acts[n].kind == "move":
                return n
            if acts[n].kind in ("release", "exit", "grasp"):
                return None
        return None

    def _give_up(self, t: float, objects) -> None:
        """A reach that waited :data:`GIVE_UP` s for a robot in its way: the person leaves (the
        step's ``exit``), taking nothing."""
        acts = self._actions()
        rest = [n for n in range(self.a + 1, len(acts)) if acts[n].kind == "exit"]
        self.log.append((round(t, 6), self.k + 1, "gave up"))
        if rest:
            self._begin(rest[0], t, objects)
        else:
            self._finish_step(t)

    # -- keeping out of the robots' way -------------------------------------------------------

    def _robot_bodies(self, skip: frozenset[str]) -> list[tuple[Body, bool]]:
        """The arms the person sees, each with whether the hand may touch it (the arm that
        holds the object the hand goes to take or carries: a take-over; the rest of the
        person's arm keeps clear of it all the same)."""
        if not self.inside:
            return []
        return [(r.body if r.body is not None else arm_body(self._bases.get(r.name), r.tcp),
                 r.name in skip) for r in (self._seen or ())]

    def _clearance(self, hand: Sequence[float], robots: list[tuple[Body, bool]]) -> float:
        """The gap (m) between this person's body with the palm at ``hand`` and the robots."""
        if not robots:
            return math.inf
        me = person_body(hand, self.start, self._table)
        arm = None
        best = math.inf
        for rb, hand_may in robots:
            if hand_may:
                if arm is None:
                    keep = [n for n, part in enumerate(me.parts) if part != "hand"]
                    arm = Body(tuple(me.parts[n] for n in keep), tuple(me.a[n] for n in keep),
                               tuple(me.b[n] for n in keep), tuple(me.r[n] for n in keep))
                best = min(best, closest_parts(arm, rb, 0.0)[0])
            else:
                best = min(best, closest_parts(me, rb, 0.0)[0])
        return best

    def _back_off(self, step: float, robots: list[tuple[Body, bool]], c: float) -> None:
        """One step back (toward where the person stands, up, to a side, or straight away from
        the nearest gripper), the one that opens the gap most; none if none does."""
        p = self.pos
        ways = [step_toward(p, self.start, step)[0], [p[0], p[1], p[2] + step]]
        r = min(self._seen or (), key=lambda r: math.dist(r.tcp, p), default=None)
        if r is not None:
            away, _ = step_toward(p, [2 * p[i] - r.tcp[i] for i in range(3)], step)
            ways.append(away)
        # ... and only if none of those opens the gap, to a side (a hand caught under an arm
        # slides out sideways)
        sideways = [[p[0] + dx, p[1] + dy, p[2]]
                    for dx, dy in ((step, 0.0), (-step, 0.0), (0.0, step), (0.0, -step))]
        for options in (ways, sideways):
            options = [q for q in options if q[2] >= p[2] - 1e-9]  # never down into the table
            best = max(options, key=lambda q: self._clearance(q, robots))
            if self._clearance(best, robots) > c:
                self.pos = best
                return

    def _leg_clear(self, a: Sequence[float], b: Sequence[float],
                   robots: list[tuple[Body, bool]]) -> bool:
        """The straight way from ``a`` to ``b`` keeps :data:`CLEAR` from every robot
        (:data:`FINAL_CLEAR` in its last :data:`FINAL_REACH`)."""
        n = max(1, int(math.dist(a, b) / WAY_STEP))
        for k in range(1, n + 1):
            q = [a[i] + k / n * (b[i] - a[i]) for i in range(3)]
            need = FINAL_CLEAR if math.dist(q, b) <= FINAL_REACH else CLEAR
            if self._clearance(q, robots) < need:
                return False
        return True

    def _find_via(self, goal: Sequence[float], robots: list[tuple[Body, bool]]):
        """A way point around (beside or over) the robots in the way, both legs of the way
        through it clear; the shortest such way, or None."""
        p = self.pos
        dx, dy = goal[0] - p[0], goal[1] - p[1]
        n = math.hypot(dx, dy)
        side = (-dy / n, dx / n) if n > 1e-9 else (1.0, 0.0)
        mid = [(p[i] + goal[i]) / 2 for i in range(3)]
        top = self._table.top + VIA_TOP
        vias = []
        for off in VIA_OFFSETS:
            for z in (mid[2], min(top, max(p[2], goal[2]) + VIA_RISE)):
                vias.append([mid[0] + off * side[0], mid[1] + off * side[1], z])
        vias.sort(key=lambda v: math.dist(p, v) + math.dist(v, goal))
        for v in vias:
            if self._clearance(v, robots) >= CLEAR and self._leg_clear(p, v, robots) \
                    and self._leg_clear(v, goal, robots):
                return v
        return None

    def _skip(self, near: str | None, objects) -> frozenset[str]:
        """The robots whose gripper the hand may touch: one that holds object ``near`` (a
        take-over: the hand goes to the gripper), and, while the person carries ``near``, one
        whose open gripper comes to it (a hand-over: the person lets it take the object)."""
        if near is None or not self._seen:
            return frozenset()
        carried = (self.held is not None and self.held[0] == near and objects is not None
                   and objects.get(near) is not None)
        o = objects[near] if carried else None
        return frozenset(r.name for r in self._seen
                         if r.holding == near or (o is not None and not r.closed
                                                  and math.dist(r.tcp, o) <= HANDOVER_NEAR
                                                  and self._toward.get(r.name, False)
                                                  and self._nearest(r, objects) == near))

    def _nearest(self, r: RobotSeen, objects) -> str | None:
        """The object nearest the robot's gripper (to its box): the one it is busy with."""
        best, name = math.inf, None
        for x in self.spec.objects:
            p = objects.get(x.name)
            if p is not None:
                d = box_distance(r.tcp, p, None, x.size)
                if d < best:
                    best, name = d, x.name
        return name

    def _watch(self, objects, seen: Sequence[RobotSeen] | None) -> None:
        """Which way each gripper last moved relative to the object the person carries."""
        if self.held is None or not seen or objects.get(self.held[0]) is None:
            self._toward = {}
        else:
            o = objects[self.held[0]]
            for r in seen:
                before = self._last_tcp.get(r.name)
                if before is not None:
                    # (standing keeps the last look: a robot stopped on its way to take the
                    # object, as the person moved, is still coming for it; one stopped on its
                    # way out is still leaving)
                    change = math.dist(r.tcp, o) - math.dist(before, o)
                    if abs(change) > 1e-5:
                        self._toward[r.name] = change < 0
                    else:
                        self._toward.setdefault(r.name, True)
        self._last_tcp = {r.name: r.tcp for r in seen or ()}

    def _clear_side(self, name: str, o: Sequence[float],
                    objects) -> tuple[float, float] | None:
        """The side of object ``name`` the palm takes it from: the one toward the person
        unless a robot arm is in the way there or the palm would be on another object, then the
        nearest side that is clear of both (of the arms alone, if none is)."""
        robots = self._robot_bodies(self._skip(name, {name: list(o)}))
        others = [(objects[x.name], x.size) for x in self.spec.objects
                  if x.name != name and objects.get(x.name) is not None]
        reach = self.spec.tolerances.contact
        ux, uy = self.start[0] - o[0], self.start[1] - o[1]
        n = math.hypot(ux, uy)
        ux, uy = (ux / n, uy / n) if n > 1e-9 else (0.0, 1.0)
        sides = [(ux, uy), (-uy, ux), (uy, -ux), (-ux, -uy)]
        palms = []
        for s in sides:
            off = self.grip_offset(name, o, s)
            palms.append((s, [o[0] - off[0], o[1] - off[1], o[2] - off[2]]))
        free = [(s, p) for s, p in palms if self._clearance(p, robots) >= FINAL_CLEAR]
        for s, p in free:
            # (a palm within tolerances.contact of a neighbour is at the neighbour for the
            # robots too: nobody takes a block by putting their hand on the next one)
            if all(box_distance(p, c, None, size) > reach for c, size in others):
                return None if s == sides[0] else s
        return (free[0][0] if free[0][0] != sides[0] else None) if free else None
