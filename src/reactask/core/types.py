"""Value types at the core's seams: what enters a tick (Observation) and what leaves it (Decision).

Observations are validated on construction; decisions are produced by the core and are plain
immutable tuples so that a tick over a thousand robots stays cheap.
"""

from __future__ import annotations

import enum
import math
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
        positions: (E, 3) positions in metres, world frame.
        valid: (E,) bool, or None when every pose is valid. A row that is not finite is invalid
            whatever this says.
        orientations: (E, 4) unit quaternions (w, x, y, z), or None for identity everywhere. Only
            used to place object handles.
        humans: one Presence per human (``TaskModel.humans`` order), or None for all TRACKED.
        stamps: (E,) time at which each pose was measured, or None when all were measured at
            ``time``. A human pose older than ``trigger.max_pose_age`` counts as unknown.
    """

    time: float
    positions: np.ndarray
    valid: np.ndarray | None = None
    orientations: np.ndarray | None = None
    humans: tuple[Presence, ...] | None = None
    stamps: np.ndarray | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.time, (int, float)) or not math.isfinite(self.time):
            raise ObservationError(f"time must be a finite number of seconds, got {self.time!r}")
        p = self.positions
        if not isinstance(p, np.ndarray) or p.ndim != 2 or p.shape[1] != 3:
            shape = getattr(p, "shape", type(p).__name__)
            raise ObservationError(f"positions must be an (E, 3) array, got {shape}")
        n = p.shape[0]
        if self.valid is not None and (
            not isinstance(self.valid, np.ndarray) or self.valid.shape != (n,)
        ):
            raise ObservationError(f"valid must be a bool array of shape ({n},)")
        if self.orientations is not None and (
            not isinstance(self.orientations, np.ndarray) or self.orientations.shape != (n, 4)
        ):
            raise ObservationError(f"orientations must be an array of shape ({n}, 4)")
        if self.stamps is not None and (
            not isinstance(self.stamps, np.ndarray) or self.stamps.shape != (n,)
        ):
            raise ObservationError(f"stamps must be an array of shape ({n},)")
        if self.humans is not None:
            for h in self.humans:
                if not isinstance(h, Presence):
                    raise ObservationError(f"humans must hold Presence values, got {h!r}")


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
            "human-moving", "human-contributing", "pose-invalid", "cut-point-order",
            "done".
        withdraw: the approach carries the held object back to where it was grasped, to release
            it there (Eq. 16 with f4 = 1, f2 = 0).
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
