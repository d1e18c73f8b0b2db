"""Bodies as capsules: a person's torso and arm, a kinematic arm, and the distances between them.

The evaluation measures contacts and separations on the world's ground truth, with one
definition in every world: each world gives each robot and each person as a :class:`Body`, a set
of named capsules (segment ``a``-``b`` swept by radius ``r``), and :func:`body_distances` gives
the surface distance of every pair of parts (negative where they overlap).

* A **person** (:func:`person_body`) stands outside the table on the side their hand starts
  from, facing the robots: a torso, and a right arm of shoulder-elbow (upper arm), elbow-wrist
  (forearm) and wrist-palm (hand). The scripted hand point is the palm; the elbow comes from a
  two-link arm whose elbow hangs down and out; the person steps along the table edge to face the
  hand and leans over it (never into it) when the hand is out of reach. Sizes are an adult's
  (50th percentile: upper arm 0.30 m, forearm 0.27 m, palm 0.08 m past the wrist).
* A **kinematic arm** (:func:`arm_body`), for the world without physics: the UR5e-class arm of
  the MuJoCo world reduced to its base column, upper arm, forearm, wrist and gripper, with the
  tool pointing down and the elbow up, as its ready pose has them. The MuJoCo world gives its
  arms' own collision geometry instead (:mod:`.mujoco.world`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

from ..core.geometry import segment_distance
from ..core.support import table_box

__all__ = ["Body", "TableTop", "arm_body", "body_distances", "closest_parts", "person_body",
           "segment_distance"]

# person (m)
UPPER_ARM, FOREARM, PALM = 0.30, 0.27, 0.08
SHOULDER_HEIGHT = 0.55  # above the table top, standing (shoulders ~1.35 m above the floor)
SHOULDER_WIDTH = 0.18  # torso axis to shoulder joint
HIP_HEIGHT = 0.15
STAND_OFF = 0.22  # torso axis to the table edge when standing upright
LEAN_MIN = 0.06  # ... and when leaning over it
LOWEST_SHOULDER = 0.30
# radii: chest half-depth, upper arm, forearm (mean of elbow and wrist), palm half-width
R_TORSO, R_UPPER, R_FORE, R_HAND = 0.15, 0.045, 0.033, 0.04

# kinematic arm (m): UR5e lengths (reactask.worlds.mujoco.arm) and its collision radii
ARM_D1, ARM_A2, ARM_A3 = 0.1625, 0.425, 0.3922
WRIST_DROP = 0.33  # wrist_1 centre above the TCP with the tool pointing down (D5 + D6 + TCP)
GRIPPER_LEN = 0.13  # flange to TCP
# the MuJoCo arm's collision radii; the gripper's housing is 3 cm deep across its fingers' travel
# and 6.8 cm wide along it (4 cm is their middle); the fingers below it, 5 cm long, close on an
# object of a few cm with 2.2 cm wide pads (2.5 cm)
R_BASE, R_LINK, R_FORELINK, R_WRIST, R_GRIPPER = 0.075, 0.054, 0.04, 0.045, 0.04
R_FINGERS, FINGER_LEN, PAD_BELOW = 0.025, 0.05, 0.008


Vec = tuple[float, float, float]


@dataclass(frozen=True)
class Body:
    """Named capsules of one agent, in world coordinates: part ``parts[k]`` is the segment
    ``a[k]``-``b[k]`` swept by ``r[k]`` (a sphere where ``a[k] == b[k]``). Plain tuples: a
    body has a handful of parts, and numpy's per-call cost is what a tick would pay."""

    parts: tuple[str, ...]
    a: tuple[Vec, ...]
    b: tuple[Vec, ...]
    r: tuple[float, ...]

    @staticmethod
    def of(parts: Sequence[tuple[str, Sequence[float], Sequence[float], float]]) -> "Body":
        return Body(tuple(p[0] for p in parts),
                    tuple(tuple(float(v) for v in p[1]) for p in parts),  # type: ignore[misc]
                    tuple(tuple(float(v) for v in p[2]) for p in parts),  # type: ignore[misc]
                    tuple(float(p[3]) for p in parts))

    def __len__(self) -> int:
        return len(self.parts)


def body_distances(x: Body, y: Body) -> list[list[float]]:
    """Surface distance (m) between every part of ``x`` and every part of ``y``, as rows of
    ``x``; negative where the capsules overlap."""
    return [[segment_distance(xa, xb, ya, yb) - xr - yr
             for ya, yb, yr in zip(y.a, y.b, y.r)] for xa, xb, xr in zip(x.a, x.b, x.r)]


def closest_parts(x: Body, y: Body, contact: float) -> tuple[float, int, int,
                                                             list[tuple[int, int]]]:
    """The smallest surface distance between ``x`` and ``y``, its parts (indices), and every
    pair of parts closer than ``contact``. Pairs whose bounding spheres are farther apart than
    the best so far (and than ``contact``) are not measured: the answer is the same. A part that
    is not finite (NaN) makes the answer NaN with that pair as the contact: the caller must not
    read it as far away."""
    best, bi, bj = math.inf, -1, -1
    close: list[tuple[int, int]] = []
    ys = [((a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2,
           math.dist(a, b) / 2 + r) for a, b, r in zip(y.a, y.b, y.r)]
    for i, (xa, xb, xr) in enumerate(zip(x.a, x.b, x.r)):
        cx, cy, cz = (xa[0] + xb[0]) / 2, (xa[1] + xb[1]) / 2, (xa[2] + xb[2]) / 2
        rad = math.dist(xa, xb) / 2 + xr
        for j, (ya, yb, yr) in enumerate(zip(y.a, y.b, y.r)):
            sx, sy, sz, srad = ys[j]
            bound = math.sqrt((cx - sx) ** 2 + (cy - sy) ** 2 + (cz - sz) ** 2) - rad - srad
            if bound > best and bound > contact:
                continue
            d = segment_distance(xa, xb, ya, yb) - xr - yr
            if d != d:  # NaN: geometry that is not finite is no separation at all
                return math.nan, i, j, [(i, j)]
            if d < best:
                best, bi, bj = d, i, j
            if d <= contact:
                close.append((i, j))
    return best, bi, bj, close


def _sub(u: Sequence[float], v: Sequence[float]) -> Vec:
    return (u[0] - v[0], u[1] - v[1], u[2] - v[2])


def _add(u: Sequence[float], v: Sequence[float], k: float = 1.0) -> Vec:
    return (u[0] + k * v[0], u[1] + k * v[1], u[2] + k * v[2])


def _dot(u: Sequence[float], v: Sequence[float]) -> float:
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


def _unit(v: Sequence[float], fallback: Vec) -> Vec:
    n = math.sqrt(_dot(v, v))
    return (v[0] / n, v[1] / n, v[2] / n) if n > 1e-9 else fallback


def _cross(u: Sequence[float], v: Sequence[float]) -> Vec:
    return (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])


def _elbow(s: Vec, w: Vec, l1: float, l2: float, pole: Vec) -> tuple[Vec, Vec]:
    """Elbow and (reachable) wrist of a two-link chain from ``s`` toward ``w``, the elbow bent
    toward ``pole``. A wrist out of reach is pulled in along the line: the arm is straight."""
    u = _unit(_sub(w, s), (0.0, 0.0, -1.0))
    d = min(max(math.dist(w, s), abs(l1 - l2) + 1e-6), l1 + l2 - 1e-6)
    w = _add(s, u, d)
    v = _add(pole, u, -_dot(pole, u))
    v = _unit(v, _unit(_cross(u, (1.0, 0.0, 0.0) if abs(u[0]) < 0.9 else (0.0, 1.0, 0.0)),
                       (0.0, 0.0, 1.0)))
    cos_a = (l1 * l1 + d * d - l2 * l2) / (2 * l1 * d)
    alpha = math.acos(max(-1.0, min(1.0, cos_a)))
    ca, sa = l1 * math.cos(alpha), l1 * math.sin(alpha)
    return (s[0] + ca * u[0] + sa * v[0], s[1] + ca * u[1] + sa * v[1],
            s[2] + ca * u[2] + sa * v[2]), w


@dataclass(frozen=True)
class TableTop:
    """The table's top face (z) and extent (x, y), from ``workspace.table``."""

    lo: tuple[float, float]
    hi: tuple[float, float]
    top: float

    @staticmethod
    def of(workspace: Mapping[str, Any]) -> "TableTop":
        c, s = table_box(workspace)
        return TableTop((c[0] - s[0] / 2, c[1] - s[1] / 2), (c[0] + s[0] / 2, c[1] + s[1] / 2),
                        c[2] + s[2] / 2)

    def side(self, start: Sequence[float]) -> tuple[int, float, float]:
        """(axis, sign, edge coordinate) of the table side a person starting at ``start``
        stands at: the axis along which the start lies furthest outside, relative to size."""
        best = None
        for ax in (0, 1):
            centre = (self.lo[ax] + self.hi[ax]) / 2
            half = max((self.hi[ax] - self.lo[ax]) / 2, 1e-6)
            rel = (float(start[ax]) - centre) / half
            if best is None or abs(rel) > abs(best[1]):
                best = (ax, rel)
        ax, rel = best  # type: ignore[misc]
        sign = 1.0 if rel >= 0 else -1.0
        return ax, sign, (self.hi[ax] if sign > 0 else self.lo[ax])


def person_body(hand: Sequence[float], start: Sequence[float], table: TableTop) -> Body:
    """The person whose palm is at ``hand``, standing at the side of ``table`` that their
    ``start`` (where the hand waits outside) is on. See the module docstring."""
    h = (float(hand[0]), float(hand[1]), float(hand[2]))
    ax, sign, edge = table.side(start)
    out = [0.0, 0.0, 0.0]
    out[ax] = sign  # from the table toward the person
    up = (0.0, 0.0, 1.0)
    right = _cross((-out[0], -out[1], -out[2]), up)  # the person faces the table
    other = 1 - ax
    # Stand with the right shoulder in front of the hand, within the table's length.
    torso = [0.0, 0.0, 0.0]
    torso[other] = min(max(h[other] - SHOULDER_WIDTH * right[other], table.lo[other] - 0.3),
                       table.hi[other] + 0.3)
    torso[ax] = edge + sign * STAND_OFF
    top = (torso[0], torso[1], table.top + SHOULDER_HEIGHT)
    shoulder = _add(top, right, SHOULDER_WIDTH)
    reach = UPPER_ARM + FOREARM + PALM
    far = math.dist(h, shoulder) - reach
    if far > 0:
        # Lean toward the hand: the shoulders come forward (the torso stays off the table edge)
        # and down, as far as needed.
        top = _add(top, out, -min(far, STAND_OFF - LEAN_MIN))
        far2 = math.dist(h, _add(top, right, SHOULDER_WIDTH)) - reach
        if far2 > 0:
            top = (top[0], top[1], max(table.top + LOWEST_SHOULDER, top[2] - far2))
        shoulder = _add(top, right, SHOULDER_WIDTH)
    hip = (torso[0], torso[1], table.top + HIP_HEIGHT)
    wrist_goal = _add(h, _unit(_sub(h, shoulder), (-out[0], -out[1], -out[2])), -PALM)
    pole = _unit(_add((0.0, 0.0, -1.0), right, 0.5), (0.0, 0.0, -1.0))
    elbow, wrist = _elbow(shoulder, wrist_goal, UPPER_ARM, FOREARM, pole)
    return Body(("torso", "upper_arm", "forearm", "hand"), (hip, shoulder, elbow, wrist),
                (top, elbow, wrist, h), (R_TORSO, R_UPPER, R_FORE, R_HAND))


def arm_body(base: Sequence[float] | None, tcp: Sequence[float]) -> Body:
    """A UR5e-class arm mounted at ``base`` with its TCP at ``tcp``, pointing down, elbow up.
    Without a base only the wrist and the gripper are known."""
    t = (float(tcp[0]), float(tcp[1]), float(tcp[2]))
    flange = (t[0], t[1], t[2] + GRIPPER_LEN)
    roots = (t[0], t[1], t[2] + FINGER_LEN)
    tips = (t[0], t[1], t[2] - PAD_BELOW)
    wrist = (t[0], t[1], t[2] + WRIST_DROP)
    # the housing (flange to the finger roots) and the fingers: both are the gripper
    grip = (("wrist", wrist, flange, R_WRIST), ("gripper", flange, roots, R_GRIPPER),
            ("gripper", roots, tips, R_FINGERS))
    if base is None:
        return Body.of(grip)
    b = (float(base[0]), float(base[1]), float(base[2]))
    shoulder = (b[0], b[1], b[2] + ARM_D1)
    elbow, reach = _elbow(shoulder, wrist, ARM_A2, ARM_A3, (0.0, 0.0, 1.0))
    return Body.of((("base", b, shoulder, R_BASE), ("upper_arm", shoulder, elbow, R_LINK),
                    ("forearm", elbow, reach, R_FORELINK)) + grip)
