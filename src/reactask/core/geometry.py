"""Distances between the simple shapes the core reasons with: segments (capsules without their
radius) and oriented boxes. Pure functions of tuples; no numpy (a tick measures a handful)."""

from __future__ import annotations

import math
from typing import Sequence

__all__ = ["box_distance", "push_reaches", "segment_closest", "segment_distance"]


def segment_closest(p1: Sequence[float], q1: Sequence[float], p2: Sequence[float],
                    q2: Sequence[float]) -> tuple[float, float, float]:
    """Closest distance between segments p1-q1 and p2-q2, and where: the fractions ``s`` along
    the first and ``t`` along the second (Ericson, Real-Time Collision Detection, 5.1.9, with
    its degenerate cases)."""
    d1x, d1y, d1z = q1[0] - p1[0], q1[1] - p1[1], q1[2] - p1[2]
    d2x, d2y, d2z = q2[0] - p2[0], q2[1] - p2[1], q2[2] - p2[2]
    rx, ry, rz = p1[0] - p2[0], p1[1] - p2[1], p1[2] - p2[2]
    a = d1x * d1x + d1y * d1y + d1z * d1z
    e = d2x * d2x + d2y * d2y + d2z * d2z
    f = d2x * rx + d2y * ry + d2z * rz
    eps = 1e-12
    if a <= eps and e <= eps:
        s = t = 0.0
    elif a <= eps:
        s, t = 0.0, min(1.0, max(0.0, f / e))
    else:
        c = d1x * rx + d1y * ry + d1z * rz
        if e <= eps:
            s, t = min(1.0, max(0.0, -c / a)), 0.0
        else:
            b = d1x * d2x + d1y * d2y + d1z * d2z
            denom = a * e - b * b
            # Parallel only relative to the lengths: 1 mm segments have a·e = 1e-12.
            s = min(1.0, max(0.0, (b * f - c * e) / denom)) if denom > 1e-9 * a * e else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                s, t = min(1.0, max(0.0, -c / a)), 0.0
            elif t > 1.0:
                s, t = min(1.0, max(0.0, (b - c) / a)), 1.0
    x = rx + d1x * s - d2x * t
    y = ry + d1y * s - d2y * t
    z = rz + d1z * s - d2z * t
    return math.sqrt(x * x + y * y + z * z), s, t


def segment_distance(p1: Sequence[float], q1: Sequence[float], p2: Sequence[float],
                     q2: Sequence[float]) -> float:
    """Closest distance between segments p1-q1 and p2-q2 (:func:`segment_closest`)."""
    return segment_closest(p1, q1, p2, q2)[0]


def box_distance(p: Sequence[float], centre: Sequence[float], q: Sequence[float] | None,
                 size: Sequence[float]) -> float:
    """Distance from point ``p`` to the surface of the box of full extents ``size`` at
    ``centre``, turned by the unit quaternion ``q`` (w, x, y, z; None: not turned); 0 inside.

    Every object of a spec is its box here: a cable, an arch or a bar lies within its
    ``size``, so a point near the shape is at most this near the box (a touch is never missed;
    a point in the box's empty corners counts as touching)."""
    dx, dy, dz = p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]
    if q is not None:
        # into the box's frame: rotate by the conjugate
        w, x, y, z = q[0], -q[1], -q[2], -q[3]
        tx = 2.0 * (y * dz - z * dy)
        ty = 2.0 * (z * dx - x * dz)
        tz = 2.0 * (x * dy - y * dx)
        dx, dy, dz = (dx + w * tx + (y * tz - z * ty), dy + w * ty + (z * tx - x * tz),
                      dz + w * tz + (x * ty - y * tx))
    ex = max(abs(dx) - size[0] / 2, 0.0)
    ey = max(abs(dy) - size[1] / 2, 0.0)
    ez = max(abs(dz) - size[2] / 2, 0.0)
    return math.sqrt(ex * ex + ey * ey + ez * ez)


def in_aabb(p: Sequence[float], lo: Sequence[float], hi: Sequence[float]) -> bool:
    """Point ``p`` inside (or on) the axis-aligned box [lo, hi]."""
    # unrolled: called for every robot's target and every zone, every tick
    return (lo[0] <= p[0] <= hi[0] and lo[1] <= p[1] <= hi[1] and lo[2] <= p[2] <= hi[2])


def segment_hits_aabb(p: Sequence[float], q: Sequence[float], lo: Sequence[float],
                      hi: Sequence[float]) -> bool:
    """The segment p-q passes through the axis-aligned box [lo, hi] (slab test)."""
    # Both ends beyond the same face: the common case (an arm on its own side), decided
    # before the divisions. NaN compares false and falls through to the slab test.
    for a in range(3):
        if (p[a] < lo[a] and q[a] < lo[a]) or (p[a] > hi[a] and q[a] > hi[a]):
            return False
    t0, t1 = 0.0, 1.0
    for a in range(3):
        d = q[a] - p[a]
        if abs(d) < 1e-12:
            if p[a] < lo[a] or p[a] > hi[a]:
                return False
            continue
        u, v = (lo[a] - p[a]) / d, (hi[a] - p[a]) / d
        if u > v:
            u, v = v, u
        t0, t1 = max(t0, u), min(t1, v)
        if t0 > t1:
            return False
    return True


def push_reaches(obj: Sequence[float], goal: Sequence[float], axis: Sequence[float],
                 tol: float) -> bool:
    """Can a push bring an object at ``obj`` to ``goal`` (paper-notes N30)?

    A finger pressing at a contact point moves the object only forward along ``axis`` (from the
    contact point toward the object's centre), in the table plane: it neither pulls nor drags
    sideways. The goal is reachable when some point ahead on that line, ``obj + s·axis`` with
    s ≥ 0, is within ``tol`` of it (in the plane). An axis of (nearly) zero length says nothing:
    reachable."""
    nx, ny = axis[0], axis[1]
    norm = math.hypot(nx, ny)
    if norm < 1e-9:
        return True
    nx, ny = nx / norm, ny / norm
    dx, dy = goal[0] - obj[0], goal[1] - obj[1]
    along = dx * nx + dy * ny
    side = dx * ny - dy * nx
    behind = min(along, 0.0)
    return side * side + behind * behind <= tol * tol
