"""The fail-safe rule through the Python API (issue 10, reactask.core.presence).

Every case is a function of the engine class, ``case_*(Engine)``, so that
tests/test_failsafe_mutants.py can run the same cases against an engine with one rule removed
and show that each case then fails. The random streams of the property test at the end are the
same kind of check over thousands of streams a task.

A stacking cell, as the issue reproduced it: A1 back in automatic mode beside a tracked, still
hand; then one doubtful input, which must give every robot HM on the tick it arrives.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from startup import clear_start
from reactask.core import (Engine, HumanSpec, Mode, ObjectSpec, Observation, ObservationError,
                           Presence, RobotSpec, SubtaskSpec, TaskSpec)
from reactask.core.presence import JUMP_SLACK
from reactask.specs import find_task

TASKS = ("stacking", "assembly", "packing")
DT = 0.01
HAND = (0.35, 0.35, 0.15)  # where the person's hand rests, away from every object
NAN = math.nan


class Cell:
    """An engine of the stacking task fed by name, with A1 at home and the blocks in place."""

    def __init__(self, engine_cls=Engine, task: str = "stacking") -> None:
        self.spec = find_task(task)
        self.engine = engine_cls(self.spec)
        self.poses = {r.name: r.home for r in self.spec.robots}
        self.poses.update({o.name: o.position for o in self.spec.objects if o.present})
        self.t = clear_start(self.engine, self.poses)

    def tick(self, dt: float = DT, hand=None, humans=None, **kw):
        self.t = round(self.t + dt, 9)
        poses = dict(self.poses)
        if hand is not None:
            poses["H"] = hand
        return self.engine.step(self.engine.observation(self.t, poses, humans=humans, **kw))

    def settle(self, hand=HAND) -> None:
        """The hand in the cell, still, until every robot is back in AM."""
        for _ in range(300):
            if all(d.mode is Mode.AM for d in self.tick(hand=hand).decisions):
                return
        raise AssertionError("a still hand never let the robots resume")


def all_hm(tick) -> bool:
    return all(d.mode is Mode.HM for d in tick.decisions)


def settled(engine_cls=Engine) -> Cell:
    c = Cell(engine_cls)
    c.settle()
    return c


# -- one doubtful input -------------------------------------------------------------------------

def case_person_left_out(E):
    """No pose and no presence for the person: unknown, not absent — for as long as it lasts
    (absent_hold would hide a short one)."""
    c = settled(E)
    for n in range(100):
        t = c.tick()
        assert all_hm(t), (n, t.decisions)
        assert t.decisions[0].reason == "human-unknown"


def case_absent_with_a_pose_at_the_gripper(E):
    """Reported absent, with a pose 2 cm from the gripper: one of the two is wrong — for as
    long as it lasts."""
    c = settled(E)
    a1 = c.poses["A1"]
    for n in range(100):
        t = c.tick(hand=(a1[0] + 0.02, a1[1], a1[2]), humans={"H": "absent"})
        assert all_hm(t), (n, t.decisions)


@pytest.mark.parametrize("stamp", ["nan", "inf", "-inf", "future"])
def case_stamp_of_unknown_age(E, stamp="nan"):
    c = settled(E)
    s = {"nan": NAN, "inf": math.inf, "-inf": -math.inf, "future": c.t + 1.0}[stamp]
    t = c.tick(hand=HAND, stamps={"H": s})
    assert all_hm(t), (stamp, t.decisions)


def case_stale_pose(E):
    c = settled(E)
    t = c.tick(hand=HAND, stamps={"H": c.t - 1.0})
    assert all_hm(t), t.decisions


def case_nan_and_inf_pose(E):
    for bad in ((NAN, 0.3, 0.1), (math.inf, 0.3, 0.1), (0.3, -math.inf, 0.1)):
        c = settled(E)
        t = c.tick(hand=bad)
        assert all_hm(t), (bad, t.decisions)
        # ... because the person is unknown (the motion estimator would also read a NaN as
        # moving, a second line: this names the first)
        assert c.engine.human_views()[0].presence is Presence.UNKNOWN, bad


def case_tracked_absent_flicker(E):
    """Tracked and absent alternate every tick while the hand moves at the gripper: HM on every
    tick, and absent resumes only after absent_hold."""
    c = settled(E)
    a1 = c.poses["A1"]
    for n in range(100):
        if n % 2:
            t = c.tick(humans={"H": "absent"})
        else:
            t = c.tick(hand=(a1[0] + 0.05 + 0.002 * n, a1[1], a1[2]))
        assert all_hm(t), (n, t.decisions)
    last = c.t
    while all_hm(t := c.tick(humans={"H": "absent"})):
        assert c.t - last < 2.0
    assert c.t - last >= c.spec.trigger.absent_hold - 1e-9


def case_gap_between_ticks(E):
    """~10 s without a tick while the hand moves: the speed estimate cannot be trusted."""
    c = settled(E)
    t = c.tick(dt=10.0, hand=(HAND[0] + 0.05, HAND[1], HAND[2]))
    assert all_hm(t), t.decisions


def case_jump(E):
    """A tracked pose that jumps faster than a person can move is a tracker fault: unknown.
    (The robots stop for it in any case: the jump is also a fast motion, which the speed and
    onset rules see; this rule is what names it.)"""
    c = settled(E)
    far = c.spec.trigger.max_human_speed * DT + JUMP_SLACK + 0.05
    t = c.tick(hand=(HAND[0] - far, HAND[1], HAND[2]))
    assert all_hm(t), t.decisions
    assert c.engine.human_views()[0][1:] == (Presence.UNKNOWN, True, "jump")


def _onset_ticks(E, speed: float) -> tuple[int, float]:
    c = settled(E)
    for n in range(1, 2000):
        t = c.tick(hand=(HAND[0] + speed * DT * n, HAND[1], HAND[2]))
        if all_hm(t):
            return n, c.spec.trigger.onset_distance
    raise AssertionError(f"a hand moving at {speed} m/s was never seen")


def case_motion_onset_fast(E):
    """A settled hand that starts at 1 m/s is seen within two ticks of being onset_distance
    from where it settled (the speed estimate alone needs 6-10 ticks)."""
    n, onset = _onset_ticks(E, 1.0)
    assert n <= math.ceil(onset / (1.0 * DT)) + 2, n


def case_motion_onset_slow(E):
    """Below speed_on the speed estimate never sees the hand; the distance does."""
    for speed in (0.06, 0.01):
        n, onset = _onset_ticks(E, speed)
        moved = speed * DT * n
        assert moved <= onset + 2 * speed * DT + 0.002, (speed, moved)


def case_huge_coordinates(E):
    """Coordinates far outside the cell: the person is unknown, an object invalid; nothing
    raises, and later valid input is served as usual."""
    c = settled(E)
    for bad in ((1e200, 0.0, 0.0), (1e154, 1e154, 0.0), (0.3, 0.3, -1e300)):
        t = c.tick(hand=bad)
        assert all_hm(t), (bad, t.decisions)
    c.settle()  # and back to AM once the hand is still again
    c.poses["O1"] = (1e200, 0.0, 0.0)
    t = c.tick(hand=HAND)
    assert t.decisions[0].mode is Mode.HM and t.decisions[0].reason == "pose-invalid"


def _bar_spec() -> TaskSpec:
    return TaskSpec(
        name="bar",
        robots=(RobotSpec("A1", home=(0.0, -0.1, 0.3), subtasks=(
            SubtaskSpec("bar", target=(0.0, 0.3, 0.02), handle="end"),)),),
        objects=(ObjectSpec("bar", (0.0, 0.2, 0.02), handles={"end": (0.2, 0.0, 0.0)},
                            size=(0.44, 0.02, 0.02)),),
        humans=(HumanSpec("H"),),
    )


def case_bad_orientation(E):
    """A NaN or non-unit quaternion makes its entity invalid: the robot that needs it stops
    and never closes its gripper on a NaN grasp point (which every 'reached' test reads as
    reached)."""
    for q in ((NAN, 0.0, 0.0, 0.0), (2.0, 0.0, 0.0, 0.0), (1.0, math.inf, 0.0, 0.0)):
        spec = _bar_spec()
        engine = E(spec)
        # A1 24 cm from the handle: it must not think it has reached it
        poses = {"A1": (0.0, 0.2, 0.02), "bar": (0.0, 0.2, 0.02)}
        t = clear_start(engine, poses)
        for n in range(1, 20):
            tick = engine.step(engine.observation(t + DT * n, poses, humans={"H": "absent"},
                                                  orientations={"bar": q}))
            d = tick.decisions[0]
            assert d.mode is Mode.HM and d.reason == "pose-invalid", (q, d)
            assert not d.grip, (q, d)


# -- malformed input: an ObservationError, and nothing changes -----------------------------------

def _malformed(c: Cell) -> list:
    e = c.engine
    n = len(e.entities)
    good = np.zeros((n, 3))
    bad = [
        lambda t: Observation(t, np.zeros((n, 2))),
        lambda t: Observation(t, np.zeros((n, 3), dtype=object)),
        lambda t: Observation(t, np.full((n, 3), "x")),
        lambda t: Observation(t, np.zeros((n, 3), dtype=complex)),
        lambda t: Observation(t, [[0.0, 0.0, 0.0]] * n),
        lambda t: Observation(t, good, valid=np.ones(n, dtype=int)),
        lambda t: Observation(t, good, valid=np.ones(n + 1, dtype=bool)),
        lambda t: Observation(t, good, orientations=np.zeros((n, 3))),
        lambda t: Observation(t, good, stamps=np.zeros((n, 2))),
        lambda t: Observation(t, good, humans=("absent",)),
        lambda t: Observation(t, good, humans=[Presence.ABSENT]),
        lambda t: Observation(NAN, good),
        lambda t: Observation("1.0", good),
        lambda t: Observation(True, good),
        lambda t: e.step(Observation(t, np.zeros((n + 1, 3)))),
        lambda t: e.step(Observation(t, good, humans=(Presence.ABSENT, Presence.ABSENT))),
        lambda t: e.step(Observation(t, good, humans=())),
        lambda t: e.step(Observation(t - DT, good)),  # time does not increase
        lambda t: e.step("not an observation"),
        lambda t: e.observation(t, {"A1": (0.0, 0.0)}),
        lambda t: e.observation(t, {"A1": "abc"}),
        lambda t: e.observation(t, {"A1": (0.0, 0.0, 10 ** 400)}),
        lambda t: e.observation(t, {"ghost": (0.0, 0.0, 0.0)}),
        lambda t: e.observation(t, {}, humans={"Bob": "absent"}),
        lambda t: e.observation(t, {}, humans={"H": "gone"}),
        lambda t: e.observation(t, {}, orientations={"ghost": (1.0, 0.0, 0.0, 0.0)}),
        lambda t: e.observation(t, {}, orientations={"O1": (1.0, 0.0)}),
        lambda t: e.observation(t, {}, stamps={"H": "x"}),
        lambda t: e.observation(t, [("A1", (0.0, 0.0, 0.0))]),
    ]
    return bad


def case_malformed_input_raises_and_changes_nothing(E):
    c = settled(E)
    twin = E(c.spec)
    for k, make in enumerate(_malformed(c)):
        snap = c.engine.snapshot()
        before = c.engine.state.time
        try:
            obs = make(c.t + DT)
        except ObservationError as err:
            assert str(err), k
        else:
            with pytest.raises(ObservationError):
                c.engine.step(obs)
        assert c.engine.state.time == before, k
        # The next valid tick is exactly what an engine that never saw the bad input gives.
        twin.restore(snap)
        c.t += DT
        obs = c.engine.observation(c.t, dict(c.poses, H=HAND))
        assert c.engine.step(obs) == twin.step(obs), k


CASES = [case_person_left_out, case_absent_with_a_pose_at_the_gripper,
         case_stamp_of_unknown_age, case_stale_pose, case_nan_and_inf_pose,
         case_tracked_absent_flicker, case_gap_between_ticks, case_jump, case_motion_onset_fast,
         case_motion_onset_slow, case_huge_coordinates, case_bad_orientation,
         case_malformed_input_raises_and_changes_nothing]


@pytest.mark.parametrize("case", [c for c in CASES if c is not case_stamp_of_unknown_age],
                         ids=lambda c: c.__name__[5:])
def test_case(case):
    case(Engine)


@pytest.mark.parametrize("stamp", ["nan", "inf", "-inf", "future"])
def test_stamp_of_unknown_age(stamp):
    case_stamp_of_unknown_age(Engine, stamp)


def test_a_person_who_leaves_lets_the_robots_resume_after_absent_hold():
    """The other side of the rule: it must not stop the cell for good."""
    c = settled()
    hold = c.spec.trigger.absent_hold
    last = c.t
    while all_hm(t := c.tick(humans={"H": "absent"})):
        assert c.t - last < hold + 0.05
    assert c.t - last >= hold - 1e-9
    assert t.decisions[0].mode is Mode.AM
    assert [v.presence for v in c.engine.human_views()] == [Presence.ABSENT]


def test_human_views_say_why():
    c = settled()
    assert c.engine.human_views()[0][1:] == (Presence.TRACKED, False, "still")
    c.tick()
    assert c.engine.human_views()[0][1:] == (Presence.UNKNOWN, True, "reported-unknown")
    c.tick(hand=HAND, stamps={"H": NAN})
    assert c.engine.human_views()[0].why == "stamp-unknown"
    c.tick(hand=(9.0, 9.0, 9.0))
    assert c.engine.human_views()[0].why == "out-of-bounds"
    c.tick(hand=HAND, humans={"H": "absent"})
    assert c.engine.human_views()[0].why == "absent-with-pose"
    c.tick(humans={"H": "absent"})
    assert c.engine.human_views()[0].why == "absent-hold"


# -- random streams ---------------------------------------------------------------------------

# What a tick says of the one person. Streams are runs of one kind (a doubtful state usually
# lasts, and a rule hidden by absent_hold or by a still-settling hand shows only in a long run).
KINDS = ("still", "moving", "creep", "absent", "absent-pose", "unknown", "missing", "invalid",
         "nan", "outside", "huge", "bad-quat", "stamp-nan", "stamp-future", "stale", "gap",
         "jump")
_ONCE = ("gap", "jump")  # one tick each
# A still hand (the robots resume beside it) and slow motion from it are drawn more often: the
# onset rule shows only after a long still run followed by a long creep.
_RUN = st.tuples(st.sampled_from(KINDS + ("still",) * 4 + ("creep",) * 3),
                 st.integers(1, 200))
STEP = {"moving": 0.01, "creep": 0.0004}  # m a tick: 1 m/s, and 4 cm/s (below speed_on)


def _stream_ticks(runs, t0: float):
    """(time, kind, hand) per tick: the hand walks to and fro along x around HAND."""
    out = []
    t = t0
    x, direction = HAND[0], 1.0
    y = HAND[1]
    for kind, n in runs:
        for _ in range(1 if kind in _ONCE else n):
            t = round(t + (10.0 if kind == "gap" else DT), 9)
            if kind in STEP:
                if not 0.1 < x + direction * STEP[kind] < 0.6:
                    direction = -direction
                x += direction * STEP[kind]
            elif kind == "jump":
                y = HAND[1] + 0.5 if y == HAND[1] else HAND[1]
            out.append((t, kind, (x, y, HAND[2])))
    return out


def _observation(e: Engine, poses: dict, t: float, kind: str, hand) -> Observation:
    hrow = e.model.index["H"]
    names = e.entities
    pos = np.array([poses.get(nm, (NAN, NAN, NAN)) for nm in names], dtype=float)
    valid = np.array([nm in poses for nm in names])
    stamps = quat = None
    presence = Presence.TRACKED
    pos[hrow] = hand
    valid[hrow] = True
    if kind == "absent":
        presence, valid[hrow] = Presence.ABSENT, False
    elif kind == "absent-pose":
        presence = Presence.ABSENT
    elif kind == "unknown":
        presence = Presence.UNKNOWN
    elif kind == "missing":  # Engine.observation without a word about the person
        return e.observation(t, poses)
    elif kind == "invalid":
        valid[hrow] = False
    elif kind == "nan":
        pos[hrow, 1] = NAN
    elif kind == "outside":
        pos[hrow] = (hand[0] + 30.0, hand[1], hand[2])
    elif kind == "huge":
        pos[hrow] = (1e200, hand[1], hand[2])
    elif kind == "bad-quat":
        quat = np.tile([1.0, 0.0, 0.0, 0.0], (len(names), 1))
        quat[hrow] = (NAN, 0.0, 0.0, 0.0)
    elif kind in ("stamp-nan", "stamp-future", "stale"):
        stamps = np.full(len(names), t)
        stamps[hrow] = {"stamp-nan": NAN, "stamp-future": t + 0.5, "stale": t - 2.0}[kind]
    return Observation(t, pos, valid, humans=(presence,), stamps=stamps, orientations=quat)


class Oracle:
    """Whether a tick's data about the person is doubtful, written from the rule's text
    (reactask.core.presence's docstring, the issue), not from the engine's code."""

    def __init__(self, spec, absent_since: float, t: float) -> None:
        self.p = spec.trigger
        self.absent_since: float | None = absent_since
        self.last_t = t

    def doubtful(self, t: float, kind: str) -> bool:
        gap = t - self.last_t > self.p.max_pose_age
        self.last_t = t
        if kind == "absent" and not gap:
            if self.absent_since is None:
                self.absent_since = t
            return t - self.absent_since < self.p.absent_hold
        self.absent_since = t if kind == "absent" else None
        return kind not in ("still", "moving", "creep")


def _one_stream(runs, task, engine_cls=Engine):
    c = Cell(engine_cls, task)
    oracle = Oracle(c.spec, 0.0, c.t)  # clear_start: absent from t = 0 to c.t
    e = c.engine
    onset = c.spec.trigger.onset_distance
    start = None  # the hand where the current stretch of AM beside a tracked hand began
    for t, kind, hand in _stream_ticks(runs, c.t):
        doubt = oracle.doubtful(t, kind)
        tick = e.step(_observation(e, c.poses, t, kind, hand))
        if doubt:
            assert all_hm(tick), (t, kind, tick.decisions)
        # AM beside a tracked hand only while it stays near where it settled: within
        # onset_distance of it (the mean of three ticks), so within twice that (plus two steps)
        # of where the stretch began.
        if kind in ("still", "moving", "creep") and not all_hm(tick):
            start = start or hand
            assert math.dist(hand, start) <= 2 * onset + 0.021, (t, kind, hand, start)
        else:
            start = None


def check_streams(engine_cls=Engine, examples: int = 1000, tasks=TASKS,
                  shrink: bool = True) -> None:
    """The properties over ``examples`` random streams of 1-6 runs of 1-200 ticks of one kind,
    on the ``tasks`` (the task drawn too), for any engine class (``shrink=False``: stop at the
    first failure, as the mutation tests want)."""

    @settings(max_examples=examples, deadline=None, database=None,
              phases=tuple(Phase) if shrink else (Phase.generate,), derandomize=not shrink,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
    @given(st.lists(_RUN, min_size=1, max_size=6), st.sampled_from(tasks))
    def prop(runs, task):
        _one_stream(runs, task, engine_cls)

    prop()


@pytest.mark.parametrize("task", TASKS)
def test_no_am_decision_on_doubtful_input_over_random_streams(task):
    """200 random streams: every tick with doubtful data about the person gives every robot
    HM, and no robot is in AM beside a tracked hand that has moved away from where it settled."""
    check_streams(examples=200, tasks=(task,))


@pytest.mark.slow
@pytest.mark.parametrize("task", TASKS)
def test_no_am_decision_on_doubtful_input_over_thousands_of_streams(task):
    """The same over 2000 streams a task."""
    check_streams(examples=2000, tasks=(task,))


# -- the array reading of the rows, for large cells ---------------------------------------------

_ODD = st.sampled_from([math.nan, math.inf, -math.inf, 7.0, -7.0])


@settings(max_examples=300, deadline=None)
@given(data=st.data(), n=st.integers(1, 40), with_q=st.booleans(), with_valid=st.booleans(),
       with_stamps=st.booleans())
def test_the_array_rows_read_as_the_list_rows(data, n, with_q, with_valid, with_stamps):
    """row_faults_arrays (numpy, for cells of more than ARRAY_ROWS rows) gives the same rows,
    reasons and order as row_faults over random rows with NaN, ±inf, out-of-bounds points, bad
    quaternions, invalid flags and stamps that are late, unknown or stale."""
    from reactask.core.presence import row_faults, row_faults_arrays

    bounds = ((-1.0, -1.0, -0.5), (1.0, 1.0, 1.5))
    coord = st.one_of(st.floats(-1.2, 1.2), _ODD)
    P = np.array(data.draw(st.lists(st.tuples(coord, coord, coord), min_size=n, max_size=n)),
                 dtype=float)
    Q = valid = stamps = None
    if with_q:
        qs = data.draw(st.lists(st.one_of(
            st.just((1.0, 0.0, 0.0, 0.0)), st.tuples(*[st.floats(-1.1, 1.1)] * 4),
            st.tuples(_ODD, st.just(0.0), st.just(0.0), st.just(0.0))), min_size=n, max_size=n))
        Q = np.array(qs, dtype=float)
    if with_valid:
        valid = np.array(data.draw(st.lists(st.booleans(), min_size=n, max_size=n)), dtype=bool)
    t = 5.0
    if with_stamps:
        stamps = np.array(data.draw(st.lists(st.one_of(st.floats(4.0, 5.2), _ODD),
                                             min_size=n, max_size=n)), dtype=float)
    humans = range(min(1, n), min(3, n))
    want = row_faults(P.tolist(), None if valid is None else valid.tolist(),
                      None if Q is None else Q.tolist(),
                      None if stamps is None else stamps.tolist(), t, bounds, humans, 0.2)
    got = row_faults_arrays(P, valid, Q, stamps, t, bounds, humans, 0.2)
    assert list(got.items()) == list(want.items())


def test_a_large_cell_reads_its_rows_through_the_arrays(monkeypatch):
    """Above ARRAY_ROWS rows the engine reads the rows with numpy: a NaN pose of one of 2 000
    objects makes the subtask that needs it wait, as in a small cell."""
    from reactask.core import engine as engine_mod
    from reactask.core.presence import ARRAY_ROWS

    objects = tuple(ObjectSpec(f"B{i}", (0.3 + 0.0001 * i, 0.1, 0.02)) for i in range(2000))
    spec = TaskSpec(name="big", robots=(RobotSpec("A1", home=(0.0, 0.0, 0.3), subtasks=(
        SubtaskSpec("B0", target=(0.1, 0.1, 0.02)),)),), objects=objects)
    assert len(objects) > ARRAY_ROWS
    used = []
    real = engine_mod.row_faults_arrays
    monkeypatch.setattr(engine_mod, "row_faults_arrays",
                        lambda *a: used.append(1) or real(*a))
    eng = Engine(spec)
    poses = {"A1": (0.0, 0.0, 0.3)}
    poses.update({o.name: o.position for o in objects})
    t = clear_start(eng, poses)
    poses["B0"] = (NAN, NAN, NAN)
    tick = eng.step(eng.observation(round(t + DT, 9), poses))
    assert used and tick.decisions[0].waiting
