"""One description of each spec format, from which the loaders' key sets, a JSON Schema and the
reference (docs/spec.md) all come.

The two formats are a task (``tasks/*.yaml``, :mod:`reactask.specs.loader`) and a scenario
(``scenarios/*.yaml``, :mod:`reactask.specs.scenario`). Each is a small tree of types:
:class:`Obj` (a mapping with known fields), :class:`MapOf` (a mapping by name, such as
``robots: {A1: {...}}``), :class:`ListOf`, :class:`Either` and scalars. Numeric ranges are the
core's ``*_RANGES`` and defaults its dataclasses' (:mod:`reactask.core.task`), never retyped.

A place in a format is addressed by its field path, with ``*`` for any name of a mapping by name
and ``[]`` for any item of a list: ``keys("task", "robots.*.subtasks[]")`` is what a subtask may
hold, ``keys("scenario", "")`` the top level of a scenario.

* :func:`json_schema` -- the JSON Schema (draft 2020-12) of a format;
* :func:`keys`, :func:`node` -- the fields of the mapping at an address (what the loaders allow);
* :func:`markdown` -- the reference of both formats;
* :func:`write_all` / ``python -m reactask.specs.schema`` -- regenerate the committed files
  (``src/reactask/specs/schemas/*.schema.json``, the generated part of ``docs/spec.md``);
  ``--check`` only says whether they are up to date.
"""

from __future__ import annotations

import argparse
import dataclasses
import enum
import functools
import json
import re
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator, Literal, Mapping, Sequence

from ..core.task import (ARM_REACH, DEFAULT_DENSITY, OBJECT_RANGES, SAFETY_RANGES,
                         SHOULDER_HEIGHT, TABLE_CENTER, TABLE_SIZE, TOLERANCE_RANGES,
                         TRIGGER_RANGES, ObjectSpec, Pattern, RobotSpec, SafetyParams,
                         SubtaskSpec, Tolerances, TriggerParams)
from ..core.types import Mode, Phase
from .colors import COLORS  # a leaf module (no imports from reactask): the one colour list

__all__ = ["Anything", "Bool", "Either", "Field", "Kind", "ListOf", "MapOf", "Null", "Num", "Obj",
           "Rule", "Str", "Type", "Vec", "addresses", "json_schema", "keys", "main", "markdown",
           "node", "root", "write_all"]

Kind = Literal["task", "scenario"]

_NO = object()  # a field without a default


# --------------------------------------------------------------------------------------------
# the types
# --------------------------------------------------------------------------------------------


class Type:
    """What a value may be (one of the subclasses below)."""


@dataclass(frozen=True)
class Str(Type):
    """A string: non-empty unless ``min_length`` is 0; ``enum``: the values allowed (in any
    case with ``any_case``); ``pattern``: a JSON Schema (ECMA-262) regular expression it must
    match; ``shows``: what the reference calls it ("string", or the values, when empty)."""

    enum: tuple[str, ...] = ()
    pattern: str = ""
    min_length: int = 1
    shows: str = ""
    any_case: bool = False


@dataclass(frozen=True)
class Num(Type):
    """A number (an integer with ``integer``) in [lo, hi] (``lo_open``: (lo, hi]), in ``unit``;
    ``why``: what goes wrong outside the range; ``enum``: the values allowed; ``never``: values
    refused."""

    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    unit: str = ""
    why: str = ""
    integer: bool = False
    enum: tuple[int, ...] = ()
    never: tuple[int, ...] = ()


def ranged(r: tuple[float, float, bool, str, str]) -> Num:
    """A number in one of the core's ranges: ``(lo, hi, lo_open, unit, why)``."""
    lo, hi, lo_open, unit, why = r
    return Num(lo=lo, hi=hi, lo_open=lo_open, unit=unit, why=why)


@dataclass(frozen=True)
class Bool(Type):
    """true or false (only ``const``, when given)."""

    const: bool | None = None


@dataclass(frozen=True)
class Null(Type):
    """Nothing (YAML ``~``, or a key with no value)."""


@dataclass(frozen=True)
class Anything(Type):
    """Any value (ignored)."""


@dataclass(frozen=True)
class Vec(Type):
    """A list of ``n`` numbers, each > 0 with ``positive``; ``name``: its JSON Schema
    definition."""

    n: int = 3
    shows: str = "[x, y, z]"
    unit: str = "m"
    positive: bool = False
    name: str = "vec3"
    note: str = ""


@dataclass(frozen=True)
class Rule:
    """A rule between an object's fields: what the reference says, and the JSON Schema
    keywords that say it."""

    doc: str
    json: Mapping[str, Any]


@dataclass(frozen=True)
class Field:
    """One key of an :class:`Obj`. ``default``: the value when the key is not given (from the
    core's dataclasses where it has one); ``default_doc``: the default in words, where it is not a
    plain value; ``nullable``: the key may be given with no value, which means the same as
    leaving it out."""

    name: str
    type: Type
    doc: str
    required: bool = False
    default: Any = _NO
    default_doc: str = ""
    nullable: bool = False


@dataclass(frozen=True, eq=False)
class Obj(Type):
    """A mapping with known fields. ``open``: other keys are allowed (the loader does not read
    them); ``one_of``: exactly one of these keys must be given; ``rules``: what else holds
    between the fields; ``notes``: what the loader checks that no JSON Schema can (names that
    must exist in the task, geometry)."""

    name: str
    title: str
    fields: tuple[Field, ...]
    open: bool = False
    one_of: tuple[str, ...] = ()
    min_properties: int = 0
    rules: tuple[Rule, ...] = ()
    notes: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        names = [f.name for f in self.fields]
        if len(set(names)) != len(names) or not set(self.one_of) <= set(names):
            raise ValueError(f"{self.name}: fields {names}, one of {self.one_of}")

    @property
    def names(self) -> tuple[str, ...]:
        """The field names, in the order the reference lists them."""
        return tuple(f.name for f in self.fields)

    @property
    def keys(self) -> frozenset[str]:
        return frozenset(self.names)

    @property
    def required(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.fields if f.required)

    def field(self, name: str) -> Field:
        for f in self.fields:
            if f.name == name:
                return f
        raise KeyError(f"{self.name} has no field {name!r}")


@dataclass(frozen=True)
class MapOf(Type):
    """A mapping whose keys are names the user picks (``objects: {O1: ..., O2: ...}``)."""

    value: Type
    min_size: int = 1


@dataclass(frozen=True)
class ListOf(Type):
    item: Type
    min_items: int = 0
    max_items: int | None = None


@dataclass(frozen=True)
class Either(Type):
    """One of several types (a term is an expression string or a mapping)."""

    options: tuple[Type, ...]


# --------------------------------------------------------------------------------------------
# values from the core
# --------------------------------------------------------------------------------------------


def _plain(v: Any) -> Any:
    """A default as JSON data (tuples as lists, enums as their values)."""
    if isinstance(v, enum.Enum):
        return v.value
    if isinstance(v, (tuple, list)):
        return [_plain(x) for x in v]
    if isinstance(v, Mapping):
        return {str(k): _plain(x) for k, x in v.items()}
    return v


def _default(cls: type, name: str) -> Any:
    """The default of a core dataclass's field, as JSON data."""
    f = cls.__dataclass_fields__[name]  # type: ignore[attr-defined]
    if f.default is not dataclasses.MISSING:
        return _plain(f.default)
    if f.default_factory is not dataclasses.MISSING:
        return _plain(f.default_factory())
    return _NO


def _params(cls: type, ranges: Mapping[str, tuple], docs: Mapping[str, str]) -> tuple[Field, ...]:
    """The fields of a parameter block: the dataclass's fields, each in its core range."""
    return tuple(Field(n, ranged(ranges[n]) if n in ranges else Num(), docs.get(n, ""),
                       default=_default(cls, n))
                 for n in cls.__dataclass_fields__)  # type: ignore[attr-defined]


def _any_case(word: str) -> str:
    return "".join(f"[{c.upper()}{c.lower()}]" if c.isalpha() else re.escape(c) for c in word)


COLOR = Str(enum=tuple(COLORS), any_case=True, shows="colour name (above)")
"""A colour name of :data:`reactask.specs.colors.COLORS`, in any case."""

PHASES = tuple(p.label for p in Phase) + ("wait", "idle")
"""A robot's phase as a scenario's ``when`` names it (Decision.phase_label)."""

VEC3 = Vec()
SIZE3 = Vec(shows="[dx, dy, dz]", positive=True, name="size3", note="each > 0")
QUAT = Vec(4, "[w, x, y, z]", unit="", name="quaternion", note="unit norm")


# --------------------------------------------------------------------------------------------
# the task format
# --------------------------------------------------------------------------------------------

_EXPR = Str(shows="expression")

TERM = Obj("term", "A collaboration term r̄: an expression (r̄ = expression, as `while`) or a "
           "mapping with one of these.", (
               Field("while", _EXPR, "r̄ = expression: the phase goes on while it holds "
                     "(Eq. 6)."),
               Field("until", _EXPR, "r̄ = not expression: the phase may end once it holds (how "
                     "the paper prints the vectors of Sec. V.A)."),
           ), one_of=("while", "until"), notes=(
               "an expression combines the predicates `far(AGENT, POINT)`, `near(AGENT, POINT)`, "
               "`off_target(ROBOT.i)`, `at_target(ROBOT.i)`, `away_from_home(ROBOT.i)`, "
               "`at_home(ROBOT.i)`, `touched(POINT)`, `untouched(POINT)`, `r(ROBOT, i, j)` and "
               "`c(ROBOT, i)` with `and`, `or`, `not` (or `∧ ∨ ¬`), parentheses, `true`, "
               "`false`; the loader parses it and resolves every name against the task.",))
_TERM = Either((_EXPR, TERM))

SUBTASK = Obj("subtask", "S^i_k: one engagement of the robot with one object (Definition 1).", (
    Field("object", Str(shows="object name"), "The object it engages: a name from `objects`.",
          required=True),
    Field("target", VEC3, "Where the object's centre goes (pick-and-place, push), or where it is "
          "held (hold, fix); an offset from `relative_to`'s centre when that is given.",
          required=True),
    Field("pattern", Str(enum=tuple(p.value for p in Pattern)),
          "How the robot manipulates it (Sec. V.A): `pick-and-place` and `hold` close the "
          "gripper on it, `push` and `fix` do not. A `push` presses at its `handle` toward the "
          "object's centre: it moves the object only forward along that line, so an object "
          "off the line is placed again first by the robot's earlier pick-and-place of it.",
          default=_default(SubtaskSpec, "pattern")),
    Field("handle", Str(shows="handle name"), "The point of the object the gripper goes to: a "
          "name from the object's `handles`.", default_doc="the object's centre"),
    Field("home", VEC3, "y^i_k: where the robot goes when it leaves this subtask.",
          default_doc="the robot's `home`", nullable=True),
    Field("relative_to", Str(shows="object name"), "Another object: `target` is given in its "
          "frame, so it stays met when that object moves (a block on a bar)."),
    Field("approach", _TERM, "r̄^{i1}: what the approach phase waits on.", nullable=True,
          default_doc="none (r̄ = 0)"),
    Field("manipulate", _TERM, "r̄^{i2}: what the manipulate phase waits on (a hold until "
          "someone else has fixed the object).", nullable=True, default_doc="none (r̄ = 0)"),
    Field("leave", _TERM, "r̄^{i3}: what the leave phase waits on.", nullable=True,
          default_doc="none (r̄ = 0)"),
    Field("label", Str(), "A short name for tables, timelines and plots.", default_doc="none"),
), notes=(
    "`object` and `relative_to` name objects of the task (`relative_to` another one than "
    "`object`); `handle` is one of the object's handles.",
    "without `relative_to`, on an arm with a `base`: the target puts the object on or above "
    f"the table top and lies within {ARM_REACH:g} m of the shoulder.",
))

ZONE = Obj("zone", "A box given to this arm: no other arm's TCP is sent into it or through it.", (
    Field("min", VEC3, "The box's lower corner.", required=True),
    Field("max", VEC3, "The box's upper corner.", required=True),
), notes=("`min` is below `max` on every axis; no other robot's home, subtask home or fixed "
          "target lies inside.",))

ROBOT = Obj("robot", "One arm: where it is, where it rests, and its subtasks in order.", (
    Field("home", VEC3, "Where the TCP starts, and rests between subtasks.", required=True),
    Field("base", VEC3, "Where the arm is mounted (worlds, plots, the reach check).",
          nullable=True, default_doc="none (no reach check)"),
    Field("speed", Num(lo=0.0, lo_open=True, unit="m/s"), "The end-effector speed a world may "
          "use.", default=_default(RobotSpec, "speed")),
    Field("start", _TERM, "r̄^{03}: the condition to start the first subtask (Eq. 5).",
          nullable=True, default_doc="starts at once"),
    Field("subtasks", ListOf(SUBTASK, min_items=1), "The robot's subtasks, in the order it does "
          "them.", required=True),
    Field("zone", ZONE, "A box that belongs to this arm (the packing task's \"never reach "
          "across\")."),
), notes=(
    f"with a `base`: `home`, every subtask's `home` and fixed target lie within {ARM_REACH:g} m "
    f"of the shoulder (base + {SHOULDER_HEIGHT:g} m up), and every object the robot handles "
    "starts within the reach of at least one arm that handles it.",
))

OBJECT = Obj("object", "A box the robots and people manipulate.", (
    Field("position", VEC3, "Where the box's centre starts (z is the centre: a 4 cm block on "
          "the default table is at z = 0.02).", required=True),
    Field("orientation", QUAT, "The box's starting orientation, a unit quaternion.",
          default=_default(ObjectSpec, "orientation")),
    Field("handles", MapOf(VEC3, min_size=0), "Named points on the object, as offsets from its "
          "centre (m): a subtask's `handle` and a scenario's `move: OBJ.HANDLE` name them.",
          default={}, nullable=True),
    Field("present", Bool(), "false: the object is not there at the start; a person adds it at "
          "run time (a scenario's `add`).", default=_default(ObjectSpec, "present")),
    Field("size", SIZE3, "The box's full extents.", default=_default(ObjectSpec, "size")),
    Field("color", COLOR, "Its colour in the worlds and plots.",
          default=_default(ObjectSpec, "color")),
    Field("shape", Str(), "What the box stands for in a world: `box`, `arch` (a tunnel along x, "
          "open below) or `cable`; any other is drawn as a box.",
          default=_default(ObjectSpec, "shape")),
    Field("mass", ranged(OBJECT_RANGES["mass"]), "Its mass: a robot never lets go of an object "
          "heavier than `safety.release_mass` to a person.", nullable=True,
          default_doc=f"the box's volume at {DEFAULT_DENSITY:g} kg/m³"),
), notes=("the box rests on or above the table top.",))

HUMAN = Obj("human", "One person.", (
    Field("start", VEC3, "Where the person's hand waits outside the workspace.",
          default_doc="the world's"),
))

TOLERANCES = Obj("tolerances", "The ε behind every Heaviside step of Eq. (3): a feature is 1 "
                 "when its distance exceeds the tolerance of its kind.", _params(
                     Tolerances, TOLERANCE_RANGES, {
                         "engage": "How near the gripper must come to an object's grasp or "
                                   "contact point to be there (d^{i1}).",
                         "target": "How near an object must come to its target to be placed "
                                   "(d^{i2}).",
                         "home": "How near a robot must come to its home to be home (d^{i3}).",
                         "contact": "How near a person's hand must come to an object to touch "
                                    "it (f3, c(o)); hands are noisy.",
                     }))

TRIGGER = Obj("trigger", "The mode trigger of Eq. (10), its estimators, and the fail-safe "
              "reading of the people (speeds are the difference of a fast and a slow moving "
              "average).", _params(TriggerParams, TRIGGER_RANGES, {
                  "speed_on": "A hand faster than this is moving (h_s = 1).",
                  "speed_off": "A moving hand is still again only below this, for `settle` "
                               "seconds.",
                  "settle": "How long h_s and h_e must stay 0 before a robot goes back to AM.",
                  "rate_eps": "A rate of change |φ̇| of what a person does below this is no "
                              "change (h_e).",
                  "tau_fast": "The time constant of the fast moving average.",
                  "tau_slow": "The time constant of the slow moving average.",
                  "max_pose_age": "An older human pose, or a longer gap between ticks, is "
                                  "unknown (and stops the robots).",
                  "absent_hold": "A person reported absent counts as absent only once that has "
                                 "lasted this long.",
                  "onset_distance": "A settled hand this far from where it settled is moving, "
                                    "whatever its speed.",
                  "max_human_speed": "A tracked pose that jumps faster than this is a tracker "
                                     "fault.",
                  "stall_release": "Robots that all wait on one another's r̄ with nobody in "
                                   "the cell are read as deadlocked after this long.",
              }), notes=("`speed_off` is at most `speed_on`; `tau_fast` is below `tau_slow`.",))

SAFETY = Obj("safety", "ISO/TS 15066 speed and separation monitoring and the one contact it "
             "allows, a hand-over: S_p = v_h (T_r + T_s) + v_r T_r + S_s + C + Z_d + Z_r.",
             _params(SafetyParams, SAFETY_RANGES, {
                 "contact_speed": "The gripper may touch a hand that holds its object out at "
                                  "this speed (a hand-over).",
                 "reaction_time": "T_r: from sensing to braking.",
                 "stop_decel": "The arm's braking (T_s = v/a, S_s = v²/2a).",
                 "intrusion": "C: how far a body part reaches past the tracked geometry.",
                 "human_uncertainty": "Z_d, added to the separation distance.",
                 "robot_uncertainty": "Z_r, added to the separation distance.",
                 "human_speed_floor": "The least speed v_h of a tracked person.",
                 "body_speed": "v_h of an untracked person (ISO 13855).",
                 "hand_speed": "v_h of an untracked hand within reach (ISO 13855).",
                 "robot_mass": "One arm with its gripper.",
                 "release_mass": "A robot never lets go of a heavier object to a person "
                                 "(Sec. V.D).",
             }))

TRUTH_ROW = Obj("truth_table_row", "One row of a truth table.", (
    Field("f", Either((Str(pattern=r"^\s*[01-]\s*(,\s*[01-]\s*){0,3}$", shows="'1,0,-,1'"),
                       Num(integer=True, enum=(0, 1)))),
          "The features f1..fn, each 0, 1 or - (either), comma-separated: 1 to 4 of them, as "
          "many in every row.", required=True),
    Field("phase", Num(integer=True, enum=(1, 2, 3)), "The phase to cut back to: 1 approach, "
          "2 manipulate, 3 leave.", required=True),
))

REACTION = Obj("reaction", "Ω_H, the human agent coefficient matrix: which phase a robot cuts "
               "back to for the features it sees.", (
                   Field("matrix", Num(integer=True, enum=(1, 2, 3)), "A built-in matrix: "
                         "Ω_H^1 (features f1, f2), Ω_H^2 (f1-f3) or Ω_H^3 (f1-f4, Table I)."),
                   Field("truth_table", ListOf(TRUTH_ROW, min_items=1), "Your own matrix, row "
                         "by row."),
                   Field("name", Str(min_length=0), "The name of your own matrix.",
                         default="custom"),
               ), one_of=("matrix", "truth_table"),
               notes=("a truth table covers every combination of features, and rows that "
                      "cover the same one give the same phase.",))

TABLE = Obj("table", "The table top.", (
    Field("center", VEC3, "The table's centre.", default=_plain(TABLE_CENTER)),
    Field("size", SIZE3, "The table's full extents.", default=_plain(TABLE_SIZE)),
    Field("color", COLOR, "Its colour.", default_doc="the world's"),
))

FIXTURE = Obj("fixture", "A static box on the table (a box to pack into, a frame).", (
    Field("position", VEC3, "The box's centre.", required=True),
    Field("size", SIZE3, "The box's full extents.", required=True),
    Field("color", COLOR, "Its colour.", default="gray"),
), notes=("a fixture lies inside the table's edges and on or above its top.",))

WORKSPACE = Obj("workspace", "The table and the fixtures on it.", (
    Field("table", TABLE, "The table.", nullable=True, default_doc="a 1.0 × 0.8 m table, top at "
          "z = 0"),
    Field("fixtures", MapOf(FIXTURE), "Static boxes, by name.", nullable=True,
          default_doc="none"),
))

TASK = Obj("task", "A task: the robots, the people, the objects, each robot's subtasks and "
           "collaboration vectors, and the parameters of the reaction.", (
               Field("name", Str(), "The task's name: what `reactask tasks` lists and a "
                     "scenario's `task:` names.", required=True),
               Field("description", Str(min_length=0), "What the task is, in a sentence or "
                     "two.", default=""),
               Field("robots", MapOf(ROBOT), "The robots, by name (A1, A2, ...).",
                     required=True),
               Field("humans", Either((ListOf(Str(shows="name")), MapOf(Either((HUMAN, Null()))))),
                     "The people: a list of names, or a mapping by name.", nullable=True,
                     default_doc="one person, `H`"),
               Field("objects", MapOf(OBJECT), "The objects, by name.", required=True),
               Field("tolerances", TOLERANCES, "The tolerances of the features.",
                     nullable=True, default_doc="each field's"),
               Field("trigger", TRIGGER, "The mode trigger.", nullable=True,
                     default_doc="each field's"),
               Field("safety", SAFETY, "Speed and separation monitoring.", nullable=True,
                     default_doc="each field's"),
               Field("reaction", REACTION, "Ω_H.", nullable=True, default_doc="`matrix: 3`"),
               Field("workspace", WORKSPACE, "The table and the fixtures.", nullable=True,
                     default_doc="the default table"),
           ), notes=(
               "the names of robots, humans and objects are identifiers (letters, digits, `_`; "
               "not starting with a digit), none used twice across the three, and none is "
               "`human`.",
           ))

# --------------------------------------------------------------------------------------------
# the scenario format
# --------------------------------------------------------------------------------------------

_SECONDS = Num(lo=0.0, unit="s")

SEES = Obj("sees", "What the person must see.", (
    Field("gripper_on", Str(shows="object name"), "A robot's gripper is closed on this object "
          "(the object in the person's hand)."),
    Field("carrying", Str(shows="object name"), "A robot's gripper holds this object."),
    Field("robot_near", Num(lo=0.0, lo_open=True, unit="m"), "A robot's TCP is within this "
          "distance of the hand."),
    Field("robot_away", Num(lo=0.0, lo_open=True, unit="m"), "Every robot's TCP is farther than "
          "this from the hand."),
    Field("robot_stopped", Bool(const=True), "Every robot's TCP is slower than 1 cm/s (write "
          "`true`)."),
), min_properties=1)

WHEN = Obj("when", "When a step starts: every condition given holds at once.", (
    Field("agent", Str(shows="robot name"), "The robot whose progress is waited on (a scripting "
          "convenience for the paper's cases)."),
    Field("subtask", Num(lo=0, integer=True), "The robot is on this subtask (0: not started)."),
    Field("phase", Str(enum=PHASES), "The robot is in this phase (`wait`: standing still; "
          "`idle`: no subtask)."),
    Field("mode", Str(enum=tuple(m.value for m in Mode)), "The robot is in this mode."),
    Field("time", _SECONDS, "The simulation time is at least this."),
    Field("after", _SECONDS, "At least this long after the previous step finished."),
    Field("sees", SEES, "What the person sees.", nullable=True),
    Field("reaction", _SECONDS, "How long after the conditions first hold the step starts (a "
          "person's reaction time).", default=0.0),
), rules=(Rule("`subtask`, `phase` and `mode` need `agent`.",
               {"dependentRequired": {k: ["agent"] for k in ("subtask", "phase", "mode")}}),))

ACTION = Obj("action", "One action: the words `enter`, `release`, `exit`, or a mapping with one "
             "of these keys (and optionally `speed`).", (
                 Field("enter", Anything(), "Come into the workspace (the hand becomes "
                       "tracked)."),
                 Field("move", Either((Str(shows="point name"), VEC3)), "Move the hand to an "
                       "object (its centre), a handle (`OBJ.HANDLE`), a subtask's target "
                       "(`ROBOT.i.target`) or a point `[x, y, z]`."),
                 Field("grasp", Str(shows="object name"), "Close the hand on this object (it "
                       "follows the hand)."),
                 Field("release", Anything(), "Open the hand (the object stays where it is)."),
                 Field("add", Str(shows="object name"), "This object (declared with `present: "
                       "false`) appears in the hand."),
                 Field("wait", _SECONDS, "Stay still this long."),
                 Field("exit", Anything(), "Leave the workspace (back to the start, then "
                       "absent)."),
                 Field("speed", Num(lo=0.0, lo_open=True, unit="m/s"), "The hand's speed in "
                       "this action.", nullable=True, default_doc="the scenario's `speed`"),
             ), one_of=("enter", "move", "grasp", "release", "add", "wait", "exit"), notes=(
                 "`grasp` and `add` name objects of the task (`add` one with `present: "
                 "false`); `move`'s names resolve in it.",))
_ACTION = Either((Str(enum=("enter", "release", "exit")), ACTION))

STEP = Obj("step", "One step: wait for `when`, then do the actions in order.", (
    Field("when", Either((Str(pattern=r"^\s*[^\s.]+(\.[0-9]+)?\s+(" + "|".join(PHASES)
                              + r")\s*$", shows="'ROBOT[.i] PHASE'"), WHEN)),
          "When the step starts: a mapping, or a string such as `A1.3 manipulate` (robot, "
          "subtask, phase).", nullable=True, default_doc="as soon as the previous step ends"),
    Field("actions", ListOf(_ACTION), "What the person does, in order.", required=True),
    Field("patience", Num(lo=0.0, lo_open=True, unit="s"), "How long after the previous step "
          "ended the person waits for `when` before doing `otherwise` instead.", nullable=True,
          default_doc="for ever"),
    Field("otherwise", ListOf(_ACTION), "What the person does on giving up (a person nobody "
          "takes an object from puts it down and leaves).", nullable=True, default_doc="none"),
), rules=(Rule("`otherwise` needs `patience`.", {
    "if": {"required": ["otherwise"],
           "properties": {"otherwise": {"type": "array", "minItems": 1}}},
    "then": {"required": ["patience"], "properties": {"patience": {"type": "number"}}}}),))

PAPER_CUT = Obj("paper_cut", "What the paper prints for this cut-point (documentation).", (
    Field("features", ListOf(Num(integer=True, enum=(0, 1)), 4, 4), "The features f1..f4."),
    Field("cut_phase", Num(integer=True, enum=(1, 2, 3)), "The phase cut back to."),
), open=True)

CUT = Obj("cut", "An expected cut-point: a switch of `agent` back to AM that shows these "
          "values.", (
              Field("agent", Str(shows="robot name"), "The robot.", required=True),
              Field("subtask", Num(integer=True), "The subtask it was on."),
              Field("features", ListOf(Num(integer=True, enum=(0, 1)), 4, 4), "The features "
                    "f1..f4 it saw.", required=True),
              Field("cut_phase", Num(integer=True, enum=(1, 2, 3)), "The phase it cut back "
                    "to: 1 approach, 2 manipulate, 3 leave.", required=True),
              Field("next_subtask", Num(integer=True), "The subtask it goes on with."),
              Field("paper", PAPER_CUT, "What the paper prints where this run differs (not "
                    "checked)."),
          ), open=True, notes=("`agent` names a robot of the task.",))

EXPECT = Obj("expect", "What must happen in a run (`reactask run` and the scenario tests check "
             "it).", (
                 Field("cut", ListOf(CUT), "The cut-points the run shows, in this order (others "
                       "may come between).", nullable=True, default_doc="none"),
                 Field("success", Bool(), "Whether the run must end with the task done.",
                       default=True),
             ))

ROW_REF = Obj("row", "A row of Tables II-IV: the `nth` switch back to AM of `agent` (on "
              "`subtask`, when given).", (
                  Field("agent", Str(shows="robot name"), "The robot.", required=True),
                  Field("subtask", Num(lo=1, integer=True), "Only its cut-points on this "
                        "subtask.", nullable=True, default_doc="any"),
                  Field("nth", Num(integer=True, never=(0,)), "Which of them: 1 the first, -1 "
                        "the last.", default=1),
              ), notes=("`agent` names a robot of the task, `subtask` one of its subtasks.",))

SCENARIO = Obj("scenario", "A scripted person: steps, each waiting for its trigger and then "
               "doing its actions; and what the run must show.", (
                   Field("name", Str(), "The scenario's name.", required=True),
                   Field("task", Str(shows="task name or file"), "The task it runs on: a shipped "
                         "task's name, or a spec file (a relative path is read from this "
                         "file's folder).", required=True),
                   Field("steps", ListOf(STEP), "What the person does, step by step.",
                         required=True, nullable=True),
                   Field("human", Str(shows="human name"), "Which of the task's people this "
                         "is.", nullable=True, default_doc="the task's first"),
                   Field("description", Str(min_length=0), "What happens, in a sentence or "
                         "two.", default=""),
                   Field("paper", Str(min_length=0), "Where the paper has this case.",
                         default=""),
                   Field("speed", Num(lo=0.0, lo_open=True, unit="m/s"), "The hand's speed "
                         "(the peak, with `minimum_jerk`).", default=0.4),
                   Field("motion", Str(enum=("constant", "minimum_jerk")), "`constant`: the "
                         "hand moves at `speed` from start to stop; `minimum_jerk`: a "
                         "bell-shaped speed, zero at both ends.", default="constant"),
                   Field("expect", EXPECT, "What the run must show.", nullable=True,
                         default_doc="success, no cut-points"),
                   Field("rows", MapOf(ROW_REF, min_size=0), "The rows of Tables II-IV "
                         "(`reactask tables`) this case gives, by row name.", nullable=True,
                         default_doc="none"),
               ), notes=("`human` is one of the task's people.",))

_ROOTS: dict[str, Obj] = {"task": TASK, "scenario": SCENARIO}


# --------------------------------------------------------------------------------------------
# addresses
# --------------------------------------------------------------------------------------------


def _join(addr: str, name: str) -> str:
    return f"{addr}.{name}" if addr else name


def _walk(t: Type, addr: str) -> Iterator[tuple[str, Obj]]:
    if isinstance(t, Obj):
        yield addr, t
        for f in t.fields:
            yield from _walk(f.type, _join(addr, f.name))
    elif isinstance(t, MapOf):
        yield from _walk(t.value, _join(addr, "*"))
    elif isinstance(t, ListOf):
        yield from _walk(t.item, addr + "[]")
    elif isinstance(t, Either):
        for o in t.options:
            yield from _walk(o, addr)


def root(kind: Kind) -> Obj:
    """The top level of a format."""
    try:
        return _ROOTS[kind]
    except KeyError:
        raise ValueError(f"no format {kind!r}; formats are {', '.join(_ROOTS)}") from None


@functools.cache
def _addresses(kind: Kind) -> dict[str, Obj]:
    return dict(_walk(root(kind), ""))


def addresses(kind: Kind) -> dict[str, Obj]:
    """Every mapping with known fields in a format, by address (``""`` is the top level,
    ``robots.*.subtasks[]`` a subtask), in the reference's order. A mapping used in several
    places (a collaboration term, an action) is there under each address."""
    return dict(_addresses(kind))


def node(kind: Kind, where: str) -> Obj:
    """The mapping at an address (:func:`addresses`)."""
    found = _addresses(kind)
    if where not in found:
        raise KeyError(f"no mapping at {where!r} in a {kind}; addresses are "
                       f"{', '.join(repr(a) for a in found)}")
    return found[where]


def keys(kind: Kind, where: str) -> frozenset[str]:
    """The keys the mapping at an address may hold, e.g. ``keys("task",
    "robots.*.subtasks[]")`` or ``keys("scenario", "steps[].when")``."""
    return node(kind, where).keys


# --------------------------------------------------------------------------------------------
# JSON Schema
# --------------------------------------------------------------------------------------------

_ID = "urn:reactask:schema:{}"


def _range_text(t: Num) -> str:
    if t.lo is not None and t.hi is not None:
        return f"{'(' if t.lo_open else '['}{t.lo:g}, {t.hi:g}]"
    if t.lo is not None:
        return f"{'>' if t.lo_open else '≥'} {t.lo:g}"
    if t.hi is not None:
        return f"≤ {t.hi:g}"
    return ""


def _describe(f: Field) -> str:
    """A field's description in the JSON Schema: its meaning and what its range is for."""
    text = f.doc
    t = f.type
    if isinstance(t, Num) and t.why:
        text += f" Safe range {_range_text(t)} {t.unit}: {t.why}."
    elif isinstance(t, (Num, Vec)) and t.unit:
        text += f" In {t.unit}."
    if f.default_doc:
        text += f" Default: {f.default_doc.replace('`', '')}."
    return text


def _js(t: Type, defs: dict[str, Any]) -> dict[str, Any]:
    if isinstance(t, Str):
        out: dict[str, Any] = {"type": "string"}
        if t.enum and t.any_case:  # the names for an editor to offer, and any case of them
            out["anyOf"] = [{"enum": list(t.enum)}, {
                "pattern": "^(?:" + "|".join(_any_case(v) for v in t.enum) + ")$"}]
        elif t.enum:
            out["enum"] = list(t.enum)
        elif t.min_length:
            out["minLength"] = t.min_length
        if t.pattern:
            out["pattern"] = t.pattern
        return out
    if isinstance(t, Num):
        out = {"type": "integer" if t.integer else "number"}
        if t.enum:
            out["enum"] = list(t.enum)
        if t.lo is not None:
            out["exclusiveMinimum" if t.lo_open else "minimum"] = t.lo
        if t.hi is not None:
            out["maximum"] = t.hi
        if t.never:
            out["not"] = {"enum": list(t.never)}
        return out
    if isinstance(t, Bool):
        return {"type": "boolean"} if t.const is None else {"const": t.const}
    if isinstance(t, Null):
        return {"type": "null"}
    if isinstance(t, Anything):
        return {}
    if isinstance(t, Vec):
        item: dict[str, Any] = {"type": "number"}
        if t.positive:
            item["exclusiveMinimum"] = 0
        defs.setdefault(t.name, {"type": "array", "description": f"{t.shows}"
                                 + (f" ({t.note})" if t.note else "")
                                 + (f", in {t.unit}" if t.unit else ""),
                                 "items": item, "minItems": t.n, "maxItems": t.n})
        return {"$ref": f"#/$defs/{t.name}"}
    if isinstance(t, Obj):
        if t.name not in defs:
            defs[t.name] = {}  # a place held, in the order first met
            defs[t.name] = _obj(t, defs)
        return {"$ref": f"#/$defs/{t.name}"}
    if isinstance(t, MapOf):
        out = {"type": "object", "additionalProperties": _js(t.value, defs)}
        if t.min_size:
            out["minProperties"] = t.min_size
        return out
    if isinstance(t, ListOf):
        out = {"type": "array", "items": _js(t.item, defs)}
        if t.min_items:
            out["minItems"] = t.min_items
        if t.max_items is not None:
            out["maxItems"] = t.max_items
        return out
    if isinstance(t, Either):
        return {"anyOf": [_js(o, defs) for o in t.options]}
    raise TypeError(f"not a schema type: {t!r}")


def _obj(t: Obj, defs: dict[str, Any]) -> dict[str, Any]:
    props: dict[str, Any] = {}
    for f in t.fields:
        s = _js(f.type, defs)
        if f.nullable:
            s = {"anyOf": (s["anyOf"] if list(s) == ["anyOf"] else [s]) + [{"type": "null"}]}
        s = {**s, "description": _describe(f)}
        if f.default is not _NO and f.default is not None:
            s["default"] = f.default
        props[f.name] = s
    out: dict[str, Any] = {"type": "object", "title": t.name, "description": t.title,
                           "properties": props}
    if t.required:
        out["required"] = list(t.required)
    if not t.open:
        out["additionalProperties"] = False
    if t.min_properties:
        out["minProperties"] = t.min_properties
    if t.one_of:
        out["oneOf"] = [{"required": [k]} for k in t.one_of]
    if t.rules:
        out["allOf"] = [json.loads(json.dumps(r.json)) for r in t.rules]
    return out


def json_schema(kind: Kind) -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of a format: unknown keys are refused wherever the loader
    refuses them. What no JSON Schema can say (names that must exist in the task, geometry,
    expressions) is left to the loader; the reference lists it."""
    top = root(kind)
    defs: dict[str, Any] = {}
    body = _obj(top, defs)
    body.pop("title")
    out: dict[str, Any] = {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": _ID.format(kind),
        "title": f"reactask {kind}" + (" spec" if kind == "task" else ""),
        **body,
    }
    out["$defs"] = defs
    return out


# --------------------------------------------------------------------------------------------
# the reference
# --------------------------------------------------------------------------------------------

TASK_EXAMPLE = """\
name: one-arm
description: One arm puts a brick on a block; a person may help.
humans:
  H: {start: [0.0, 0.75, 0.25]}
objects:
  O1: {position: [-0.2, 0.15, 0.02], size: [0.04, 0.04, 0.04], color: blue}
  O2: {position: [0.2, 0.15, 0.02], size: [0.08, 0.04, 0.04], color: yellow,
       handles: {top: [0.0, 0.0, 0.02]}}
robots:
  A1:
    base: [0.0, -0.30, 0.0]
    home: [0.0, -0.12, 0.30]
    subtasks:
      - {object: O1, target: [0.0, 0.02, 0.02], label: block}
      - object: O2
        handle: top
        target: [0.0, 0.02, 0.06]
        label: brick on the block
        approach: {until: "at_target(A1.1)"}
tolerances: {contact: 0.06}
reaction: {matrix: 3}
"""

SCENARIO_EXAMPLE = """\
name: place-o1
task: stacking
description: The person places O1 for A1 while A1 goes for it, then leaves.
motion: minimum_jerk
steps:
  - when: {agent: A1, subtask: 1, phase: approach}
    actions:
      - enter
      - move: O1
      - grasp: O1
      - {move: A1.1.target, speed: 0.3}
      - release
      - exit
expect:
  cut:
    - {agent: A1, subtask: 1, features: [0, 1, 1, 0], cut_phase: 3, next_subtask: 2}
"""

_FORMATS = {
    "task": ("Task specs", "task.schema.json", "src/reactask/specs/tasks/*.yaml",
             "reactask.specs.load_task", TASK_EXAMPLE),
    "scenario": ("Scenarios", "scenario.schema.json", "src/reactask/specs/scenarios/*.yaml",
                 "reactask.specs.load_scenario", SCENARIO_EXAMPLE),
}


def _ref(addr: str) -> str:
    return f"`{addr}`" if addr else "the top level"


def _show(t: Type, at: str, where: Mapping[int, str]) -> str:
    """How the reference names a type (``at``: its address, for a mapping's section)."""
    if isinstance(t, Str):
        if t.enum and not t.shows:
            return "`" + "`, `".join(t.enum) + "`"
        return t.shows or "string"
    if isinstance(t, Num):
        if t.enum:
            return ", ".join(map(str, t.enum[:-1])) + f" or {t.enum[-1]}"
        return "integer" if t.integer else "number"
    if isinstance(t, Bool):
        return "true/false" if t.const is None else f"`{str(t.const).lower()}`"
    if isinstance(t, Null):
        return "nothing"
    if isinstance(t, Anything):
        return "anything"
    if isinstance(t, Vec):
        return t.shows
    if isinstance(t, Obj):
        return f"mapping ({_ref(where.get(id(t), at))})"
    if isinstance(t, MapOf):
        return f"{{name: {_show(t.value, _join(at, '*'), where)}}}"
    if isinstance(t, ListOf):
        n = (f" ({t.min_items} items)" if t.min_items == t.max_items else
             f" (≥ {t.min_items} item{'s' if t.min_items > 1 else ''})" if t.min_items else "")
        return f"[{_show(t.item, at + '[]', where)}, ...]{n}"
    if isinstance(t, Either):
        return " or ".join(_show(o, at, where) for o in t.options)
    raise TypeError(t)


def _limits(t: Type) -> str:
    if isinstance(t, Num):
        r = _range_text(t)
        if t.never:
            r = ", ".join(f"≠ {v}" for v in t.never)
        return " ".join(x for x in (r, t.unit) if x)
    if isinstance(t, Vec):
        return ", ".join(x for x in (t.note, t.unit) if x)
    if isinstance(t, ListOf):
        return _limits(t.item)
    if isinstance(t, Either):
        return "; ".join(x for x in map(_limits, t.options) if x)
    return ""


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _given(f: Field) -> str:
    if f.required:
        text = "**required**"
    elif f.default is not _NO and f.default not in (None, "", {}):
        text = f"`{json.dumps(f.default, ensure_ascii=False)}`"
    else:
        text = f.default_doc or "none"
    if f.nullable:
        text += "; may be empty"
    return text


def _section(kind: Kind) -> list[str]:
    title, schema_file, files, loader, example = _FORMATS[kind]
    found = list(_walk(root(kind), ""))
    first: dict[int, str] = {}
    every: dict[int, list[str]] = {}
    for addr, o in found:
        first.setdefault(id(o), addr)
        every.setdefault(id(o), []).append(addr)
    out = [f"## {title}", "",
           f"Files such as `{files}`, read by `{loader}`; JSON Schema: "
           f"`src/reactask/specs/schemas/{schema_file}`. An example:", "",
           "```yaml", example.rstrip("\n"), "```", ""]
    if kind == "task":
        out += ["Colours (any case): " + ", ".join(f"`{c}`" for c in COLORS) + ".", ""]
    done: set[int] = set()
    for addr, o in found:
        if id(o) in done:
            continue
        done.add(id(o))
        head = "Top level" if not addr else f"`{addr}`"
        out += [f"### {head}: {o.name.replace('_', ' ')}", "", o.title, ""]
        if len(every[id(o)]) > 1:
            out += ["Also at " + ", ".join(f"`{a}`" for a in every[id(o)][1:]) + ".", ""]
        out += ["| field | type | required / default | range / unit | meaning |",
                "|---|---|---|---|---|"]
        for f in o.fields:
            meaning = f.doc
            if isinstance(f.type, Num) and f.type.why:
                meaning += f" Why this range: {f.type.why}."
            out.append("| " + " | ".join(_cell(c) for c in (
                f"`{f.name}`", _show(f.type, _join(addr, f.name), first), _given(f),
                _limits(f.type), meaning)) + " |")
        bullets = []
        if o.one_of:
            bullets.append("Exactly one of " + ", ".join(f"`{k}`" for k in o.one_of) + ".")
        if o.min_properties:
            bullets.append(f"At least {o.min_properties} field"
                           f"{'s' if o.min_properties > 1 else ''}.")
        bullets += [r.doc for r in o.rules]
        if o.open:
            bullets.append("Other keys are allowed (and ignored).")
        else:
            bullets.append("No other keys.")
        bullets += [f"Checked by the loader (not by the JSON Schema): {n}" for n in o.notes]
        out += [""] + [f"* {b}" for b in bullets] + [""]
    return out


def markdown() -> str:
    """The reference of both formats (the generated part of docs/spec.md)."""
    out = [
        "Each table lists the fields of one mapping, by its address: `*` stands for any name "
        "(`robots.*` is any robot), `[]` for any item of a list (`robots.*.subtasks[]` is any "
        "subtask). Lengths are in metres, times in seconds, unless the table says otherwise; a "
        "field that \"may be empty\" may be given with no value, which is the same as leaving "
        "it out.",
        "",
        "Editors that read JSON Schemas (e.g. VS Code's YAML extension) check a file and "
        "complete its keys when its first line names the schema: "
        "`# yaml-language-server: $schema=PATH/task.schema.json` (or `scenario.schema.json`), "
        "as the shipped files do. The schemas check what one file can say; the loader also "
        "checks names against the task, the expressions and the geometry (the \"checked by "
        "the loader\" notes), as `reactask check` does.",
        "",
        "This reference and the schemas are generated from `reactask.specs.schema`, which the "
        "loaders take their keys from; regenerate them with `python -m reactask.specs.schema`.",
        "",
    ]
    for kind in _ROOTS:
        out += _section(kind)  # type: ignore[arg-type]
    return "\n".join(out).rstrip("\n") + "\n"


# --------------------------------------------------------------------------------------------
# the committed files
# --------------------------------------------------------------------------------------------

SCHEMA_DIR = Path("src/reactask/specs/schemas")
DOC_FILE = Path("docs/spec.md")
BEGIN = "<!-- generated by reactask.specs.schema: do not edit -->"
END = "<!-- end of the text generated by reactask.specs.schema -->"

_INTRO = """\
# The spec formats

A cell is two kinds of YAML file: a **task spec** (the robots, the objects, each robot's
subtasks and collaboration vectors, the parameters of the reaction) and **scenarios** (a
scripted person, for tests and evaluation). Below is every field of both, with its type,
default, range and meaning. `reactask check FILE` loads a file the way every command does and
reports a mistake with its file, line and field path.

"""


def schema_text(kind: Kind) -> str:
    """The committed JSON Schema file's text."""
    return json.dumps(json_schema(kind), indent=2, ensure_ascii=False) + "\n"


def doc_text(current: str | None = None) -> str:
    """docs/spec.md with its generated part up to date (``current``: the file as it is, whose
    text outside the markers is kept)."""
    block = f"{BEGIN}\n\n{markdown()}\n{END}\n"
    if current and BEGIN in current and END in current:
        head, rest = current.split(BEGIN, 1)
        tail = rest.split(END, 1)[1]
        return head + block + tail.lstrip("\n")
    return _INTRO + block


def generated_block(text: str) -> str | None:
    """The generated part of docs/spec.md (between the markers), or None."""
    if BEGIN not in text or END not in text:
        return None
    return text.split(BEGIN, 1)[1].split(END, 1)[0].strip("\n") + "\n"


def _outputs(root_dir: Path) -> dict[Path, str]:
    doc = root_dir / DOC_FILE
    current = doc.read_text(encoding="utf-8") if doc.is_file() else None
    out = {root_dir / SCHEMA_DIR / _FORMATS[k][1]: schema_text(k) for k in _ROOTS}  # type: ignore
    out[doc] = doc_text(current)
    return out


def stale(root_dir: str | Path) -> list[Path]:
    """The generated files under a checkout that differ from what this module generates."""
    return [p for p, text in _outputs(Path(root_dir)).items()
            if not p.is_file() or p.read_text(encoding="utf-8") != text]


def write_all(root_dir: str | Path) -> list[Path]:
    """Regenerate the two JSON Schemas and docs/spec.md under a checkout (the folder holding
    ``src/`` and ``docs/``); returns the files that changed."""
    changed = []
    for p, text in _outputs(Path(root_dir)).items():
        if not p.is_file() or p.read_text(encoding="utf-8") != text:
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_text(text, encoding="utf-8")
            changed.append(p)
    return changed


def _checkout() -> Path | None:
    here = Path(__file__).resolve().parents[3]
    return here if (here / "pyproject.toml").is_file() and (here / "src").is_dir() else None


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m reactask.specs.schema [--check] [--root DIR]``."""
    ap = argparse.ArgumentParser(prog="python -m reactask.specs.schema",
                                 description="Regenerate the spec formats' JSON Schemas and "
                                             "docs/spec.md from reactask.specs.schema.")
    ap.add_argument("--root", type=Path, default=None,
                    help="the checkout (the folder with src/ and docs/); default: the one this "
                         "module is in")
    ap.add_argument("--check", action="store_true",
                    help="change nothing; exit 1 if a file is not up to date")
    args = ap.parse_args(argv)
    root_dir = args.root or _checkout()
    if root_dir is None:
        print("error: this module is not in a source checkout; give --root", file=sys.stderr)
        return 2
    if args.check:
        old = stale(root_dir)
        for p in old:
            print(f"out of date: {p}", file=sys.stderr)
        if old:
            print("regenerate with: python -m reactask.specs.schema", file=sys.stderr)
        return 1 if old else 0
    for p in write_all(root_dir):
        print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
