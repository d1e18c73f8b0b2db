"""Speed and separation monitoring (ISO/TS 15066:2016, 5.5.4): the protective separation
distance and the robot speed it allows.

The standard's Eq. (1) for constant speeds over the reaction and stopping interval,

    S_p = v_h (T_r + T_s) + v_r T_r + S_s + C + Z_d + Z_r,

with the robot braking at a constant deceleration a (``safety.stop_decel``) from v_r:
T_s = v_r / a and S_s = v_r^2 / (2 a). A robot moving at v_r is within the limit when the
measured separation S is at least S_p. Pure functions of numbers: the evaluation measures with
them (``ssm_violation_time``), the ``ssm`` baseline and the method's own speed limit use them.
"""

from __future__ import annotations

import math

from .geometry import segment_closest
from .task import SafetyParams

__all__ = ["allowed_speed", "person_segments", "protective_separation", "robot_parts",
           "speed_limit"]


def protective_separation(v_h: float, v_r: float, p: SafetyParams) -> float:
    """S_p (m) for a person approaching at ``v_h`` and a robot moving at ``v_r`` (m/s)."""
    a = p.stop_decel
    t_s = v_r / a
    return (v_h * (p.reaction_time + t_s) + v_r * p.reaction_time + v_r * v_r / (2.0 * a)
            + p.intrusion + p.human_uncertainty + p.robot_uncertainty)


def allowed_speed(separation: float, v_h: float, p: SafetyParams) -> float:
    """The largest v_r with S_p(v_h, v_r) <= ``separation``; 0 where even a stopped robot is too
    close (S_p(v_h, 0) > separation). NaN separation or speed is 0: a robot that does not know
    where the person is does not move.

    S_p is a quadratic in v_r, v_r^2 / 2a + v_r (T_r + v_h / a) + (v_h T_r + C + Z_d + Z_r), so
    the limit is its positive root at S_p = ``separation``.
    """
    if not (math.isfinite(separation) and math.isfinite(v_h)):
        return 0.0
    a = p.stop_decel
    alpha = 1.0 / (2.0 * a)
    beta = p.reaction_time + v_h / a
    gamma = (v_h * p.reaction_time + p.intrusion + p.human_uncertainty
             + p.robot_uncertainty - separation)
    if gamma >= 0.0:
        return 0.0
    return (-beta + math.sqrt(beta * beta - 4.0 * alpha * gamma)) / (2.0 * alpha)


# -- the method's speed limit (issue 12) ----------------------------------------------------------
#
# The core knows a robot by its base and its TCP. Its geometry here is the UR5e-class arm of the
# worlds reduced to what those two points fix: the base column, a straight link from the
# shoulder to the wrist (the real upper arm and forearm bow up above it: the line lies between
# them and the table, where hands are), the wrist and gripper above the TCP, and the load it
# holds. A person is their tracked hand (a sphere) and, where tracked, the segments through
# their arm points (Observation.body). Each robot point moves with the TCP's velocity times how
# far it is along the links from the base (the column does not move; the gripper and the load
# move with the TCP). As in the standard, v_r is the robot's speed *toward* the person: the
# TCP's speed along the decision's direction (target minus TCP), projected on the line from the
# robot's closest point to the person's. A robot that moves away from a still hand is not
# slowed by it, so a robot next to a person can always leave; a world whose path deviates from
# the straight line (the MuJoCo arm goes up, across, down) is measured by the evaluation on its
# true velocity (eval.hazards, ``ssm_violation_time``).

SHOULDER_RISE = 0.1625  # m: UR5e D1, the shoulder above the base
WRIST_RISE = 0.33  # m: wrist centre above the TCP with the tool pointing down
LINK_RADIUS = 0.06  # m: upper arm and forearm (5.4 and 4 cm) with their joints
GRIPPER_RADIUS = 0.045  # m: wrist and gripper housing
FINGERS = 0.05  # m: the fingers below the housing, down to the TCP ...
FINGER_RADIUS = 0.03  # m: ... across their pads (2.5 cm) and a little
HAND_RADIUS = 0.045  # m: a palm's half-width (4 cm) and the tracker's half a centimetre
ARM_RADII = (0.04, 0.05)  # m: forearm and upper arm (3.3 and 4.5 cm) with the same margin
# the share of safety.contact_speed the method allows where a contact may come (a hand-over, a
# retreat from a person closer than S_p): the evaluation holds a touch to contact_speed, and a
# world's profile overshoots a speed limit by a few per cent (worlds.mujoco.trajectory)
HANDOVER_SHARE = 0.8
RETREAT_STEP = 0.01  # m: the step along which a robot within S_p must get farther to move at all

Part = tuple  # (a, b, radius, moving fraction at a, at b)
Segment = tuple  # (a, b, radius, is the hand)


def robot_parts(base, tcp, load=None) -> list[Part]:
    """The robot's capsules for :func:`speed_limit` (see the comment above): ``load`` is a
    held object's capsule (a, b, radius) or None."""
    wrist = (tcp[0], tcp[1], tcp[2] + WRIST_RISE)
    roots = (tcp[0], tcp[1], tcp[2] + FINGERS)
    parts: list[Part] = []
    if base is not None:
        shoulder = (base[0], base[1], base[2] + SHOULDER_RISE)
        parts.append((tuple(base), shoulder, LINK_RADIUS, 0.0, 0.0))
        parts.append((shoulder, wrist, LINK_RADIUS, 0.0, 1.0))
    parts.append((wrist, roots, GRIPPER_RADIUS, 1.0, 1.0))
    parts.append((roots, tuple(tcp), FINGER_RADIUS, 1.0, 1.0))
    if load is not None:
        parts.append((load[0], load[1], load[2], 1.0, 1.0))
    return parts


def person_segments(hand, body=()) -> list[Segment]:
    """The person's capsules: the hand, and the segments from it through the tracked arm
    points ``body`` (outward from the hand: wrist, elbow, shoulder). The hand and the palm (hand
    to the first point) are the hand for the hand-over exception; the arm beyond is not."""
    segs: list[Segment] = [(tuple(hand), tuple(hand), HAND_RADIUS, True)]
    prev = tuple(hand)
    for n, q in enumerate(body):
        q = tuple(q)
        segs.append((prev, q, HAND_RADIUS if n == 0 else ARM_RADII[min(n, 2) - 1], n == 0))
        prev = q
    return segs


def speed_limit(parts: list[Part], people, p: SafetyParams, exempt=None,
                direction=None) -> tuple[float, float]:
    """(largest TCP speed, smallest separation) for a robot of ``parts`` beside ``people``, a
    list of (v_h, segments): the limit keeps every robot point's speed toward every segment
    within :func:`allowed_speed` of its separation from it (ISO/TS 15066 S_p with v_h), for a
    TCP moving along the unit vector ``direction`` (None: any way, so its whole speed counts).

    ``exempt(person index, point, is_hand)``: True where the hand-over exception applies (a
    hand holding out the object the robot is to take, and the arm right behind it): there the
    limit is never below
    :data:`HANDOVER_SHARE` of ``safety.contact_speed``, so the gripper may close on the object,
    slowly. Not finite geometry gives 0 (fail safe)."""
    limit = math.inf
    best = math.inf
    for n, (v_h, segs) in enumerate(people):
        reach = protective_separation(v_h, 2.0, p)  # no robot of a cell is faster than 2 m/s
        for ha, hb, hr, hand in segs:
            for a, b, r, fa, fb in parts:
                d, s, t = segment_closest(a, b, ha, hb)
                if d != d:
                    return 0.0, math.nan
                sep = d - r - hr
                if sep < best:
                    best = sep
                frac = fa + s * (fb - fa)
                if frac <= 0.0 or sep > reach:
                    continue
                toward = frac
                if direction is not None and d > 1e-9:
                    # the unit vector from the robot's closest point to the person's
                    inv = 1.0 / d
                    nx = (ha[0] + t * (hb[0] - ha[0]) - a[0] - s * (b[0] - a[0])) * inv
                    ny = (ha[1] + t * (hb[1] - ha[1]) - a[1] - s * (b[1] - a[1])) * inv
                    nz = (ha[2] + t * (hb[2] - ha[2]) - a[2] - s * (b[2] - a[2])) * inv
                    toward = frac * (direction[0] * nx + direction[1] * ny + direction[2] * nz)
                allowed = allowed_speed(sep, v_h, p)
                if exempt is not None:
                    q = (ha[0] + t * (hb[0] - ha[0]), ha[1] + t * (hb[1] - ha[1]),
                         ha[2] + t * (hb[2] - ha[2]))
                    floor = HANDOVER_SHARE * p.contact_speed
                    if allowed < floor and exempt(n, q, hand):
                        # Closing on the object in the hand: a contact's speed is the whole
                        # relative speed, not its part toward the hand (a gripper that comes in
                        # at a slant would touch the palm at its full speed).
                        if floor / frac < limit:
                            limit = floor / frac
                        continue
                if allowed <= 0.0:
                    # Within S_p even standing still: no step toward the person, and a retreat (or
                    # a move along them) no faster than a contact may be. Whether a step comes
                    # closer is measured (the separation after RETREAT_STEP along the way), not
                    # read off the closest points, which say little about the way out of an
                    # overlap.
                    if direction is None:
                        return 0.0, best
                    e = RETREAT_STEP
                    a2 = (a[0] + fa * e * direction[0], a[1] + fa * e * direction[1],
                          a[2] + fa * e * direction[2])
                    b2 = (b[0] + fb * e * direction[0], b[1] + fb * e * direction[1],
                          b[2] + fb * e * direction[2])
                    if segment_closest(a2, b2, ha, hb)[0] < d - 1e-3 * e:
                        return 0.0, best
                    v = p.contact_speed * HANDOVER_SHARE / frac
                elif toward <= 1e-6:
                    continue  # moving away from (or across) this part
                else:
                    v = allowed / toward
                if v < limit:
                    limit = v
    return limit, best
