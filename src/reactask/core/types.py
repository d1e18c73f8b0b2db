"""Value types at the core's seams: what enters a tick (Observation) and what leaves it (Decision).

Observations are validated on construction; decisions are produced by the core and are plain
immutable tuples so that a tick over a thousand robots stays cheap.
"""

from __future__ import annotations

import enum
import math
import numbers
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

Vec3 = tuple[float, float, float]


class Phase(enum.IntEnum):
    """The three phases of a subtask (Sec. III.A): j = 1, 2, 3."""

    APPROACH = 1
    MANIPULATE = 2
    LEAVE = 3

    @property
    def label(self) -> str:
        return self.name.lower()


class Mode(enum.Enum):
    """Automatic mode (AM) or human-aware mode (HM)."""

    AM = "AM"
    HM = "HM"


class Presence(enum.Enum):
    """What the sensors say about one human.

    ABSENT: a presence sensor says the person is out of the workspace.
    TRACKED: the observation carries a pose for the person (it may still be NaN or stale).
    UNKNOWN: nobody knows; the engine treats this as a person present and moving (fail safe).
    """

    ABSENT = "absent"
    TRACKED = "tracked"
    UNKNOWN = "unknown"


class ObservationError(ValueError):
    """An observation that does not fit the task it is given to."""


@dataclass(frozen=True, slots=True)
class Observation:
    """Everything the engine sees at one control tick.

    Rows of ``positions`` follow ``TaskModel.entities`` (robots' end effectors, then humans, then
    objects); build one by name with :meth:`reactask.core.engine.Engine.observation`.

    Attributes:
        time: seconds, strictly increasing from tick to tick.
        positions: (E, 3) float positions in metres, world frame.
        valid: (E,) bool, or None when every pose is valid. A row outside the cell's bounds
            (NaN and ±inf included) is invalid whatever this says.
        orientations: (E, 4) unit quaternions (w, x, y, z), or None for identity everywhere. Used
            to place object handles; a row that is not a unit quaternion is invalid.
        humans: one Presence per human (``TaskModel.humans`` order), or None for all TRACKED.
        stamps: (E,) time at which each pose was measured, or None when all were measured at
            ``time``. A stamp that is not finite or later than ``time`` makes its row invalid; a
            human pose older than ``trigger.max_pose_age`` counts as unknown.
        body: per human (``TaskModel.humans`` order), the tracked points of the arm whose hand
            is the human's row, outward from the hand (elbow, shoulder), as a (K, 3) array, or
            None where only the hand is tracked; None for all. Speed and separation monitoring
            measures to them (:mod:`reactask.core.ssm`). A point that is not finite makes the
            person unknown (present and moving), as a hand that is not finite does.

    How a row or a presence is used (the fail-safe rule) is :mod:`reactask.core.presence`.
    A wrong type or shape raises :class:`ObservationError`; a doubtful value never does — it
    makes its row unusable, and a doubtful person UNKNOWN (present and moving).
    """

    time: float
    positions: np.ndarray
    valid: np.ndarray | None = None
    orientations: np.ndarray | None = None
    humans: tuple[Presence, ...] | None = None
    stamps: np.ndarray | None = None
    body: tuple[np.ndarray | None, ...] | None = None

    def __post_init__(self) -> None:
        t = self.time
        if isinstance(t, bool) or not isinstance(t, numbers.Real):
            raise ObservationError(f"time must be a number of seconds, got {_short(t)}")
        try:
            t = float(t)
        except (OverflowError, ValueError):
            raise ObservationError(f"time must be a finite number of seconds, got {_short(t)}"
                                   ) from None
        if not math.isfinite(t):
            raise ObservationError(f"time must be a finite number of seconds, got {t!r}")
        object.__setattr__(self, "time", t)
        p = _real_array("positions", self.positions, None, 3)
        object.__setattr__(self, "positions", p)
        n = p.shape[0]
        if self.valid is not None:
            v = self.valid
            if not isinstance(v, np.ndarray) or v.dtype != np.bool_ or v.shape != (n,):
                raise ObservationError(f"valid must be a bool array of shape ({n},), got "
                                       f"{_describe(v)}")
        if self.orientations is not None:
            object.__setattr__(self, "orientations",
                               _real_array("orientations", self.orientations, n, 4))
        if self.stamps is not None:
            object.__setattr__(self, "stamps", _real_array("stamps", self.stamps, n, None))
        if self.body is not None:
            if not isinstance(self.body, tuple):
                raise ObservationError(f"body must be a tuple of (K, 3) arrays or None, got "
                                       f"{_describe(self.body)}")
            object.__setattr__(self, "body", tuple(
                None if b is None else _real_array("body", b, None, 3) for b in self.body))
        if self.humans is not None:
            if not isinstance(self.humans, tuple):
                raise ObservationError(f"humans must be a tuple of Presence values, got "
                                       f"{_describe(self.humans)}")
            for h in self.humans:
                if not isinstance(h, Presence):
                    raise ObservationError(f"humans must hold Presence values, got "
                                           f"{_short(h)}")


def _short(value: object) -> str:
    """A value for the one line of an error message: a 400-digit number or a 2000-character
    expression is not worth printing whole."""
    text = repr(value)
    return text if len(text) <= 80 else f"{text[:60]}... ({len(text)} characters)"


def _describe(a: object) -> str:
    if isinstance(a, np.ndarray):
        return f"an array of dtype {a.dtype} and shape {a.shape}"
    return type(a).__name__


def _real_array(name: str, value: object, rows: int | None, cols: int | None) -> np.ndarray:
    """``value`` as a float64 array of shape (rows, cols) (``cols`` None: 1-D), or
    ObservationError. Only real numbers: a bool, complex, string or object array is refused,
    not coerced."""
    r = rows if rows is not None else "E"
    want = f"({r}, {cols})" if cols else f"({r},)"
    if not isinstance(value, np.ndarray) or value.dtype.kind not in "fiu":
        raise ObservationError(f"{name} must be a float array of shape {want}, got "
                               f"{_describe(value)}")
    shape_ok = (value.ndim == 2 and value.shape[1] == cols) if cols else value.ndim == 1
    if not shape_ok or (rows is not None and value.shape[0] != rows):
        raise ObservationError(f"{name} must be a float array of shape {want}, got "
                               f"{_describe(value)}")
    return value if value.dtype == np.float64 else value.astype(np.float64)


class Decision(NamedTuple):
    """What one robot must do after this tick.

    Attributes:
        agent: robot name.
        mode: AM or HM. In HM the robot holds still at ``target`` (where it stopped).
        subtask: 1-based index of the subtask in the robot's sequence (0 is the start gate of
            Eq. (5): waiting before the first subtask); None when the robot has nothing to do.
        phase: the phase being executed (None when idle).
        waiting: the phase's own goal is reached but the collaboration vector r̄ holds it
            (Eq. 6), or the robot waits for an earlier cut-point (Eq. 13): drive to ``target``
            and stay.
        target: position the phase drives the end effector to; None only when idle with no
            home known.
        grip: the gripper should be closed.
        reason: why the robot is not simply executing its phase: "" normally, else one of
            "human-moving", "human-unknown" (doubtful data about a person: present and moving,
            :mod:`reactask.core.presence`), "human-contributing", "pose-invalid" (target None
            when it is the robot's own pose: hold where the arm is), "separation" (a
            protective stop: a person within the protective separation distance),
            "unsupported" (the robot holds an object nothing else would hold up, instead of
            letting go of it), "set-down" (nobody in the cell: it lowers such an object onto the
            surface under it, then lets go), "hand-on-object" (a hand touches what the gripper
            holds: the robot does not pull), "yield" (a hand pulls what the gripper holds: it opens, and
            does not take the object back while a hand is on it), "retreat" (a person is too
            close for the way to ``target``: the open gripper departs straight up first),
            "too-heavy" (a hand is on an object heavier than ``safety.release_mass``: the
            gripper stays closed and still), "zone" (the way to the target lies in a zone the
            spec gives to another arm: the robot waits where it is), "cut-point-order",
            "blocked" (an r̄ wait no robot can end: :attr:`EngineState.blocked`), "done".
        withdraw: the approach carries the held object back to where it was grasped, to release
            it there (Eq. 16 with f4 = 1, f2 = 0).
        speed_scale: the fraction of the robot's ``speed`` it may move at, in [0, 1]: the
            speed-and-separation limit (ISO/TS 15066) of the people beside it
            (:mod:`reactask.core.ssm`). 0 in HM. A world or a bridge must never exceed
            ``speed_scale * speed`` (TCP speed) during the tick.
    """

    agent: str
    mode: Mode
    subtask: int | None
    phase: Phase | None
    waiting: bool
    target: Vec3 | None
    grip: bool
    reason: str = ""
    withdraw: bool = False
    speed_scale: float = 1.0

    @property
    def phase_label(self) -> str:
        """The label a timeline uses: approach / manipulate / leave / wait / idle.

        "wait" is a robot that stands still: stopped in HM, held at the end of an approach or a
        leave by r̄, or waiting for an earlier cut-point."""
        if self.phase is None:
            return "idle"
        if self.mode is Mode.HM or self.reason == "cut-point-order":
            return "wait"
        # A manipulate phase held by r̄ is still the active phase of Eq. (6): the robot holds
        # or presses the object (a hold, a fix, a placed segment kept down).
        if self.waiting and self.phase is not Phase.MANIPULATE:
            return "wait"
        return self.phase.label


class ModeSwitch(NamedTuple):
    """A switch of one robot between AM and HM, with the cut-point when it goes back to AM."""

    agent: str
    time: float
    to: Mode
    reason: str
    features: tuple[int, int, int, int] | None = None
    omega_h: tuple[int, int, int] | None = None
    cut_subtask: int | None = None
    cut_phase: int | None = None
    next_subtask: int | None = None


class Tick(NamedTuple):
    """The result of one engine step."""

    decisions: tuple[Decision, ...]
    switches: tuple[ModeSwitch, ...]
