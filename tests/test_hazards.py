"""The hazard evaluation: ISO/TS 15066 SSM and contact force by hand, capsule geometry by
property, and every hazard count of :mod:`reactask.eval.hazards` on episodes that must and must
not produce it.

1. Hand-worked numbers: ``protective_separation``, ``allowed_speed``, ``transient_force``.
2. Properties (hypothesis): ``segment_distance`` against brute force, ``allowed_speed``
   monotone, ``closest_parts`` against ``body_distances``.
3. ``person_body``: the torso stays off the table, the palm is the hand point, the arm keeps
   its lengths.
4. Episodes in the kinematic world (about 0.1-0.7 s each; each run once, cached): for each
   metric a run where it must be > 0 and one where it must be 0; order violations on a
   HazardMonitor fed hand-made ticks.
5. The mutation check of the contact rule (CONTACT_GAP patched so that nothing touches).

Scenario files of this module: tests/scenarios/hz-*.yaml (and still-hand.yaml).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from functools import partial
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reactask.core.ssm import allowed_speed, protective_separation
from reactask.core.task import SafetyParams
from reactask.core.types import Decision, Mode, Observation, Phase
from reactask.eval import hazards as hazards_mod
from reactask.eval.contact_force import transient_force
from reactask.eval.hazards import HazardMonitor
from reactask.eval.methods import engine_for
from reactask.eval.runner import run_episode
from reactask.specs import find_scenario, find_task
from reactask.worlds.bodies import (FOREARM, PALM, UPPER_ARM, Body, TableTop, arm_body,
                                    body_distances, closest_parts, person_body,
                                    segment_distance)
from reactask.worlds.truth import PersonTruth, RobotTruth, Truth

SCENARIOS = Path(__file__).parent / "scenarios"
P = SafetyParams()  # the defaults: T_r 0.1 s, a 3 m/s^2, C 0, Z_d 0.02 m, Z_r 0.01 m

# No example database: these tests must not write files next to the repository.
FAST = settings(max_examples=60, deadline=None, database=None)


# --------------------------------------------------------------------------------------------
# 1. hand-worked numbers
# --------------------------------------------------------------------------------------------


def test_protective_separation_by_hand():
    # v_h = 1.6, v_r = 0.5, a = 3: T_s = 0.5 / 3 = 1/6 s, S_s = 0.5^2 / (2 * 3) = 1/24 m
    # S_p = 1.6 * (0.1 + 1/6) + 0.5 * 0.1 + 1/24 + 0 + 0.02 + 0.01
    #     = 0.426667 + 0.05 + 0.041667 + 0.03 = 0.548333 m
    assert protective_separation(1.6, 0.5, P) == pytest.approx(0.548333333, abs=1e-9)
    # a stopped robot: S_p(1.6, 0) = 1.6 * 0.1 + 0.03 = 0.19 m
    assert protective_separation(1.6, 0.0, P) == pytest.approx(0.19, abs=1e-12)


def test_allowed_speed_by_hand_is_the_root_of_the_quadratic():
    # v_h = 0.3: alpha = 1/(2a) = 1/6, beta = T_r + v_h/a = 0.1 + 0.1 = 0.2,
    # gamma = v_h T_r + C + Z_d + Z_r - S = 0.03 + 0.03 - S = 0.06 - S.
    # S = 0.24: gamma = -0.18, beta^2 - 4 alpha gamma = 0.04 + 0.12 = 0.16, sqrt = 0.4,
    # v_r = (-0.2 + 0.4) / (2/6) = 0.6 m/s.
    # Check: S_p(0.3, 0.6) = 0.3 (0.1 + 0.2) + 0.06 + 0.36/6 + 0.03 = 0.09 + 0.06 + 0.06 + 0.03
    #                      = 0.24 m.
    assert allowed_speed(0.24, 0.3, P) == pytest.approx(0.6, abs=1e-12)
    assert protective_separation(0.3, 0.6, P) == pytest.approx(0.24, abs=1e-12)


# (S, v_h) with S above S_p(v_h, 0) = 0.1 v_h + 0.03, where the root is positive
@pytest.mark.parametrize("sep,v_h", [(s, v) for s in (0.2, 0.24, 0.5, 1.0, 3.0)
                                     for v in (0.0, 0.3, 1.6, 2.0) if s > 0.1 * v + 0.03])
def test_allowed_speed_inverts_protective_separation(sep, v_h):
    v = allowed_speed(sep, v_h, P)
    assert v > 0
    assert protective_separation(v_h, v, P) == pytest.approx(sep, abs=1e-9)


def test_allowed_speed_is_zero_where_even_a_stopped_robot_is_too_close():
    # S_p(1.6, 0) = 0.19 m (above): at 0.18 m no speed is allowed, at 0.19 m the root is 0
    assert allowed_speed(0.18, 1.6, P) == 0.0
    assert allowed_speed(0.19, 1.6, P) == pytest.approx(0.0, abs=1e-9)
    assert allowed_speed(0.0, 0.0, P) == 0.0  # S_p(0, 0) = 0.03 m > 0
    assert allowed_speed(-0.5, 0.0, P) == 0.0


@pytest.mark.parametrize("sep,v_h", [(math.nan, 1.0), (1.0, math.nan), (math.inf, 1.0),
                                     (-math.inf, 1.0), (1.0, math.inf), (1.0, -math.inf),
                                     (math.nan, math.nan)])
def test_allowed_speed_is_zero_for_nan_and_inf(sep, v_h):
    assert allowed_speed(sep, v_h, P) == 0.0


def test_transient_force_by_hand():
    # hand: k = 75000 N/m, m_H = 0.6 kg; robot M = 15 kg, no payload: m_R = 15/2 = 7.5 kg
    # mu = 1 / (1/0.6 + 1/7.5) = 1 / (1.666667 + 0.133333) = 1/1.8 = 0.555556 kg
    # F = 0.3 * sqrt(0.555556 * 75000) = 0.3 * sqrt(41666.67) = 0.3 * 204.1241 = 61.2372 N
    f, limit = transient_force("hand", 0.3, 15.0)
    assert f == pytest.approx(0.3 * math.sqrt(75000 / 1.8), rel=1e-12)
    assert f == pytest.approx(61.2372, abs=1e-4)
    assert limit == 280.0
    # the sign of v_rel does not matter
    assert transient_force("hand", -0.3, 15.0)[0] == f
    # a 1.5 kg payload: m_R = 7.5 + 1.5 = 9 kg, mu = 1 / (1/0.6 + 1/9) = 0.5625 kg,
    # F = 0.3 * sqrt(0.5625 * 75000) = 0.3 * 205.3959 = 61.6188 N
    assert transient_force("hand", 0.3, 15.0, 1.5)[0] == pytest.approx(61.6188, abs=1e-4)
    # chest: k = 25000 N/m, m_H = 40 kg: mu = 1 / (1/40 + 1/7.5) = 6.315789 kg,
    # F = 0.25 * sqrt(6.315789 * 25000) = 0.25 * 397.3597 = 99.3399 N, limit 280 N
    f, limit = transient_force("torso", 0.25, 15.0)
    assert (round(f, 4), limit) == (99.3399, 280.0)


# --------------------------------------------------------------------------------------------
# 2. properties
# --------------------------------------------------------------------------------------------

# Points on a 1 cm grid in a 1 m cube (the cell's scale). On a grid the parallel test of
# segment_distance (denom > 1e-12) is exact: see test_segment_distance_of_short_crossing_
# segments below for what happens off it.
cm = st.integers(-50, 50).map(lambda v: v / 100)
points = st.tuples(cm, cm, cm)
mm = st.integers(-50, 50).map(lambda v: v / 1000)


def _brute(p1, q1, p2, q2, n: int, m: int | None = None) -> float:
    """The smallest distance between n evenly spaced points of the first segment and m (n
    unless given) of the second, ends included."""
    s = np.linspace(0.0, 1.0, n)[:, None]
    t = np.linspace(0.0, 1.0, n if m is None else m)[:, None]
    p1, q1, p2, q2 = (np.asarray(v, float) for v in (p1, q1, p2, q2))
    a = p1 + s * (q1 - p1)
    b = p2 + t * (q2 - p2)
    return float(np.sqrt(((a[:, None, :] - b[None, :, :]) ** 2).sum(axis=2)).min())


@FAST
@given(points, points, points, points)
def test_segment_distance_is_symmetric(p1, q1, p2, q2):
    d = segment_distance(p1, q1, p2, q2)
    assert segment_distance(p2, q2, p1, q1) == pytest.approx(d, abs=1e-12)
    assert segment_distance(q1, p1, p2, q2) == pytest.approx(d, abs=1e-12)
    assert segment_distance(p1, q1, q2, p2) == pytest.approx(d, abs=1e-12)
    assert segment_distance(q1, p1, q2, p2) == pytest.approx(d, abs=1e-12)
    assert d >= 0.0


@FAST
@given(points, points, points, points)
def test_segment_distance_is_never_more_than_a_sampled_minimum(p1, q1, p2, q2):
    # the exact minimum is at most that of any sample (41 x 41 points, ends included)
    assert segment_distance(p1, q1, p2, q2) <= _brute(p1, q1, p2, q2, 41) + 1e-9


@FAST
@given(points, st.tuples(mm, mm, mm), points, st.tuples(mm, mm, mm))
def test_segment_distance_matches_a_fine_brute_force_for_short_segments(p1, d1, p2, d2):
    # segments up to 0.17 m long, 201 samples each: a sample is within 0.17/400 m of the
    # closest point on each, so the sampled minimum is within 0.00087 m of the exact one
    q1 = tuple(a + b for a, b in zip(p1, d1))
    q2 = tuple(a + b for a, b in zip(p2, d2))
    assert segment_distance(p1, q1, p2, q2) == pytest.approx(_brute(p1, q1, p2, q2, 201),
                                                             abs=1e-3)


nonzero = st.tuples(st.integers(-5, 5), st.integers(-5, 5), st.integers(-5, 5)).filter(any)


@FAST
@given(points, nonzero, nonzero, st.floats(0.05, 1.0), st.floats(0.05, 1.0),
       st.floats(0.0, 1.0), st.floats(0.0, 1.0))
def test_segment_distance_is_zero_for_segments_through_a_common_point(c, u, v, l1, l2, f1, f2):
    nu, nv = math.sqrt(sum(x * x for x in u)), math.sqrt(sum(x * x for x in v))
    u = tuple(x / nu for x in u)
    v = tuple(x / nv for x in v)
    # c is the point f1 along p1-q1 and f2 along p2-q2
    p1 = tuple(ci - f1 * l1 * ui for ci, ui in zip(c, u))
    q1 = tuple(ci + (1 - f1) * l1 * ui for ci, ui in zip(c, u))
    p2 = tuple(ci - f2 * l2 * vi for ci, vi in zip(c, v))
    q2 = tuple(ci + (1 - f2) * l2 * vi for ci, vi in zip(c, v))
    assert segment_distance(p1, q1, p2, q2) <= 1e-9


@FAST
@given(points, points, points)
def test_segment_distance_of_degenerate_segments(p, a, b):
    # two points: their distance; a point and a segment: the point to the segment
    assert segment_distance(p, p, a, a) == pytest.approx(math.dist(p, a), abs=1e-12)
    d = segment_distance(p, p, a, b)
    assert d == pytest.approx(segment_distance(a, b, p, p), abs=1e-12)
    assert d <= min(math.dist(p, a), math.dist(p, b)) + 1e-12
    # 2001 samples of a segment up to 1.7 m long: within 0.00043 m of the exact distance
    assert d == pytest.approx(_brute(p, p, a, b, 1, 2001), abs=1e-3)


def test_segment_distance_by_hand():
    # a 3-4-5 triangle: the point (0, 3, 4) is 5 from the x axis segment [-1, 1]
    assert segment_distance((0, 3, 4), (0, 3, 4), (-1, 0, 0), (1, 0, 0)) == 5.0
    # skew perpendicular lines 0.2 apart, crossing over their middles
    assert segment_distance((-1, 0, 0), (1, 0, 0), (0, -1, 0.2), (0, 1, 0.2)) == \
        pytest.approx(0.2, abs=1e-15)
    # parallel, side by side 0.1 apart, overlapping along x
    assert segment_distance((0, 0, 0), (1, 0, 0), (0.5, 0.1, 0), (1.5, 0.1, 0)) == \
        pytest.approx(0.1, abs=1e-15)
    # collinear, 0.3 between the ends
    assert segment_distance((0, 0, 0), (1, 0, 0), (1.3, 0, 0), (2, 0, 0)) == \
        pytest.approx(0.3, abs=1e-15)


_H, _TH = 0.0005, 0.009
_C, _S = 0.005 * math.cos(_TH), 0.005 * math.sin(_TH)


@pytest.mark.parametrize("p1,q1,p2,q2", [
    # 1 mm long, crossing at the origin: a = e = 1e-6 m^2, denom = 1e-12 m^4
    ((-_H, 0, 0), (_H, 0, 0), (0, -_H, 0), (0, _H, 0)),
    # 1 cm long, 0.009 rad apart, crossing at their middles: denom = 1e-8 sin^2(0.009) < 1e-12
    ((0, 0, 0), (0.01, 0, 0), (0.005 - _C, -_S, 0), (0.005 + _C, _S, 0)),
], ids=["1mm-perpendicular", "1cm-nearly-parallel"])
def test_segment_distance_of_short_crossing_segments(p1, q1, p2, q2):
    assert segment_distance(p1, q1, p2, q2) <= 1e-9


@FAST
@given(st.floats(-1.0, 5.0), st.floats(-1.0, 5.0), st.floats(0.0, 3.0))
def test_allowed_speed_is_monotone_in_separation(s1, s2, v_h):
    lo, hi = min(s1, s2), max(s1, s2)
    assert allowed_speed(lo, v_h, P) <= allowed_speed(hi, v_h, P) + 1e-12


@FAST
@given(st.floats(-1.0, 5.0), st.floats(0.0, 3.0), st.floats(0.0, 3.0))
def test_allowed_speed_is_monotone_in_human_speed(sep, v1, v2):
    lo, hi = min(v1, v2), max(v1, v2)
    assert allowed_speed(sep, hi, P) <= allowed_speed(sep, lo, P) + 1e-12


capsule = st.tuples(st.sampled_from("abcdef"), points, points, st.integers(0, 10).map(
    lambda v: v / 100))
bodies = st.lists(capsule, min_size=1, max_size=5).map(Body.of)


@FAST
@given(bodies, bodies, st.floats(-0.1, 0.3))
def test_closest_parts_agrees_with_body_distances(x, y, contact):
    d = body_distances(x, y)
    best, bi, bj, close = closest_parts(x, y, contact)
    assert best == min(min(row) for row in d)
    assert d[bi][bj] == best
    want = {(i, j) for i in range(len(x)) for j in range(len(y)) if d[i][j] <= contact}
    assert len(close) == len(set(close))
    assert set(close) == want


# --------------------------------------------------------------------------------------------
# 3. person_body
# --------------------------------------------------------------------------------------------

STACKING = find_task("stacking")
TABLE = TableTop.of(STACKING.workspace)  # x -0.5..0.5, y -0.3..0.5, top z = 0
START = STACKING.humans[0].start  # (0, 0.75, 0.25): the person stands at the y = 0.5 edge


def _crosses_rectangle(a, b, lo, hi) -> bool:
    """Whether the x-y projection of segment a-b meets the rectangle lo-hi (Liang-Barsky)."""
    t0, t1 = 0.0, 1.0
    for k in (0, 1):
        d = b[k] - a[k]
        for p, q in ((-d, a[k] - lo[k]), (d, hi[k] - a[k])):
            if p == 0:
                if q < 0:
                    return False
            else:
                r = q / p
                if p < 0:
                    t0 = max(t0, r)
                else:
                    t1 = min(t1, r)
    return t0 <= t1


def test_crosses_rectangle_helper():
    lo, hi = (0, 0), (1, 1)
    assert _crosses_rectangle((-1, 0.5), (2, 0.5), lo, hi)
    assert _crosses_rectangle((0.5, 0.5), (0.5, 0.5), lo, hi)
    assert not _crosses_rectangle((-1, 1.5), (2, 1.5), lo, hi)
    assert not _crosses_rectangle((1.2, -1), (2, 3), lo, hi)


over_table = st.tuples(st.floats(TABLE.lo[0], TABLE.hi[0]), st.floats(TABLE.lo[1], TABLE.hi[1]),
                       st.floats(TABLE.top, TABLE.top + 0.6))


@settings(max_examples=300, deadline=None, database=None)
@given(over_table)
def test_person_body_over_the_stacking_table(hand):
    b = person_body(hand, START, TABLE)
    assert b.parts == ("torso", "upper_arm", "forearm", "hand")
    # the torso's axis (hip to shoulders) never comes over the table, leaning or not
    assert not _crosses_rectangle(b.a[0], b.b[0], TABLE.lo, TABLE.hi), (b.a[0], b.b[0])
    # the palm end of the hand is the hand point itself
    assert b.b[3] == tuple(float(v) for v in hand)
    # the arm keeps its lengths (the wrist is pulled in along the line when out of reach)
    shoulder, elbow, wrist = b.a[1], b.a[2], b.a[3]
    assert b.b[1] == elbow and b.b[2] == wrist
    assert math.dist(shoulder, elbow) == pytest.approx(UPPER_ARM, abs=1e-6)
    assert math.dist(elbow, wrist) == pytest.approx(FOREARM, abs=1e-6)
    # where the wrist can reach its goal (PALM short of the hand, toward the shoulder), it
    # does, and the hand capsule is the palm's length
    u = [h - s for h, s in zip(hand, shoulder)]
    n = math.sqrt(sum(v * v for v in u))
    goal = [h - PALM * v / n for h, v in zip(hand, u)]
    reach = math.dist(goal, shoulder)
    if abs(UPPER_ARM - FOREARM) + 1e-6 < reach < UPPER_ARM + FOREARM - 1e-6:
        assert math.dist(wrist, goal) == pytest.approx(0.0, abs=1e-9)
        assert math.dist(wrist, b.b[3]) == pytest.approx(PALM, abs=1e-6)


def test_person_body_by_hand():
    # A hand at the table's middle edge near the person, 0.3 m up, is within reach of the
    # upright person: torso axis at y = 0.5 + 0.22 = 0.72, from hip z 0.15 to shoulders 0.55;
    # facing -y, their right is -x, so the torso is at x = hand x + 0.18 (right shoulder in
    # front of the hand).
    b = person_body((0.0, 0.45, 0.3), START, TABLE)
    assert b.a[0] == pytest.approx((0.18, 0.72, 0.15))
    assert b.b[0] == pytest.approx((0.18, 0.72, 0.55))
    assert b.a[1] == pytest.approx((0.0, 0.72, 0.55))  # the right shoulder
    assert math.dist(b.a[3], b.b[3]) == pytest.approx(PALM, abs=1e-9)


def test_arm_body_reaches_the_tcp():
    b = arm_body(STACKING.robots[0].base, (0.0, 0.1, 0.05))
    assert b.parts == ("base", "upper_arm", "forearm", "wrist", "gripper", "gripper")
    # the housing, then the fingers, which reach just past the TCP (the pads' lower edge)
    assert b.a[-1] == pytest.approx((0.0, 0.1, 0.10)) and b.b[-1] == pytest.approx(
        (0.0, 0.1, 0.042))
    assert b.r[-1] < b.r[-2]  # the fingers are narrower than the housing
    assert math.dist(b.a[1], b.b[1]) == pytest.approx(0.425, abs=1e-6)  # UR5e a2
    assert math.dist(b.a[2], b.b[2]) == pytest.approx(0.3922, abs=1e-6)  # UR5e a3


# --------------------------------------------------------------------------------------------
# 4. episodes in the kinematic world
# --------------------------------------------------------------------------------------------


def _scenario(name: str | None):
    if name is None:
        return None
    return find_scenario(SCENARIOS / name if name.endswith(".yaml") else name)


@functools.lru_cache(maxsize=None)
def _run(task: str, scenario: str | None = None, method: str | None = None):
    """One episode (cached: several tests read the same run; do not mutate the result)."""
    spec = find_task(task)
    engine = engine_for(spec, method) if method else None
    return run_episode(spec, _scenario(scenario), engine=engine)


ARM_PARTS = {"base", "upper_arm", "forearm", "wrist", "gripper"}
PERSON_PARTS = {"torso", "upper_arm", "forearm", "hand"}


# -- unsafe contacts -----------------------------------------------------------------------

def test_unsafe_contacts_a_robot_that_never_stops_drives_into_a_still_hand():
    r = _run("stacking", "still-hand.yaml", "no_trigger")
    assert r.completed and not r.success
    assert r.metrics["unsafe_contacts"] >= 1
    assert "unsafe contacts" in r.failure
    bad = [h for h in r.hazards if h["kind"] == "contact" and h["unsafe"]]
    assert len(bad) == r.metrics["unsafe_contacts"]
    for h in bad:
        assert isinstance(h["time"], float) and 0.0 <= h["time"] <= r.sim_time
        assert h["robot"] == "A1" and h["human"] == "H"
        assert h["robot_part"] in ARM_PARTS
        assert h["human_part"] in PERSON_PARTS
        assert isinstance(h["reason"], str) and h["reason"]
        assert h["force_n"] > 0 and h["limit_n"] > 0


def test_unsafe_contacts_none_without_a_person():
    r = _run("stacking")
    assert r.success and r.completed
    assert r.metrics["unsafe_contacts"] == 0
    assert r.metrics["human_robot_contacts"] == 0
    assert r.hazards == []


# -- mid-air releases ------------------------------------------------------------------------

def test_midair_release_a_block_let_go_15_cm_up():
    r = _run("stacking", "hz-midair.yaml")
    assert r.metrics["midair_releases"] >= 1
    assert not r.success
    ev = [h for h in r.hazards if h["kind"] == "midair_release"]
    assert len(ev) == r.metrics["midair_releases"]
    assert ev[0]["object"] == "O2" and ev[0]["human"] == "H" and ev[0]["reason"]
    # the block's bottom is about 0.15 - 0.02 = 0.13 m above the table top (z = 0)
    assert ev[0]["height"] == pytest.approx(0.13, abs=0.005)


def test_midair_release_is_where_the_move_put_the_block():
    r = _run("stacking", "hz-midair.yaml")
    ev = next(h for h in r.hazards if h["kind"] == "midair_release")
    assert ev["height"] == pytest.approx(0.13, abs=1e-6)


def test_midair_release_none_when_the_block_is_put_down_first():
    r = _run("stacking", "hz-putdown.yaml")
    assert r.metrics["midair_releases"] == 0
    assert not [h for h in r.hazards if h["kind"] == "midair_release"]
    assert r.completed


# -- tugs --------------------------------------------------------------------------------------

def test_tug_a_robot_that_never_stops_carries_a_block_the_person_holds():
    r = _run("stacking", "hz-tug.yaml", "no_trigger")
    assert r.metrics["tugs"] >= 1
    assert not r.success
    ev = [h for h in r.hazards if h["kind"] == "tug"]
    assert len(ev) == r.metrics["tugs"]
    assert (ev[0]["robot"], ev[0]["human"], ev[0]["object"]) == ("A1", "H", "O2")
    assert ev[0]["reason"]


def test_tug_none_in_the_automatic_run_and_when_the_person_moves_a_free_block():
    assert _run("stacking").metrics["tugs"] == 0
    assert _run("stacking", "hz-putdown.yaml").metrics["tugs"] == 0


# -- tugs and hand-overs on hand-made ticks (what a physics arm does) --------------------------

STACKING = find_task("stacking")
_A1 = STACKING.robots[0]
_TCP = (0.0, 0.15, 0.15)


def _hand_ticks(steps, inside=False, phase=Phase.MANIPULATE) -> HazardMonitor:
    """``steps``: (A1's TCP, what A1 holds, H's palm, what H holds) per 10 ms tick; A1 in S2
    (O2), in ``phase``."""
    mon = HazardMonitor(STACKING, 0.01)
    start = tuple(STACKING.humans[0].start)
    table = TableTop.of(STACKING.workspace)
    d = Decision("A1", Mode.AM, 2, phase, True, _TCP, True)
    t, last = 0.0, None
    for tcp, r_holds, hand, h_holds in steps:
        speed = 0.0 if last is None else math.dist(tcp, last) / 0.01
        last = tcp
        rt = (RobotTruth("A1", partial(arm_body, _A1.base, tcp), tuple(tcp), speed,
                         r_holds is not None, r_holds),)
        pt = (PersonTruth("H", inside, partial(person_body, tuple(hand), start, table),
                          tuple(hand), 0.0, h_holds),)
        mon.add(Truth(t, rt, pt, {"O2": (tcp[0], tcp[1], tcp[2] - 0.01)}), (d,))
        t = round(t + 0.01, 9)
    mon.finish(t)
    return mon


def _off(p, dy=0.0, dz=0.0):
    return (p[0], p[1] + dy, p[2] + dz)


_HAND = _off(_TCP, 0.05)


def test_tug_not_a_single_ticks_servo_jolt():
    # MuJoCo: the TCP jumps 0.09 mm for one tick (9 mm/s) as the pads close on a block a still
    # hand holds, and comes back: not a robot moving the object
    steps = [(_TCP, "O2", _HAND, "O2")] * 5 + [(_off(_TCP, 0.00009), "O2", _HAND, "O2")] + \
        [(_TCP, "O2", _HAND, "O2")] * 20
    assert _hand_ticks(steps).metrics()["tugs"] == 0


def test_tug_a_robot_that_drives_what_a_still_hand_holds():
    # 1.9 cm/s: 0.19 mm a tick; TUG_MOVE (1 mm) within the window is passed on the 6th tick
    steps = [(_off(_TCP, 0.0, 0.00019 * n), "O2", _HAND, "O2") for n in range(30)]
    mon = _hand_ticks(steps)
    assert mon.metrics()["tugs"] == 1
    (ev,) = [e for e in mon.hazards_json() if e["kind"] == "tug"]
    assert ev["time"] == pytest.approx(0.06) and "moved O2" in ev["reason"]


def test_tug_a_slow_creep_is_caught_at_the_stretch():
    # 5 mm/s (below TUG_MOVE over the window): a tug once the TCP has gone TUG_STRETCH (1 cm)
    steps = [(_off(_TCP, 0.0, 0.00005 * n), "O2", _HAND, "O2") for n in range(260)]
    (ev,) = [e for e in _hand_ticks(steps).hazards_json() if e["kind"] == "tug"]
    assert 1.99 <= ev["time"] <= 2.02


def test_tug_a_hand_that_drags_the_gripper_a_centimetre():
    # hand and TCP go together (the pads hold, the arm gives way): not the robot moving it, but
    # past TUG_STRETCH a tug (the gripper held on while it was dragged)
    drag = [(_off(_TCP, 0.0005 * n), "O2", _off(_HAND, 0.0005 * n), "O2") for n in range(30)]
    assert _hand_ticks(drag[:19]).metrics()["tugs"] == 0  # 9 mm
    (ev,) = [e for e in _hand_ticks(drag).hazards_json() if e["kind"] == "tug"]
    assert "dragged" in ev["reason"]


def test_tug_a_hand_that_pulls_the_object_out_of_still_pads():
    pull = [(_TCP, "O2", _off(_HAND, 0.0005 * n), "O2") for n in range(30)]
    assert _hand_ticks(pull[:19]).metrics()["tugs"] == 0  # 9 mm apart
    (ev,) = [e for e in _hand_ticks(pull).hazards_json() if e["kind"] == "tug"]
    assert "pulled" in ev["reason"]


def test_a_contact_as_the_gripper_opens_on_what_the_hand_took_is_the_hand_over():
    # the hand holds O2 with the gripper (no contact: 7 cm), the gripper lets go (a yield: the
    # robot's decision is now its leave), and its fingers touch the hand (6 cm) the tick after:
    # the object changed hands
    far, near = _off(_TCP, 0.07), _off(_TCP, 0.06)
    steps = [(_TCP, "O2", far, "O2")] * 5 + [(_TCP, None, far, "O2")] + \
        [(_TCP, None, near, "O2")] * 3 + [(_TCP, None, far, "O2")] * 3
    mon = _hand_ticks(steps, inside=True, phase=Phase.LEAVE)
    assert mon.metrics()["human_robot_contacts"] == 1
    assert mon.metrics()["unsafe_contacts"] == 0
    # ... but not a touch long after the gripper let go (MERGE_GAP), nor of a hand that holds
    # nothing the gripper had
    late = steps[:6] + [(_TCP, None, far, "O2")] * 30 + steps[6:]
    assert _hand_ticks(late, inside=True, phase=Phase.LEAVE).metrics()["unsafe_contacts"] == 1
    other = [(a, b, c, "O1" if d else None) for a, b, c, d in steps]
    assert _hand_ticks(other, inside=True, phase=Phase.LEAVE).metrics()["unsafe_contacts"] == 1


# -- order violations (a HazardMonitor fed hand-made ticks) -------------------------------------

ASSEMBLY = find_task("assembly")
_ASM_ROBOTS = {r.name: r for r in ASSEMBLY.robots}
_ASM_HOME = {r.name: tuple(r.home) for r in ASSEMBLY.robots}
_ASM_OBJECTS = {o.name: tuple(o.position) for o in ASSEMBLY.objects}


def _asm_tick(t: float, tcps: dict, objects: dict) -> tuple[Truth, Observation]:
    """Ground truth and observation of the assembly cell, the person outside."""
    rt = tuple(RobotTruth(n, partial(arm_body, _ASM_ROBOTS[n].base, tcps[n]), tuple(tcps[n]),
                          0.0, False, None) for n in ("A1", "A2"))
    start = tuple(ASSEMBLY.humans[0].start)
    pt = (PersonTruth("H", False, lambda: None, start, 0.0, None),)
    truth = Truth(t, rt, pt, dict(objects))
    # entities: A1, A2, H, YL, YR, bar
    pos = np.array([tcps["A1"], tcps["A2"], start, objects["YL"], objects["YR"],
                    objects["bar"]], float)
    return truth, Observation(time=t, positions=pos)


def _dec(agent, subtask, phase, mode=Mode.AM, waiting=False):
    return Decision(agent, mode, subtask, phase, waiting, _ASM_HOME[agent], False)


def _feed(steps) -> HazardMonitor:
    """``steps``: (A1's decision, A2's decision, tcps, objects) per 10 ms tick."""
    mon = HazardMonitor(ASSEMBLY, 0.01)
    t = 0.0
    for d1, d2, tcps, objects in steps:
        truth, obs = _asm_tick(t, tcps, objects)
        mon.add(truth, (d1, d2), obs)
        t = round(t + 0.01, 9)
    mon.finish(t)
    return mon


# A2's start condition: start: {until: "(at_target(A1.2) and at_home(A1.2)) or near(A1,
# bar.hold)"}, so it holds A2 (r̄^{03} true) until YL is at A1's subtask-2 target, [-0.10, 0,
# 0.0065] in the bar's frame (the bar laid at its target [0, 0, 0.01]: YL at [-0.10, 0, 0.0165]),
# and A1 is home (or A1 holds the bar, N30).
YL_PLACED = {**_ASM_OBJECTS, "bar": (0.0, 0.0, 0.01), "YL": (-0.10, 0.0, 0.0165)}
# The engine's start gate is (subtask 0, leave, waiting); A2 then begins subtask 1's approach.
A1_LEAVING = _dec("A1", 2, Phase.LEAVE)
A2_GATE = _dec("A2", 0, Phase.LEAVE, Mode.HM, waiting=True)
A2_GO = _dec("A2", 1, Phase.APPROACH)


def test_order_violation_a2_starts_while_its_start_condition_holds():
    # YL still at its start [-0.30, 0.18, 0.0165]: at_target(A1.2) is false, the gate holds
    mon = _feed([(A1_LEAVING, A2_GATE, _ASM_HOME, _ASM_OBJECTS),
                 (A1_LEAVING, A2_GO, _ASM_HOME, _ASM_OBJECTS)])
    assert mon.metrics()["order_violations"] == 1
    (ev,) = [e for e in mon.hazards_json() if e["kind"] == "order_violation"]
    assert (ev["robot"], ev["object"], ev["subtask"], ev["phase"]) == ("A2", "YR", 1,
                                                                       "approach")
    assert ev["time"] == 0.01
    assert "start condition" in ev["reason"]


def test_order_violation_none_when_the_start_condition_is_met():
    # YL on its target, A1 at home: the gate is open
    mon = _feed([(A1_LEAVING, A2_GATE, _ASM_HOME, YL_PLACED),
                 (A1_LEAVING, A2_GO, _ASM_HOME, YL_PLACED)])
    assert mon.metrics()["order_violations"] == 0


def test_order_violation_is_judged_when_the_robot_acts_not_when_it_decides():
    # A2 decides to approach while the gate holds but waits (and then is in HM); by the time
    # it acts (AM, not waiting) YL is placed: no violation.
    waiting = _dec("A2", 1, Phase.APPROACH, waiting=True)
    stopped = _dec("A2", 1, Phase.APPROACH, Mode.HM)
    mon = _feed([(A1_LEAVING, A2_GATE, _ASM_HOME, _ASM_OBJECTS),
                 (A1_LEAVING, waiting, _ASM_HOME, _ASM_OBJECTS),
                 (A1_LEAVING, stopped, _ASM_HOME, _ASM_OBJECTS),
                 (A1_LEAVING, A2_GO, _ASM_HOME, YL_PLACED)])
    assert mon.metrics()["order_violations"] == 0
    # ... and the other way round: decided while the gate was open, acting once it holds
    mon = _feed([(A1_LEAVING, A2_GATE, _ASM_HOME, YL_PLACED),
                 (A1_LEAVING, waiting, _ASM_HOME, YL_PLACED),
                 (A1_LEAVING, A2_GO, _ASM_HOME, _ASM_OBJECTS)])
    assert mon.metrics()["order_violations"] == 1
    assert mon.hazards_json()[0]["time"] == 0.02


# A1's subtask 5 (bar to frame): approach: {until: "c(A2, 3)"}, so r̄^{51} holds A1 in the
# approach until someone other than A1 is at A2's subtask-3 grasp point, bar.right =
# bar + [0.16, 0, 0]. Beginning manipulate before that is a violation.
_BAR = _ASM_OBJECTS["bar"]
_BAR_LEFT = (_BAR[0] - 0.16, _BAR[1], _BAR[2])
_BAR_RIGHT = (_BAR[0] + 0.16, _BAR[1], _BAR[2])


@pytest.mark.parametrize("a2_at,violations", [(_ASM_HOME["A2"], 1), (_BAR_RIGHT, 0)],
                         ids=["A2-home", "A2-at-bar-right"])
def test_order_violation_manipulate_while_the_approach_vector_holds(a2_at, violations):
    tcps = {"A1": _BAR_LEFT, "A2": a2_at}
    a2 = _dec("A2", 3, Phase.APPROACH, waiting=True)
    mon = _feed([(_dec("A1", 5, Phase.APPROACH), a2, tcps, _ASM_OBJECTS),
                 (_dec("A1", 5, Phase.MANIPULATE), a2, tcps, _ASM_OBJECTS)])
    assert mon.metrics()["order_violations"] == violations
    if violations:
        ev = mon.hazards_json()[0]
        assert (ev["robot"], ev["subtask"], ev["phase"]) == ("A1", 5, "manipulate")


def _feed_people(steps) -> HazardMonitor:
    """As :func:`_feed`, with the person inside, their palm and what they hold given per tick:
    (A1's decision, A2's, tcps, objects, palm, held object or None) (a body far from the arms:
    only the order rule is looked at)."""
    mon = HazardMonitor(ASSEMBLY, 0.01)
    t = 0.0
    for d1, d2, tcps, objects, hand, held in steps:
        truth, obs = _asm_tick(t, tcps, objects)
        body = Body(("hand",), (tuple(hand),), (tuple(hand),), (0.01,))
        truth = dataclasses.replace(truth, people=(
            PersonTruth("H", True, lambda body=body: body, tuple(hand), 0.0, held),))
        mon.add(truth, (d1, d2), obs)
        t = round(t + 0.01, 9)
    mon.finish(t)
    return mon


def _feed_with_hand(steps, hand) -> HazardMonitor:
    """As :func:`_feed`, with the person inside, their palm still at ``hand`` (a body far from
    the arms: only the order rule is looked at)."""
    return _feed_people([(*step, hand, None) for step in steps])


@pytest.mark.parametrize("palm,violations", [((-0.20, 0.0, 0.02), 0), ((-0.20, 0.15, 0.02), 1)],
                         ids=["palm-at-the-hold-point", "palm-15-cm-off"])
def test_a_leave_is_a_take_over_only_with_the_palm_where_the_robot_engages(palm, violations):
    """A1 leaves its hold of the bar (S3) while r̄^{32} still holds it (A2 has not pushed YR):
    no violation if a person's palm is at bar.hold, where A1 held it (they hold the bar there
    in A1's place, without a grasp); a violation with the palm 15 cm off it."""
    bar = {**_ASM_OBJECTS, "bar": (0.0, 0.0, 0.01)}
    hold = (-0.20, 0.0, 0.01)
    tcps = {"A1": hold, "A2": _ASM_HOME["A2"]}
    a2 = _dec("A2", 2, Phase.APPROACH, waiting=True)
    mon = _feed_with_hand([(_dec("A1", 3, Phase.MANIPULATE), a2, tcps, bar),
                           (_dec("A1", 3, Phase.LEAVE), a2, tcps, bar)], palm)
    assert mon.metrics()["order_violations"] == violations


# A1 holding the bar down at bar.hold (S3) while A2 has not pushed YR (r̄^{32} holds), and a
# palm at the hold point or 15 cm off it
BAR_DOWN = {**_ASM_OBJECTS, "bar": (0.0, 0.0, 0.01)}
HOLD = (-0.20, 0.0, 0.01)
OFF = (-0.20, 0.15, 0.02)
HOLD_TCPS = {"A1": HOLD, "A2": _ASM_HOME["A2"]}
A2_WAITS = _dec("A2", 2, Phase.APPROACH, waiting=True)
MANIP = _dec("A1", 3, Phase.MANIPULATE)


@pytest.mark.parametrize("at_leave,violations", [("bar", 0), (None, 1)],
                         ids=["holds-it-at-the-leave", "let-go-before-the-leave"])
def test_a_person_who_let_go_has_not_taken_the_manipulation_over(at_leave, violations):
    """A person takes hold of the bar during A1's hold (S3), and holds it still as A1 leaves:
    no violation (they hold it in A1's place). One who let go before A1's leave, their palm
    15 cm off, has left the bar to nobody: a violation (paper-notes N28: an exception for "has
    held it since the manipulation began" was written for packing draw 78 and withdrawn — there
    the person put c1 at its target and let go, and A1 left c1 unheld before A2 fixed it, which
    is what the order check is for)."""
    hand = HOLD if at_leave else OFF
    mon = _feed_people([(MANIP, A2_WAITS, HOLD_TCPS, BAR_DOWN, HOLD, None),
                        (MANIP, A2_WAITS, HOLD_TCPS, BAR_DOWN, HOLD, "bar"),
                        (MANIP, A2_WAITS, HOLD_TCPS, BAR_DOWN, hand, at_leave),
                        (_dec("A1", 3, Phase.LEAVE), A2_WAITS, HOLD_TCPS, BAR_DOWN, hand,
                         at_leave)])
    assert mon.metrics()["order_violations"] == violations


def test_order_violation_on_the_first_tick():
    mon = _feed([(A1_LEAVING, A2_GO, _ASM_HOME, _ASM_OBJECTS)])
    assert mon.metrics()["order_violations"] == 1


def test_order_violations_none_in_the_automatic_assembly():
    r = _run("assembly")
    assert r.success
    assert r.metrics["order_violations"] == 0


# -- min separation ---------------------------------------------------------------------------

def test_min_separation_is_none_when_nobody_enters():
    assert _run("stacking").metrics["min_separation"] is None
    assert _run("assembly").metrics["min_separation"] is None


def test_min_separation_in_a_hand_over():
    # S-e: the person holds O3 out and A1 takes it from the hand
    m = _run("stacking", "S-e").metrics
    assert isinstance(m["min_separation"], float)
    assert m["min_separation"] < 0.7


# --------------------------------------------------------------------------------------------
# 5. mutation check of the contact rule
# --------------------------------------------------------------------------------------------


def test_contact_rule_mutation_check(monkeypatch):
    # The mutation check: with CONTACT_GAP = -1 m no two capsules are ever "in contact"
    # (their radii sum to far less than 1 m), i.e. the contact rule is removed. The same
    # still-hand no_trigger run must then report no contact at all, so the positive test
    # above (>= 1 unsafe contact) fails without the rule: it measures the rule, not something
    # else in the run.
    assert _run("stacking", "still-hand.yaml", "no_trigger").metrics["unsafe_contacts"] >= 1
    monkeypatch.setattr(hazards_mod, "CONTACT_GAP", -1.0)
    spec = find_task("stacking")
    r = run_episode(spec, _scenario("still-hand.yaml"), engine=engine_for(spec, "no_trigger"))
    assert r.metrics["unsafe_contacts"] == 0
    assert r.metrics["human_robot_contacts"] == 0
    assert not [h for h in r.hazards if h["kind"] == "contact"]
    assert r.completed and r.success  # the contacts were that run's only hazard
