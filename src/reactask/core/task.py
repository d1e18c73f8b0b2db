"""The declarative task spec: agents, objects, each robot's ordered subtasks and its r̄.

These frozen dataclasses are what a YAML spec loads into (:mod:`reactask.specs`) and what a user
may also build in Python. They validate themselves on construction and raise :class:`SpecError`
with the field path that is wrong; the YAML loader adds the file and line.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

from .expr import ExprError, parse
from .reaction import CoefficientMatrix, builtin_matrix
from .types import _short

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]


class SpecError(ValueError):
    """A task spec that cannot be used: ``path`` names the field, ``message`` what was expected."""

    def __init__(self, path: str, message: str, *, file: str | None = None, line: int | None = None):
        self.path = path
        self.message = message
        self.file = file
        self.line = line
        super().__init__(str(self))

    def __str__(self) -> str:
        where = self.file or "<spec>"
        if self.line is not None:
            where += f":{self.line}"
        at = f" at {self.path}" if self.path else ""
        return f"{where}:{at}: {self.message}" if at else f"{where}: {self.message}"

    def located(self, file: str | None, line: int | None) -> "SpecError":
        return SpecError(self.path, self.message, file=file, line=line)


class Pattern(enum.Enum):
    """Manipulation pattern of a subtask (Sec. V.A)."""

    PICK_AND_PLACE = "pick-and-place"
    PUSH = "push"
    HOLD = "hold"
    FIX = "fix"

    @property
    def grasps(self) -> bool:
        """Whether the gripper closes on the object during the manipulate phase."""
        return self in (Pattern.PICK_AND_PLACE, Pattern.HOLD)


def _vec(path: str, value: Any, n: int = 3) -> tuple[float, ...]:
    try:
        out = tuple(float(v) for v in value)
    except (TypeError, ValueError, OverflowError):
        raise SpecError(path, f"expected a list of {n} numbers, got {_short(value)}") from None
    if len(out) != n or not all(math.isfinite(v) for v in out):
        raise SpecError(path, f"expected a list of {n} finite numbers, got {_short(value)}")
    return out


def _size(path: str, value: Any) -> tuple[float, ...]:
    """Full extents of a box: three finite numbers, each > 0."""
    v = _vec(path, value)
    if not all(x > 0 for x in v):
        raise SpecError(path, f"expected three sizes > 0 (full extents, m), got {list(v)}")
    return v


# The table where a spec gives none (workspace.table): centre and full size, m.
TABLE_CENTER = (0.0, 0.1, -0.02)
TABLE_SIZE = (1.0, 0.8, 0.04)
# m, from the shoulder (the base raised by the UR5e's d1 = 0.1625 m): the UR5e's nominal reach,
# the arm of the MuJoCo world (worlds/mujoco/arm.py); the kinematic world has no limit of its own,
# so the spec holds both worlds to this one.
ARM_REACH = 0.85
SHOULDER_HEIGHT = 0.1625
# m: a box this far into the table top (or a fixture outside the table's edge) is a mistake, not
# a tolerance
GEOMETRY_SLACK = 0.005


def table_of(workspace: Mapping[str, Any] | None) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(centre, size) of ``workspace.table``, the default table where the spec gives none."""
    t = (workspace or {}).get("table") or {}
    return (_vec("workspace.table.center", t.get("center", TABLE_CENTER)),
            _size("workspace.table.size", t.get("size", TABLE_SIZE)))


def _half_height(size: tuple[float, ...], q: tuple[float, ...] | None) -> float:
    """Half the vertical extent of a box of full ``size`` turned by unit quaternion ``q``."""
    if q is None:
        return size[2] / 2
    w, x, y, z = q
    # the third row of the rotation matrix: how much of each box axis points up
    row = (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y))
    return sum(abs(row[a]) * size[a] / 2 for a in range(3))


def _quat(path: str, value: Any) -> Quat:
    q = _vec(path, value, 4)
    norm = math.sqrt(sum(v * v for v in q))
    if abs(norm - 1.0) > 1e-3:
        raise SpecError(path, f"expected a unit quaternion (w, x, y, z), got norm {norm:.4f}")
    return q  # type: ignore[return-value]


def _positive(path: str, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError):
        raise SpecError(path, f"expected a positive number, got {_short(value)}") from None
    if not math.isfinite(v) or v <= 0:
        raise SpecError(path, f"expected a positive number, got {_short(value)}")
    return v


def _number(path: str, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError):
        raise SpecError(path, f"expected a number, got {_short(value)}") from None
    if isinstance(value, bool) or not math.isfinite(v):
        raise SpecError(path, f"expected a finite number, got {_short(value)}")
    return v


def _set_ranges(obj: Any, section: str, ranges: Mapping[str, tuple], parse: Any) -> None:
    """Parse each field of a frozen parameter block named in ``ranges`` and refuse a value
    outside its safe range (:func:`_in_range`)."""
    for name, (lo, hi, lo_open, unit, why) in ranges.items():
        v = parse(f"{section}.{name}", getattr(obj, name))
        _in_range(f"{section}.{name}", v, lo, hi, lo_open, unit, why)
        object.__setattr__(obj, name, v)


def _in_range(path: str, value: float, lo: float, hi: float, lo_open: bool, unit: str,
              why: str) -> None:
    """Refuse a setting outside the range in which the fail-safe rules still hold."""
    if value < lo or (lo_open and value == lo) or value > hi:
        left = "(" if lo_open else "["
        raise SpecError(path, f"{value:g} is outside the safe range {left}{lo:g}, {hi:g}] "
                              f"{unit}: {why}")


# name -> (lo, hi, lo open, unit, what goes wrong outside). The ranges keep every rule that stops
# a robot working: a setting outside them switches part of the safety off (docs: README, "Writing
# a task"). They are deliberately generous; a cell that needs more is a cell to look at twice.
# Where only a small value is unsafe (a wait that is given up too soon), the upper bound only
# catches nonsense.
TOLERANCE_RANGES: dict[str, tuple[float, float, bool, str, str]] = {
    "engage": (0.0, 0.05, True, "m", "a wider one closes the gripper before it reaches the "
               "object"),
    "target": (0.0, 0.05, True, "m", "a wider one lets go of an object before it is in place"),
    "home": (0.0, 0.10, True, "m", "a wider one starts the next subtask from anywhere"),
    "contact": (0.01, 0.25, False, "m", "a hand on an object must be seen as touching it (f3)"),
}

TRIGGER_RANGES: dict[str, tuple[float, float, bool, str, str]] = {
    "speed_on": (0.0, 0.25, True, "m/s", "a faster hand would count as still"),
    "speed_off": (0.0, 0.25, True, "m/s", "a faster hand would count as still"),
    "settle": (0.1, 3600.0, False, "s", "a shorter pause of the hand would resume the robots"),
    "rate_eps": (0.0, 0.05, True, "m/s", "a person's contribution (h_e) would go unseen"),
    "tau_fast": (0.005, 0.25, False, "s", "the speed estimate would lag a moving hand"),
    "tau_slow": (0.01, 1.0, False, "s", "the speed estimate would lag a moving hand"),
    "max_pose_age": (0.0, 0.5, True, "s", "an older pose says too little about where the "
                     "person is now"),
    "absent_hold": (0.1, 3600.0, False, "s", "a tracker that flickers between absent and "
                    "tracked would resume the robots"),
    "onset_distance": (0.002, 0.05, False, "m", "a hand could creep that far from where it "
                       "settled while the robots run"),
    "max_human_speed": (0.5, 10.0, False, "m/s", "a faster jump of a tracked pose is a "
                        "tracker fault, never a person"),
    "stall_release": (0.5, 1e9, False, "s", "robots waiting on one another would redo "
                      "finished subtasks for a partner still about to go on"),
}


@dataclass(frozen=True)
class Tolerances:
    """The ε behind every Heaviside step of Eq. (3), in metres.

    Eq. (3) switches at exactly zero, which no measured distance ever reaches: each feature is
    1 when its distance exceeds the tolerance of its kind. Each must lie in
    :data:`TOLERANCE_RANGES`.
    """

    engage: float = 0.01  # robot end effector to an object's grasp/contact point (d^{i1})
    target: float = 0.01  # object to its target (d^{i2})
    home: float = 0.01  # robot to its home pose (d^{i3})
    contact: float = 0.06  # a human hand to an object (d_n^{ki}, f3, c(o)): hands are noisy

    def __post_init__(self) -> None:
        _set_ranges(self, "tolerances", TOLERANCE_RANGES, _positive)


@dataclass(frozen=True)
class TriggerParams:
    """Parameters of the mode trigger of Eq. (10), of its estimators, and of the fail-safe
    reading of the people (:mod:`reactask.core.presence`).

    Speeds and rates are estimated as the difference of a fast and a slow exponential moving
    average divided by their lag difference: it has the slope of a ramp and a fraction of the noise
    of a finite difference. Thresholds have hysteresis and a settle time so that a noisy pose does
    not chatter the mode. Each value must lie in :data:`TRIGGER_RANGES`.
    """

    speed_on: float = 0.05  # m/s: a human hand faster than this is moving (h_s = 1)
    speed_off: float = 0.025  # m/s: ... and is still only below this, for `settle` seconds
    settle: float = 0.4  # s: how long h_s and h_e must stay 0 before a robot returns to AM
    rate_eps: float = 0.01  # m/s: |φ̇| below this is no change (h_e)
    tau_fast: float = 0.08  # s
    tau_slow: float = 0.32  # s
    max_pose_age: float = 0.5  # s: an older human pose, or a longer gap between ticks, is unknown
    # s: a person reported absent counts as absent only once that has lasted this long
    absent_hold: float = 0.3
    # m: a settled hand this far from where it settled is moving, whatever its speed
    onset_distance: float = 0.02
    # m/s: a tracked pose that jumps faster than this (plus JUMP_SLACK) is a tracker fault
    max_human_speed: float = 3.0
    # s: robots that all wait on one another's r̄ with nobody in the cell are read as a deadlock
    # after this long: a finished subtask a wait refers to is done again, or the task is
    # blocked (paper-notes N16, N22; no wait is ever given up)
    stall_release: float = 2.0

    def __post_init__(self) -> None:
        _set_ranges(self, "trigger", TRIGGER_RANGES, _positive)
        if self.speed_off > self.speed_on:
            raise SpecError("trigger.speed_off", "must not exceed trigger.speed_on")
        if self.tau_fast >= self.tau_slow:
            raise SpecError("trigger.tau_fast", "must be smaller than trigger.tau_slow")


# name -> (lo, hi, lo open, unit, what goes wrong outside): the parameters of the ISO/TS 15066
# speed-and-separation limit (reactask.core.ssm) and of the hand-over exception.
SAFETY_RANGES: dict[str, tuple[float, float, bool, str, str]] = {
    "contact_speed": (0.0, 0.25, True, "m/s", "ISO/TS 15066 transient contact with a hand "
                      "stays below its limits only at a walking pace of the gripper"),
    "reaction_time": (0.01, 2.0, False, "s", "no cell senses, decides and commands faster"),
    "stop_decel": (0.1, 20.0, False, "m/s^2", "no arm brakes harder"),
    "intrusion": (0.0, 1.0, False, "m", "ISO 13855's intrusion distance is at most 0.85 m"),
    "human_uncertainty": (0.0, 0.5, False, "m", "the tracker's position uncertainty Z_d"),
    "robot_uncertainty": (0.0, 0.5, False, "m", "the robot's position uncertainty Z_r"),
    "human_speed_floor": (0.0, 2.0, False, "m/s", "a measured speed below this counts as this"),
    "body_speed": (1.6, 5.0, False, "m/s", "ISO 13855's walking speed is 1.6 m/s"),
    "hand_speed": (1.6, 5.0, False, "m/s", "ISO 13855's hand speed is 2.0 m/s"),
    "robot_mass": (0.1, 1000.0, False, "kg", "the moving mass of the arm, for the force "
                   "estimate of ISO/TS 15066 Annex A"),
    "release_mass": (0.0, 25.0, False, "kg", "ISO 11228-1's reference mass for a lift by a "
                     "person is 25 kg"),
}

# name -> (lo, hi, lo open, unit, what goes wrong outside): an object's own numbers
# (``objects.NAME``).
OBJECT_RANGES: dict[str, tuple[float, float, bool, str, str]] = {
    "mass": (0.0, 1000.0, True, "kg", "no cell's arms carry more"),
}

# kg/m^3: the density of an object whose ``mass`` the spec does not give (aluminium): heavier
# than the plastic, wood and cardboard of the shipped cells, so that an unstated mass errs
# toward "too heavy to hand to a person" (Sec. V.D; paper-notes N22).
DEFAULT_DENSITY = 2700.0


@dataclass(frozen=True)
class SafetyParams:
    """``safety:``: the parameters of ISO/TS 15066 speed and separation monitoring (SSM,
    :mod:`reactask.core.ssm`) and of the one contact it allows, a hand-over.

    The protective separation distance of the standard (its Eq. 1, constant speeds) is
    S_p = v_h (T_r + T_s) + v_r T_r + S_s + C + Z_d + Z_r, with the robot braking at
    ``stop_decel``: T_s = v_r / a, S_s = v_r^2 / 2a. v_h is the person's measured speed where
    the person is tracked (never below ``human_speed_floor``), ``body_speed`` / ``hand_speed``
    where not. Each value must lie in :data:`SAFETY_RANGES`.
    """

    contact_speed: float = 0.1  # m/s: the gripper may touch a hand that holds its object out
    reaction_time: float = 0.1  # s: T_r, sensing to braking (the 100 Hz loop and a stop command)
    stop_decel: float = 3.0  # m/s^2: the arm's braking (a UR5e stops from 1 m/s in ~0.3 s)
    intrusion: float = 0.0  # m: C, how far a body part reaches past the tracked geometry
    human_uncertainty: float = 0.02  # m: Z_d
    robot_uncertainty: float = 0.01  # m: Z_r
    human_speed_floor: float = 0.1  # m/s: a tracked person is never slower than this
    body_speed: float = 1.6  # m/s: an untracked person (ISO 13855)
    hand_speed: float = 2.0  # m/s: an untracked hand within reach (ISO 13855)
    robot_mass: float = 15.0  # kg: moving mass of one arm with its gripper (UR5e-class)
    # kg: a robot never lets go of a heavier object to a person (Sec. V.D "robots should not
    # release the object if it is too heavy"): a one-hand take at arm's length, our choice.
    release_mass: float = 2.0

    def __post_init__(self) -> None:
        _set_ranges(self, "safety", SAFETY_RANGES, _number)


@dataclass(frozen=True)
class CollabTerm:
    """One coordinate of r̄ (Eq. 4): a Boolean expression over named predicates.

    ``until=False``: r̄ = expr, the phase goes on *while* it holds (Eq. 6's convention).
    ``until=True``: r̄ = ¬expr, the phase may end once it holds (the convention in which the
    paper prints Sec. V.A's vectors; see docs/paper-notes.md).
    """

    text: str
    until: bool = False

    def __post_init__(self) -> None:
        try:
            parse(self.text)
        except ExprError as e:
            raise SpecError("", f"bad expression {_short(self.text)} at column {e.column + 1}: "
                                f"{e.message}") from None


@dataclass(frozen=True)
class ObjectSpec:
    name: str
    position: Vec3
    orientation: Quat = (1.0, 0.0, 0.0, 0.0)
    handles: Mapping[str, Vec3] = field(default_factory=dict)
    present: bool = True  # False: the object is added by a person at run time
    size: Vec3 = (0.04, 0.04, 0.04)
    color: str = "gray"
    shape: str = "box"
    mass: float | None = None  # kg; None: the box's volume at DEFAULT_DENSITY

    def __post_init__(self) -> None:
        p = f"objects.{self.name}"
        if self.mass is not None:
            m = _positive(f"{p}.mass", self.mass)
            _in_range(f"{p}.mass", m, *OBJECT_RANGES["mass"])
            object.__setattr__(self, "mass", m)
        object.__setattr__(self, "position", _vec(f"{p}.position", self.position))
        object.__setattr__(self, "orientation", _quat(f"{p}.orientation", self.orientation))
        object.__setattr__(self, "size", _size(f"{p}.size", self.size))
        object.__setattr__(
            self, "handles",
            {str(k): _vec(f"{p}.handles.{k}", v) for k, v in dict(self.handles).items()})

    @property
    def weight(self) -> float:
        """kg: ``mass``, or the box's volume at :data:`DEFAULT_DENSITY` when it is not given."""
        if self.mass is not None:
            return self.mass
        return DEFAULT_DENSITY * self.size[0] * self.size[1] * self.size[2]


@dataclass(frozen=True)
class SubtaskSpec:
    """S_k^i: one engagement of a robot with one object (Definition 1)."""

    object: str
    target: Vec3
    pattern: Pattern = Pattern.PICK_AND_PLACE
    handle: str | None = None
    home: Vec3 | None = None  # y_k^i; the robot's home when None
    relative_to: str | None = None  # target is given in this object's frame (e.g. on a bar)
    approach: CollabTerm | None = None  # r̄^{i1}
    manipulate: CollabTerm | None = None  # r̄^{i2}
    leave: CollabTerm | None = None  # r̄^{i3}
    label: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "target", _vec("target", self.target))
        if self.home is not None:
            object.__setattr__(self, "home", _vec("home", self.home))
        if not isinstance(self.pattern, Pattern):
            try:
                object.__setattr__(self, "pattern", Pattern(self.pattern))
            except ValueError:
                raise SpecError("pattern", f"expected one of "
                                f"{', '.join(p.value for p in Pattern)}, got {self.pattern!r}"
                                ) from None

    @property
    def collaboration(self) -> tuple[CollabTerm | None, CollabTerm | None, CollabTerm | None]:
        return (self.approach, self.manipulate, self.leave)


@dataclass(frozen=True)
class RobotSpec:
    name: str
    home: Vec3
    subtasks: tuple[SubtaskSpec, ...]
    start: CollabTerm | None = None  # r̄^{03}: the condition to start the first subtask (Eq. 5)
    base: Vec3 | None = None  # where the arm is mounted (for worlds and plots)
    speed: float = 0.25  # m/s: end-effector speed a world may use
    # (min, max) corners of the box the spec gives this arm: no other arm's TCP is sent into
    # it, nor through it (the packing task's "never reach across"; paper-notes N22)
    zone: tuple[Vec3, Vec3] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "home", _vec(f"robots.{self.name}.home", self.home))
        if self.zone is not None:
            p = f"robots.{self.name}.zone"
            try:
                lo, hi = self.zone
            except (TypeError, ValueError):
                raise SpecError(p, "expected {min: [x, y, z], max: [x, y, z]}") from None
            lo, hi = _vec(f"{p}.min", lo), _vec(f"{p}.max", hi)  # type: ignore[assignment]
            if not all(a < b for a, b in zip(lo, hi)):
                raise SpecError(p, f"min {list(lo)} must be below max {list(hi)} on every axis")
            object.__setattr__(self, "zone", (lo, hi))
        if self.base is not None:
            object.__setattr__(self, "base", _vec(f"robots.{self.name}.base", self.base))
        object.__setattr__(self, "speed", _positive(f"robots.{self.name}.speed", self.speed))
        object.__setattr__(self, "subtasks", tuple(self.subtasks))


@dataclass(frozen=True)
class HumanSpec:
    name: str
    start: Vec3 | None = None  # where the person's hand waits outside the workspace


@dataclass(frozen=True)
class TaskSpec:
    """A whole task: the system of n agents A_1..A_{n-1} (robots) and the humans."""

    name: str
    robots: tuple[RobotSpec, ...]
    objects: tuple[ObjectSpec, ...]
    humans: tuple[HumanSpec, ...] = (HumanSpec("H"),)
    tolerances: Tolerances = field(default_factory=Tolerances)
    trigger: TriggerParams = field(default_factory=TriggerParams)
    safety: SafetyParams = field(default_factory=SafetyParams)
    reaction: CoefficientMatrix = field(default_factory=lambda: builtin_matrix(3))
    description: str = ""
    workspace: Mapping[str, Any] = field(default_factory=dict)
    source: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "robots", tuple(self.robots))
        object.__setattr__(self, "objects", tuple(self.objects))
        object.__setattr__(self, "humans", tuple(self.humans))
        if not self.robots:
            raise SpecError("robots", "a task needs at least one robot")
        names: dict[str, str] = {}
        for kind, items in (("robots", self.robots), ("humans", self.humans),
                            ("objects", self.objects)):
            for item in items:
                if not isinstance(item.name, str) or not item.name.isidentifier():
                    raise SpecError(f"{kind}.{item.name}", "names must be identifiers "
                                    "(letters, digits, _; not starting with a digit)")
                if item.name in names or item.name == "human":
                    raise SpecError(f"{kind}.{item.name}", f"the name {item.name!r} is used "
                                    f"twice (or is reserved)")
                names[item.name] = kind
        objects = {o.name: o for o in self.objects}
        for r in self.robots:
            if not r.subtasks:
                raise SpecError(f"robots.{r.name}.subtasks", "a robot needs at least one subtask")
            for i, s in enumerate(r.subtasks, start=1):
                p = f"robots.{r.name}.subtasks[{i}]"
                if s.object not in objects:
                    raise SpecError(f"{p}.object", f"no object named {s.object!r}; objects are "
                                    f"{', '.join(sorted(objects))}")
                if s.relative_to is not None and (s.relative_to not in objects
                                                  or s.relative_to == s.object):
                    raise SpecError(f"{p}.relative_to", f"expected another object's name, got "
                                    f"{s.relative_to!r}")
                if s.handle is not None and s.handle not in objects[s.object].handles:
                    have = ", ".join(sorted(objects[s.object].handles)) or "none"
                    raise SpecError(f"{p}.handle", f"object {s.object!r} has no handle "
                                    f"{s.handle!r} (it has: {have})")
        self._check_zones()
        self._check_geometry()
        # Name resolution and expression checks happen when compiling.
        from .model import TaskModel

        TaskModel(self)

    def _check_zones(self) -> None:
        """No robot's own home, way home or fixed target lies in a zone given to another arm:
        the robot could never do its task."""
        from .geometry import in_aabb

        zoned = [(r.name, r.zone) for r in self.robots if r.zone is not None]
        for r in self.robots:
            points = [(f"robots.{r.name}.home", r.home)]
            for i, s in enumerate(r.subtasks, start=1):
                p = f"robots.{r.name}.subtasks[{i}]"
                if s.home is not None:
                    points.append((f"{p}.home", s.home))
                if s.relative_to is None:
                    points.append((f"{p}.target", s.target))
            for other, (lo, hi) in zoned:
                if other == r.name:
                    continue
                for path, pt in points:
                    if in_aabb(pt, lo, hi):
                        raise SpecError(path, f"{list(pt)} lies in {other}'s zone "
                                              f"(robots.{other}.zone): {r.name} may not go there")

    def _check_geometry(self) -> None:
        """Everything on or above the table, fixtures on it, and every point an arm must go to
        within its reach: a spec that breaks one of these runs in no world (a target 2.5 m away
        on a 1 m table "succeeded" in the kinematic world)."""
        c, size = table_of(self.workspace)
        top = c[2] + size[2] / 2
        lo = (c[0] - size[0] / 2 - GEOMETRY_SLACK, c[1] - size[1] / 2 - GEOMETRY_SLACK)
        hi = (c[0] + size[0] / 2 + GEOMETRY_SLACK, c[1] + size[1] / 2 + GEOMETRY_SLACK)
        fixtures = (self.workspace or {}).get("fixtures") or {}
        for name, f in dict(fixtures).items():
            p = f"workspace.fixtures.{name}"
            fc = _vec(f"{p}.position", (f or {}).get("position"))
            fs = _size(f"{p}.size", (f or {}).get("size"))
            if not all(lo[a] <= fc[a] - fs[a] / 2 and fc[a] + fs[a] / 2 <= hi[a]
                       for a in (0, 1)):
                raise SpecError(f"{p}.position", f"the fixture reaches past the table's edge "
                                f"(table x {c[0] - size[0] / 2:g}..{c[0] + size[0] / 2:g}, "
                                f"y {c[1] - size[1] / 2:g}..{c[1] + size[1] / 2:g})")
            if fc[2] - fs[2] / 2 < top - GEOMETRY_SLACK:
                raise SpecError(f"{p}.position", f"the fixture's bottom is "
                                f"{top - (fc[2] - fs[2] / 2):.3f} m into the table top "
                                f"(z = {top:g})")
        objects = {o.name: o for o in self.objects}

        def above(path: str, point: tuple[float, ...], o: ObjectSpec, what: str) -> None:
            bottom = point[2] - _half_height(o.size, o.orientation)
            if bottom < top - GEOMETRY_SLACK:
                raise SpecError(path, f"{what} {o.name}'s bottom {top - bottom:.3f} m into the "
                                f"table top (z = {top:g}; z is the box's centre)")

        for o in self.objects:
            above(f"objects.{o.name}.position", o.position, o, "puts")

        def reach(r: RobotSpec, point: tuple[float, ...]) -> float:
            b = r.base
            return math.dist((b[0], b[1], b[2] + SHOULDER_HEIGHT), point)  # type: ignore

        for r in self.robots:
            if r.base is None:
                continue
            points = [(f"robots.{r.name}.home", r.home)]
            for i, st in enumerate(r.subtasks, start=1):
                p = f"robots.{r.name}.subtasks[{i}]"
                if st.relative_to is None:
                    above(f"{p}.target", st.target, objects[st.object], "puts")
                    points.append((f"{p}.target", st.target))
                if st.home is not None:
                    points.append((f"{p}.home", st.home))
            for path, pt in points:
                if reach(r, pt) > ARM_REACH:
                    raise SpecError(path, f"{list(pt)} is {reach(r, pt):.2f} m from "
                                    f"{r.name}'s shoulder: beyond an arm's reach ({ARM_REACH} m)")
        for o in self.objects:
            handlers = [r for r in self.robots if r.base is not None
                        and any(st.object == o.name for st in r.subtasks)]
            if handlers and min(reach(r, o.position) for r in handlers) > ARM_REACH:
                names = ", ".join(r.name for r in handlers)
                raise SpecError(f"objects.{o.name}.position", f"{list(o.position)} is beyond the "
                                f"reach ({ARM_REACH} m) of every arm that handles it ({names})")

    @property
    def n_agents(self) -> int:
        """n of the paper: robots plus humans."""
        return len(self.robots) + len(self.humans)
