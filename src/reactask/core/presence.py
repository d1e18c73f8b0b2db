"""The fail-safe reading of one tick's observation: which rows can be used, and who is in the cell.

This is the one rule behind every entry to the engine — the Python API, the wire decoder, logs
and replays, the py_trees baseline — so that doubtful data about a person never lets a robot
move (issue 10):

* A **row** (a robot's end effector, a person's hand, an object) is usable only when it is
  marked valid, every coordinate lies inside the cell's bounds (``TaskModel.bounds``; this also
  refuses NaN and ±inf), its orientation, if one is given, is finite and of unit norm within
  :data:`QUAT_TOL`, and its stamp, if one is given, is finite and not later than the tick. A
  person's pose older than ``trigger.max_pose_age`` is not usable either.
* A **person** is ABSENT only when reported absent with no usable pose (none inside the cell),
  and only once the absence has lasted ``trigger.absent_hold`` seconds, with no gap between
  ticks longer than ``trigger.max_pose_age``. Everything else that is not a usable tracked pose
  is UNKNOWN — present and moving, so every robot is in HM on that tick: reported unknown;
  tracked without a usable pose; reported absent while a usable pose says the person is in the
  cell; the first ``absent_hold`` of an absence (so a tracker that flickers between tracked and
  absent never resumes the robots); a gap between ticks longer than ``max_pose_age``; a pose
  that jumps faster than ``trigger.max_human_speed`` plus :data:`JUMP_SLACK` from the last one.
* A person TRACKED with a usable pose is moving per :class:`~.trigger.HumanMotion` (the speed
  estimate, and the distance from where the hand settled).

Building an :class:`~.types.Observation` by name (``Engine.observation``) reports a person who
is given neither a presence nor a pose as UNKNOWN, never as absent.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .task import TriggerParams
from .trigger import HumanMotion
from .types import Presence

# A quaternion whose norm is off by more than this is not a rotation (it would also scale a
# handle's offset): the entity is invalid.
QUAT_TOL = 0.01
# m: what a tracker's noise may add to a jump between two ticks before the jump is implausible.
JUMP_SLACK = 0.10

_TRACKED = Presence.TRACKED
_ABSENT = Presence.ABSENT
_UNKNOWN = Presence.UNKNOWN
_NO_FAULTS: dict[int, str] = {}


class HumanView(NamedTuple):
    """How the engine read one person at the last tick.

    presence: ABSENT, TRACKED (a usable pose) or UNKNOWN (present and moving).
    moving: h_s of Eq. (10) for this person (always True when UNKNOWN).
    why: "absent", "absent-hold", "absent-with-pose", "reported-unknown", "gap", "jump", a row
        fault (see :func:`row_faults`), or for a tracked person "acquired", "moving", "onset",
        "still".
    """

    name: str
    presence: Presence
    moving: bool
    why: str


def in_cell(bounds, p) -> bool:
    """Whether point ``p`` lies inside the cell's bounds (``TaskModel.bounds``); NaN does not.
    :func:`row_faults` makes the same test inline, per row."""
    (x0, y0, z0), (x1, y1, z1) = bounds
    x, y, z = p
    return x0 <= x <= x1 and y0 <= y <= y1 and z0 <= z <= z1


def observation_faults(model, obs, P: list, Q: list | None) -> dict[int, str]:
    """:func:`row_faults` of an observation for ``model`` (a TaskModel), ``P`` and ``Q`` its
    positions and orientations as lists (for the adapters; the engine calls row_faults with its
    cached rows)."""
    return row_faults(P, obs.valid.tolist() if obs.valid is not None else None, Q,
                      obs.stamps.tolist() if obs.stamps is not None else None, obs.time,
                      model.bounds, range(model.n_robots, model.n_robots + len(model.human_idx)),
                      model.spec.trigger.max_pose_age)


def row_faults(P: list, valid: list | None, Q: list | None, stamps: list | None, t: float,
               bounds, human_rows: range, max_pose_age: float) -> dict[int, str]:
    """The rows of one observation that cannot be used, each with why: "invalid",
    "out-of-bounds" (NaN and ±inf included), "bad-orientation", "stamp-unknown" (not finite,
    or later than ``t``), "stale" (a person's pose older than ``max_pose_age``).

    ``P`` (and ``Q``, ``valid``, ``stamps``) are the observation's arrays as Python lists; the
    result is empty (and shared: do not modify it) when every row is usable."""
    (x0, y0, z0), (x1, y1, z1) = bounds
    out = None
    for i, p in enumerate(P):
        x, y, z = p
        # Comparisons with NaN are false: a NaN coordinate is out of bounds too.
        if not (x0 <= x <= x1 and y0 <= y <= y1 and z0 <= z <= z1):
            why = "out-of-bounds"
        elif valid is not None and not valid[i]:
            why = "invalid"
        else:
            continue
        if out is None:
            out = {}
        out[i] = why
    if Q is not None:
        lo, hi = (1.0 - QUAT_TOL) ** 2, (1.0 + QUAT_TOL) ** 2
        for i, q in enumerate(Q):
            w, a, b, c = q
            n2 = w * w + a * a + b * b + c * c
            if not lo <= n2 <= hi:  # also NaN; an inf component makes n2 inf
                if out is None:
                    out = {}
                out.setdefault(i, "bad-orientation")
    if stamps is not None:
        for i, s in enumerate(stamps):
            if not s <= t or s - s != 0.0:  # later than the tick, or NaN / ±inf
                why = "stamp-unknown"
            elif t - s > max_pose_age and i in human_rows:
                why = "stale"
            else:
                continue
            if out is None:
                out = {}
            out.setdefault(i, why)
    return out or _NO_FAULTS


# Rows above which :func:`row_faults_arrays` (numpy) is faster than :func:`row_faults` (a Python
# loop over lists the engine needs anyway), measured on positions alone: 3 µs against 17 at 8
# rows, even at 64, 3.4 ms against 0.46 at 11 000.
ARRAY_ROWS = 64


def row_faults_arrays(P: np.ndarray, valid: np.ndarray | None, Q: np.ndarray | None,
                      stamps: np.ndarray | None, t: float, bounds, human_rows: range,
                      max_pose_age: float) -> dict[int, str]:
    """:func:`row_faults` on the observation's arrays: the same rows with the same reasons, in
    the same order (tests/test_failsafe.py holds the two equal over random rows)."""
    (x0, y0, z0), (x1, y1, z1) = bounds
    lo, hi = np.array((x0, y0, z0)), np.array((x1, y1, z1))
    with np.errstate(invalid="ignore"):
        # NaN compares false: out of bounds
        oob = np.logical_not(np.all((P >= lo) & (P <= hi), axis=1))
        taken = oob.copy()
        if valid is not None:
            taken |= ~np.asarray(valid, dtype=bool)
        out: dict[int, str] = {int(i): ("out-of-bounds" if oob[i] else "invalid")
                               for i in np.flatnonzero(taken)}
        if Q is not None:
            n2 = (Q * Q).sum(axis=1)
            bad = ~((n2 >= (1.0 - QUAT_TOL) ** 2) & (n2 <= (1.0 + QUAT_TOL) ** 2))
            for i in np.flatnonzero(bad & ~taken):
                out[int(i)] = "bad-orientation"
            taken |= bad
        if stamps is not None:
            st = np.asarray(stamps, dtype=float)
            unknown = ~(st <= t) | ((st - st) != 0.0)
            human = np.zeros(len(st), dtype=bool)
            human[human_rows.start:human_rows.stop] = True
            stale = ~unknown & (t - st > max_pose_age) & human
            for i in np.flatnonzero((unknown | stale) & ~taken):
                out[int(i)] = "stamp-unknown" if unknown[i] else "stale"
    return out or _NO_FAULTS


class HumanJudge:
    """One person across ticks: the absence timer, the last pose (for the jump test) and the
    motion estimator. :meth:`judge` applies the module's rule to one tick."""

    __slots__ = ("p", "motion", "absent_since", "last")

    def __init__(self, params: TriggerParams) -> None:
        self.p = params
        self.motion = HumanMotion(params)
        self.absent_since: float | None = None
        self.last: tuple[float, list] | None = None

    def judge(self, t: float, reported: Presence, pos: list | None, fault: str | None,
              gap: bool) -> tuple[Presence, bool, str]:
        """(presence, moving, why) of this person at tick ``t``.

        reported: what the observation says; pos: the usable pose, or None (then ``fault`` says
        why, or None when no pose was given); gap: the time since the previous tick exceeds
        ``max_pose_age`` (nothing that happened in between was seen)."""
        motion = self.motion
        if gap:
            self.absent_since = None
            self.last = None
        if reported is _ABSENT:
            self.last = None
            if pos is not None:  # "absent", with a pose inside the cell: which one is wrong?
                self.absent_since = None
                motion.unknown(t)
                return _UNKNOWN, True, "absent-with-pose"
            if self.absent_since is None:
                self.absent_since = t
            if t - self.absent_since >= self.p.absent_hold:
                motion.absent()
                return _ABSENT, False, "absent"
            motion.unknown(t)
            return _UNKNOWN, True, "gap" if gap else "absent-hold"
        self.absent_since = None
        if reported is not _TRACKED or pos is None:
            self.last = None
            motion.unknown(t)
            return _UNKNOWN, True, ("reported-unknown" if reported is not _TRACKED
                                    else fault or "invalid")
        last = self.last
        self.last = (t, pos)
        if gap:
            motion.unknown(t)  # the estimators restart: acquired, i.e. moving, from here
            return _UNKNOWN, True, "gap"
        if last is not None and (math.dist(pos, last[1])
                                 > self.p.max_human_speed * (t - last[0]) + JUMP_SLACK):
            motion.unknown(t)
            return _UNKNOWN, True, "jump"
        moving = motion.update(pos, t)
        return _TRACKED, moving, motion.why
