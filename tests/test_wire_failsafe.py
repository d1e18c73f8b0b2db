"""The fail-safe rule on the wire (issue 10): a lost or doubtful view of a person stops the
robots.

* The decoder resolves no doubt to "absent": a human the message does not report is unknown
  (tracked when it has a pose entry); a wrong type is refused, never read as truthy; a finite
  coordinate out of range is refused; NaN, a stamp of unknown age, a non-unit quaternion pass
  through for the engine to judge.
* The node refuses a time far ahead while it is fresh (``time-ahead``) and merges several
  publishers so that any report of a person wins.
* The client stops a robot whose decisions stopped coming (``stale-decision``, ``no-decision``),
  shows a lost node, and hands a slow callback the newest decision, not a backlog.

Nodes run on free loopback ports (127.0.0.1 only). Waits are deadlines for something to happen,
except where a test is about latency, and then the bound is loose (this VM stalls for up to
~100 ms). ``test_engine_rule_*`` and ``test_two_publishers_...[same-clock]`` depend on the
engine's own reading of doubtful poses and of absence (reactask.core.presence, issue 10), not
on the wire.
"""

from __future__ import annotations

import dataclasses
import json
import math
import threading
import time
from contextlib import contextmanager

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from reactask.core import HumanSpec, Presence
from reactask.core.engine import Engine
from reactask.core.types import Mode
from reactask.deploy.node import MAX_LEAD, REJECT_REASONS, ReactaskNode, reject_reason
from reactask.deploy.schema import (MAX_COORDINATE, OBSERVATION_SCHEMA, SchemaError,
                                    decode_observation, encode_observation,
                                    encode_observation_of)
from reactask.specs import find_task
from reactask.worlds.kinematic import KinematicWorld
from zenoh_helpers import DEADLINE, eventually, free_port, serve

HAND = [0.0, 0.55, 0.25]  # a hand inside the stacking cell, away from the robot
STOPPED = ("human-moving", "human-unknown")  # the engine's reasons for a person (any version)

SPEC = find_task("stacking")
ENGINE = Engine(SPEC)
H = ENGINE.entities.index("H")


_UNSET = object()


def msg(poses=None, humans=_UNSET, time_=1.0, **extra) -> bytes:
    """A raw observation message (NaN and Infinity written as Python's json does); ``humans``
    left out unless given (None: written as null)."""
    d = {"schema": OBSERVATION_SCHEMA, "time": time_, "poses": poses or {}}
    if humans is not _UNSET:
        d["humans"] = humans
    d.update(extra)
    return json.dumps(d).encode()


def decode(payload: bytes):
    return decode_observation(payload, ENGINE)[0]


def refused(payload: bytes, field: str | None = None) -> SchemaError:
    with pytest.raises(SchemaError) as e:
        decode(payload)
    if field is not None:
        assert e.value.field == field, e.value
    return e.value


ROBOT = {"A1": {"p": [0.0, -0.12, 0.3]}}


# -- the decoder ----------------------------------------------------------------------------------

def test_a_human_left_out_is_unknown_never_absent():
    assert decode(msg(ROBOT)).humans == (Presence.UNKNOWN,)
    assert decode(msg(ROBOT, {})).humans == (Presence.UNKNOWN,)
    assert decode(msg(ROBOT, None)).humans == (Presence.UNKNOWN,)  # null: not given


def test_a_human_with_a_pose_entry_is_tracked_valid_or_not():
    o = decode(msg({**ROBOT, "H": {"p": HAND, "valid": False}}))
    assert o.humans == (Presence.TRACKED,) and not o.valid[H]
    o = decode(msg({**ROBOT, "H": {"p": [float("nan"), 0, 0]}}))
    assert o.humans == (Presence.TRACKED,) and not np.isfinite(o.positions[H]).all()
    o = decode(msg({**ROBOT, "H": {"p": HAND}}))
    assert o.humans == (Presence.TRACKED,) and o.valid[H]


def test_only_an_explicit_absent_is_absent():
    assert decode(msg(ROBOT, {"H": "absent"})).humans == (Presence.ABSENT,)
    # with a pose as well: passed on as said (the engine weighs the pose against it)
    o = decode(msg({**ROBOT, "H": {"p": HAND}}, {"H": "absent"}))
    assert o.humans == (Presence.ABSENT,) and o.valid[H]
    assert decode(msg(ROBOT, {"H": "unknown"})).humans == (Presence.UNKNOWN,)
    assert decode(msg(ROBOT, {"H": "tracked"})).humans == (Presence.TRACKED,)


@pytest.mark.parametrize("value", ["false", "true", "False", 0, 1, 0.0, None, [], {}])
def test_valid_must_be_a_json_boolean(value):
    e = refused(msg({**ROBOT, "H": {"p": HAND, "valid": value}}), "poses.H.valid")
    assert reject_reason(e) == "bad-field"
    e = refused(msg({"A1": {"p": [0, 0, 0.3], "valid": value}}), "poses.A1.valid")
    assert reject_reason(e) == "bad-field"


@pytest.mark.parametrize("value", [None, 1, True, "Tracked", "ABSENT", "", ["absent"]])
def test_a_presence_must_be_one_of_the_three_words(value):
    e = refused(msg(ROBOT, {"H": value}), "humans.H")
    assert reject_reason(e) == "bad-field"


@pytest.mark.parametrize("value", [[], "H", 0, False, True])
def test_humans_must_be_an_object(value):
    e = refused(msg(ROBOT, value), "humans")
    assert reject_reason(e) == "bad-field"


@pytest.mark.parametrize("p", [[1e200, 0, 0], [0, -1e200, 0], [0, 0, 1e300],
                               [MAX_COORDINATE * 1.001, 0, 0], [0, -1001, 0], [2 ** 70, 0, 0]])
@pytest.mark.parametrize("who", ["A1", "H", "O1"])
def test_a_finite_coordinate_out_of_range_is_refused(p, who):
    e = refused(msg({**ROBOT, who: {"p": p}}), f"poses.{who}.p")
    assert reject_reason(e) == "bad-field"
    assert "coordinate out of range" in str(e)


def test_coordinates_within_the_bound_and_non_finite_ones_decode():
    o = decode(msg({"A1": {"p": [MAX_COORDINATE, -MAX_COORDINATE, 999.0]}}))
    assert o.positions[0].tolist() == [1000.0, -1000.0, 999.0]
    for bad in ("NaN", "Infinity", "-Infinity", "1e400"):
        raw = (f'{{"schema": "{OBSERVATION_SCHEMA}", "time": 1, '
               f'"poses": {{"H": {{"p": [{bad}, 0, 0]}}}}}}').encode()
        o = decode(raw)
        assert not math.isfinite(o.positions[H][0])
        assert o.humans == (Presence.TRACKED,)  # a tracked human without a usable pose


def test_quaternions_have_the_same_bound_and_doubtful_ones_pass():
    for q in ([1e200, 0, 0, 0], [0, 0, 0, -1001]):
        e = refused(msg({"O1": {"p": [0, 0, 0], "q": q}}), "poses.O1.q")
        assert "coordinate out of range" in str(e) and reject_reason(e) == "bad-field"
    refused(msg({"O1": {"p": [0, 0, 0], "q": None}}), "poses.O1.q")
    refused(msg({"O1": {"p": [0, 0, 0], "q": [1, 0, 0]}}), "poses.O1.q")
    k = ENGINE.entities.index("O1")
    o = decode(msg({"O1": {"p": [0, 0, 0], "q": [2.0, 0, 0, 0]}}))  # not a unit quaternion
    assert o.orientations[k].tolist() == [2.0, 0, 0, 0]
    raw = (f'{{"schema": "{OBSERVATION_SCHEMA}", "time": 1, '
           f'"poses": {{"O1": {{"p": [0, 0, 0], "q": [NaN, 0, 0, 1]}}}}}}').encode()
    assert math.isnan(decode(raw).orientations[k][0])


@pytest.mark.parametrize("stamp", ["0.9", True, False, None, [0.9], {"t": 0.9}])
def test_a_stamp_must_be_a_number(stamp):
    e = refused(msg({**ROBOT, "H": {"p": HAND, "stamp": stamp}}, {"H": "tracked"}),
                "poses.H.stamp")
    assert reject_reason(e) == "bad-field"


@pytest.mark.parametrize("literal, expect", [("NaN", math.nan), ("Infinity", math.inf),
                                             ("-Infinity", -math.inf), ("5.5", 5.5),
                                             ("1e300", 1e300)])
def test_a_stamp_of_unknown_age_passes_through_unchanged(literal, expect):
    """NaN, infinite, or later than ``time`` (5.5 > 1.0): the engine reads the age as unknown;
    the decoder neither refuses nor repairs it."""
    raw = (f'{{"schema": "{OBSERVATION_SCHEMA}", "time": 1.0, "humans": {{"H": "tracked"}}, '
           f'"poses": {{"A1": {{"p": [0, 0, 0.3]}}, "H": {{"p": {HAND}, "stamp": {literal}}}}}}}'
           ).encode()
    o = decode(raw)
    got = float(o.stamps[H])
    assert (math.isnan(got) and math.isnan(expect)) or got == expect
    assert o.humans == (Presence.TRACKED,) and o.valid[H]


@pytest.mark.parametrize("t", [True, False, "1.0", None, "NaN", float("inf")])
def test_time_must_be_a_finite_number_not_a_boolean(t):
    raw = msg(ROBOT, time_=t) if t != "NaN" else (
        f'{{"schema": "{OBSERVATION_SCHEMA}", "time": NaN, "poses": {{}}}}'.encode())
    e = refused(raw, "time")
    assert reject_reason(e) == "bad-time"


def test_the_encoder_writes_valid_as_a_boolean_and_refuses_anything_else():
    pose = {"p": HAND, "valid": np.bool_(False)}
    d = json.loads(encode_observation(1.0, {"H": pose}))
    assert d["poses"]["H"]["valid"] is False
    assert not decode(encode_observation(1.0, {"H": pose})).valid[H]
    with pytest.raises(SchemaError) as e:
        encode_observation(1.0, {"H": {"p": HAND, "valid": "false"}})
    assert e.value.field == "poses.H.valid"


def test_an_observation_of_unknown_age_or_orientation_is_sent_as_invalid_not_as_fresh():
    """JSON has no NaN: a non-finite stamp or orientation left out alone would read as
    "measured now" / identity. The row is sent invalid instead."""
    e = Engine(SPEC)
    obs = e.observation(1.0, {"A1": [0.0, -0.12, 0.3], "H": HAND}, humans={"H": "tracked"},
                        stamps={"H": math.nan})
    back = decode(encode_observation_of(obs, e.entities, humans=e.model.human_names))
    assert back.humans == (Presence.TRACKED,) and not back.valid[H]
    assert back.valid[0]  # the robot, whose stamp is the tick's, stays valid
    k = e.entities.index("O1")
    q = np.tile([1.0, 0, 0, 0], (len(e.entities), 1))
    q[k] = [math.nan, 0, 0, 0]
    obs = dataclasses.replace(obs, stamps=None, orientations=q)
    back = decode(encode_observation_of(obs, e.entities, humans=e.model.human_names))
    assert not back.valid[k] and back.valid[H]


# -- the decoder: a property ----------------------------------------------------------------------

SPEC2 = dataclasses.replace(SPEC, humans=(HumanSpec("H", start=(0.0, 0.75, 0.25)),
                                          HumanSpec("H2")))
ENGINE2 = Engine(SPEC2)
NAMES2 = list(ENGINE2.entities)
HUMANS2 = list(ENGINE2.model.human_names)

_odd_number = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([1e200, -1e200, MAX_COORDINATE, MAX_COORDINATE + 1, 2 ** 80, -5]),
    st.integers(-10, 10))
_anything = st.one_of(st.none(), st.booleans(), st.integers(-2, 2), st.text(max_size=6),
                      st.sampled_from(["false", "true", "absent", "tracked", "unknown"]),
                      st.lists(st.integers(0, 1), max_size=2))


def _mostly(draw, good, odd):
    """Usually a well-formed value (so that many messages decode), now and then an odd one."""
    return draw(odd) if draw(st.integers(0, 5)) == 0 else draw(good)


@st.composite
def observation_messages(draw):
    t = draw(st.floats(-5.0, 100.0))
    poses = {}
    for name in draw(st.lists(st.sampled_from(NAMES2), unique=True)):
        e: dict = {"p": [_mostly(draw, st.floats(-2.0, 2.0), _odd_number) for _ in range(3)]}
        if draw(st.booleans()):
            e["valid"] = _mostly(draw, st.booleans(), _anything)
        if draw(st.booleans()):
            e["stamp"] = _mostly(draw, st.one_of(
                st.floats(allow_nan=True, allow_infinity=True), st.floats(t, t + 100.0),
                st.floats(t - 1.0, t)), _anything)
        if draw(st.integers(0, 3)) == 0:
            e["q"] = [_mostly(draw, st.floats(-1.0, 1.0), _odd_number) for _ in range(4)]
        poses[name] = e
    m = {"schema": OBSERVATION_SCHEMA, "time": t, "poses": poses}
    how = draw(st.integers(0, 3))
    if how == 1:
        m["humans"] = None
    elif how >= 2:
        m["humans"] = {h: _mostly(draw, st.sampled_from(["tracked", "absent", "unknown"]),
                                  _anything)
                       for h in draw(st.lists(st.sampled_from(HUMANS2), unique=True))}
    return m


@settings(max_examples=400, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(observation_messages())
def test_no_human_decodes_as_absent_unless_the_message_says_absent(m):
    payload = json.dumps(m).encode()  # NaN / Infinity as Python's json writes them
    try:
        obs, _ = decode_observation(payload, ENGINE2)
    except SchemaError as e:
        assert reject_reason(e) in REJECT_REASONS
        return
    said = m.get("humans") or {}
    for h, pr in zip(HUMANS2, obs.humans):
        if pr is Presence.ABSENT:
            assert said.get(h) == "absent", (h, m)
        if h not in said:
            assert pr is (Presence.TRACKED if h in m["poses"] else Presence.UNKNOWN), (h, m)
    for name, e in m["poses"].items():
        k = NAMES2.index(name)
        assert "valid" not in e or isinstance(e["valid"], bool)
        assert obs.valid[k] == e.get("valid", True)
        for x in e["p"]:  # no finite coordinate beyond the bound gets through
            assert not (math.isfinite(x) and abs(x) > MAX_COORDINATE)
        if "stamp" in e:  # any number passes unchanged, NaN / inf / future included
            s = float(obs.stamps[k])
            assert s == e["stamp"] or (math.isnan(s) and math.isnan(e["stamp"]))


# -- over Zenoh: helpers -------------------------------------------------------------------------

@contextmanager
def node_and_client(cell: str, *, max_age: float = 0.2, task=SPEC):
    """An in-process node and a client on a free loopback port."""
    from reactask.deploy.client import RobotClient

    port = free_port()
    with ReactaskNode(task, cell, port=port, max_age=max_age) as node, \
            RobotClient(cell, port=port, agents=["A1"]) as c:
        c.wait_for_node(DEADLINE)
        yield node, c


def scene() -> dict:
    """The stacking cell at rest: the robot and the objects on the table, no person."""
    w = KinematicWorld(SPEC)
    o = w.observe()
    return {n: {"p": o.positions[k].tolist()} for k, n in enumerate(ENGINE.entities)
            if o.valid[k]}


class Stream:
    """Lockstep observations to one node: each is answered before the next is sent."""

    def __init__(self, client, t0: float = 0.0, dt: float = 0.01) -> None:
        self.c, self.t, self.dt, self.seq = client, t0, dt, 0
        self.poses = scene()

    def send(self, poses=None, humans=None, *, wait: bool = True, t: float | None = None):
        self.t = self.t + self.dt if t is None else t
        self.seq += 1
        self.c.publish_raw(msg(poses if poses is not None else self.poses,
                               _UNSET if humans is None else humans, self.t, seq=self.seq))
        return self.c.wait_decisions(self.seq, DEADLINE)["A1"] if wait else None

    def until_am(self, humans=None, poses=None, ticks: int = 300):
        """Absent (or as given) until the engine answers AM (after absent_hold)."""
        for _ in range(ticks):
            d = self.send(poses, humans if humans is not None else {"H": "absent"})
            if d.mode is Mode.AM:
                return d
        pytest.fail("the robot never reached AM")


def with_hand(poses: dict, p=HAND, **fields) -> dict:
    return {**poses, "H": {"p": list(p), **fields}}


# -- over Zenoh: the decoder's rules end to end -------------------------------------------------

@pytest.mark.parametrize("case", ["left-out", "invalid"])
def test_over_zenoh_a_human_left_out_or_sent_invalid_stops_the_robot(case):
    with node_and_client(case) as (node, c):
        s = Stream(c)
        s.until_am()
        if case == "left-out":
            d = s.send(humans={})  # nothing about H at all
        else:
            d = s.send(with_hand(s.poses, valid=False))  # no presence: tracked, invalid pose
        assert d.mode is Mode.HM and d.reason in STOPPED, d
        assert node.status()["rejected"] == 0


def test_over_zenoh_valid_as_a_string_is_refused_and_serving_goes_on():
    with node_and_client("strbool") as (node, c):
        s = Stream(c)
        s.until_am()
        ticks = node.status()["ticks"]
        s.send(with_hand(s.poses, valid="false"), {"H": "tracked"}, wait=False)
        eventually(lambda: node.status()["reasons"].get("bad-field") == 1, "refused")
        assert node.status()["ticks"] == ticks
        assert node.status()["last_rejection"]["detail"].startswith("poses.H.valid")
        d = s.send(humans={"H": "absent"})
        assert d.mode is Mode.AM


@pytest.mark.parametrize("who", ["A1", "H"])
def test_over_zenoh_a_huge_coordinate_is_refused_and_valid_input_is_served(who):
    with node_and_client(f"huge{who}") as (node, c):
        s = Stream(c)
        s.until_am()
        bad = dict(s.poses)
        bad[who] = {"p": [1e200, 0.0, 0.0]}
        s.send(bad, {"H": "tracked"} if who == "H" else {"H": "absent"}, wait=False)
        eventually(lambda: node.status()["reasons"].get("bad-field") == 1, "refused")
        d = s.send(humans={"H": "absent"})
        assert d.mode is Mode.AM
        st_ = node.status()
        assert st_["reasons"] == {"bad-field": 1}  # no engine-error, nothing else
        assert "coordinate out of range" in st_["last_rejection"]["detail"]


# -- over Zenoh: time ------------------------------------------------------------------------------

def test_a_time_far_ahead_is_refused_while_fresh_and_the_real_stream_goes_on():
    with node_and_client("ahead", max_age=1.0) as (node, c):
        s = Stream(c)
        s.until_am()
        t, seq = s.t, s.seq
        # One message from a clock far ahead (saying "absent": a report of a person in a
        # refused message would still count, see the merge).
        s.send(humans={"H": "absent"}, t=t + 1e6, wait=False)
        eventually(lambda: node.status()["reasons"].get("time-ahead") == 1, "time-ahead")
        s.t = t  # the real publisher goes on from where it was
        d = s.send(humans={"H": "absent"})
        assert d.mode is Mode.AM
        st_ = node.status()
        assert st_["reasons"] == {"time-ahead": 1} and st_["restarts"] == 0
        assert st_["last_tick_time"] == pytest.approx(t + s.dt)
        assert all(m.get("seq") != seq + 1 for m in c.messages().values())
        # A step ahead by less than the wall time elapsed plus MAX_LEAD is normal.
        time.sleep(0.3)
        s.send(t=s.t + 0.3 + MAX_LEAD * 0.5, humans={"H": "absent"})
        assert node.status()["reasons"] == {"time-ahead": 1}


def test_a_jump_ahead_once_stale_is_a_new_time_base():
    with node_and_client("jump", max_age=0.2) as (node, c):
        s = Stream(c)
        s.until_am()
        e_time = node.engine.state.time
        eventually(lambda: not node.status()["healthy"], "stale")
        time.sleep(0.1)
        before = time.monotonic()
        s.send(t=s.t + 1e6, humans={"H": "absent"})  # answered: a restarted publisher
        after = time.monotonic()
        st_ = node.status()
        assert st_["restarts"] == 1 and st_["rejected"] == 0
        # the engine's clock went on by the wall time elapsed, not by 1e6 s
        gap = node.engine.state.time - e_time
        assert 0.2 < gap < after - before + 0.3 + 5.0
        s.send(humans={"H": "absent"})  # and the new base is served
        assert node.status()["rejected"] == 0


# -- over Zenoh: several publishers ----------------------------------------------------------------

@pytest.mark.parametrize("lag", [0.0, 100.0], ids=["same-clock", "lagging-clock"])
def test_two_publishers_any_report_of_a_person_wins(lag):
    """One publisher always says "absent", the other reports a moving hand. Once the node has
    heard the hand, no decision it publishes is AM — also when the second publisher's clock lags
    so that every one of its messages is refused (time-not-increasing: the node's merge).

    same-clock is an engine-rule test: both publishers' messages are accepted, and it is the
    engine's absent_hold that keeps the "absent" ticks HM."""
    from reactask.deploy.client import RobotClient

    cell = f"two{int(lag)}"
    got: list[tuple[dict, float]] = []
    with serve("stacking", cell) as served, \
            RobotClient(cell, port=served.port, agents=["A1"]) as a, \
            RobotClient(cell, port=served.port, agents=["A1"]) as b:
        a.on_decision(lambda d, m: got.append((m, time.monotonic())), every=True)
        poses = scene()
        t0 = time.monotonic()
        period = 0.005
        sent_a: dict[int, float] = {}
        b_first = None
        k = 0
        end_a = end_b = None
        while True:
            now = time.monotonic()
            t = now - t0
            if end_b is not None and now > end_b:
                break
            if end_a is None or now < end_a:
                k += 1
                sent_a[k] = time.monotonic()
                a.publish_raw(msg(poses, {"H": "absent"}, t, seq=k))
            if t > 1.5:  # the second publisher joins once the robot is in AM
                if b_first is None:
                    b_first = k
                    end_a = now + 1.0
                    end_b = end_a + 0.2
                hand = [HAND[0] + 0.2 * math.sin(4.0 * t), HAND[1], HAND[2]]
                b.publish_raw(msg(with_hand(poses, hand), {"H": "tracked"}, t + 1e-4 - lag,
                                  seq=1_000_000 + k))
            time.sleep(max(0.0, t0 + (k + 1) * period - time.monotonic()))
        time.sleep(0.5)
        st_ = a.status()
    # before the hand: the robot was in AM (else the test shows nothing)
    before = [m for m, _ in got if isinstance(m.get("seq"), int) and m["seq"] < b_first
              and m["reason"] == ""]
    assert before and before[-1]["mode"] == "AM"
    # after it (2 periods of margin for the two links' order): HM, every one
    start = next(i for i, (m, _) in enumerate(got)
                 if isinstance(m.get("seq"), int) and b_first + 2 <= m["seq"] < 1_000_000)
    after = [m for m, _ in got[start:]]
    assert len(after) > 50
    am = [m for m in after if m["mode"] != "HM"]
    assert not am, am[:3]
    if lag:
        assert st_["reasons"].get("time-not-increasing", 0) > 50
        assert st_["presence_overrides"] > 50


# -- the client ------------------------------------------------------------------------------------

def test_a_client_without_a_node_stops_every_robot_it_knows():
    from reactask.deploy.client import NODE_STOPS, RobotClient

    with RobotClient("nobody", port=free_port(), agents=["A1", "A2"]) as c:
        ds = c.decisions()
        assert set(ds) == {"A1", "A2"}
        for a, d in ds.items():
            assert d.mode is Mode.HM and d.waiting and d.reason == "no-decision"
            assert d.target is None and d.grip is False and d.agent == a
        assert c.node_lost and c.last_decision_age is None
        assert c.max_age == 0.2
        assert "no-decision" in NODE_STOPS and "stale-decision" in NODE_STOPS
    with pytest.raises(ValueError):
        RobotClient("nobody", port=free_port(), max_age=0.0)


def test_the_client_takes_max_age_from_the_node_or_from_its_argument():
    from reactask.deploy.client import RobotClient

    port = free_port()
    node = ReactaskNode(SPEC, "maxage", port=port, max_age=2.0)
    try:
        with RobotClient("maxage", port=port, agents=["A1"]) as c, \
                RobotClient("maxage", port=port, agents=["A1"], max_age=0.1) as mine:
            assert c.max_age == 0.2  # until the node's status says
            c.wait_for_node(DEADLINE)
            mine.wait_for_node(DEADLINE)
            assert c.max_age == 2.0 and mine.max_age == 0.1  # an explicit one wins
            eventually(lambda: "A1" in c.messages() and "A1" in mine.messages(),
                       "the watchdog's stops")
            node.close()  # silence from here
            closed = time.monotonic()
            time.sleep(0.35)
            assert mine.decisions()["A1"].reason == "stale-decision" and mine.node_lost
            if time.monotonic() - closed < 1.5:  # (unless this VM stalled for seconds)
                assert c.decisions()["A1"].reason == "no-observation" and not c.node_lost
    finally:
        node.close()


def test_a_killed_node_turns_every_decision_into_a_stop_within_max_age():
    from reactask.deploy.client import RobotClient

    with serve("stacking", "killed") as served, \
            RobotClient("killed", port=served.port, agents=["A1"]) as c:
        assert c.status()["max_age_s"] == 0.2 and c.max_age == 0.2
        s = Stream(c)
        last = s.until_am()
        stop = threading.Event()

        def keep_publishing():  # the node keeps answering AM until it dies
            while not stop.is_set():
                s.send(humans={"H": "absent"}, wait=False)
                time.sleep(0.01)

        pub = threading.Thread(target=keep_publishing, daemon=True)
        pub.start()
        try:
            time.sleep(0.3)
            d = c.decisions()["A1"]
            assert d.mode is Mode.AM and not c.node_lost, d
            assert c.last_decision_age < 0.2
            served.proc.kill()
            served.proc.wait()
            killed = time.monotonic()
            # 0.1 s for decisions still in flight when it died; the check itself is local
            time.sleep(max(0.0, killed + c.max_age + 0.1 - time.monotonic()))
            d = c.decisions()["A1"]
            assert d.mode is Mode.HM and d.reason == "stale-decision", d
            assert d.target is None and d.waiting and d.grip == last.grip
            assert c.node_lost and c.last_decision_age > c.max_age
        finally:
            stop.set()
            pub.join(5.0)


def test_a_slow_callback_gets_the_newest_decision_not_a_backlog():
    """A callback of 20 ms against 1000 decisions a second: it must see the robot stop within a
    loose 0.25 s of the person appearing (a backlog took seconds), and be called far fewer times
    than decisions came."""
    from reactask.deploy.client import RobotClient

    seen: list[tuple[float, str, int | None, str]] = []

    def slow(d, m):
        seen.append((time.monotonic(), d.mode.value, m.get("seq"), d.reason))
        time.sleep(0.02)

    poses = scene()
    rate, calm, moving = 1000.0, 1.5, 0.5
    n_calm, n = int(rate * calm), int(rate * (calm + moving))
    payloads = []
    for k in range(n):
        t = k / rate
        if k < n_calm:
            payloads.append(msg(poses, {"H": "absent"}, t, seq=k))
        else:
            hand = [HAND[0] + 0.15 * math.sin(6.0 * (t - calm)), HAND[1], HAND[2]]
            payloads.append(msg(with_hand(poses, hand), {"H": "tracked"}, t, seq=k))
    with serve("stacking", "slowcb") as served, \
            RobotClient("slowcb", port=served.port, agents=["A1"]) as c:
        c.on_decision(slow)
        start = time.monotonic() + 0.02
        switched = None
        for k, p in enumerate(payloads):
            delay = start + k / rate - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            if k == n_calm:
                switched = time.monotonic()
            c.publish_raw(p)
        time.sleep(0.5)
        received, calls = c.received, c.callback_calls
    before = [x for x in seen if x[0] < switched]
    assert any(mode == "AM" for _, mode, _, _ in before), "never AM before the person came"
    hm = next((x for x in seen if x[0] >= switched and x[1] == "HM"
               and isinstance(x[2], int) and x[2] >= n_calm), None)
    assert hm is not None, "the callback never saw the robot stop"
    assert hm[0] - switched < 0.25, f"HM reached the callback {hm[0] - switched:.3f} s late"
    assert received > 0.5 * n
    assert calls < received / 5, (calls, received)


# -- engine rule: these depend on the engine's reading of doubtful poses (reactask.core) --------

@pytest.mark.parametrize("doubt", ["nan-stamp", "inf-stamp", "future-stamp",
                                   "absent-with-pose"])
def test_engine_rule_a_doubtful_pose_of_a_still_hand_stops_the_robot(doubt):
    """A still, tracked hand lets the robot work (AM). The same hand with a stamp of unknown age
    (NaN, infinite, later than the tick), or reported absent while its pose is inside the cell,
    is a doubt: HM."""
    with node_and_client(f"doubt-{doubt}") as (node, c):
        s = Stream(c)
        s.until_am(humans={"H": "tracked"}, poses=with_hand(s.poses))
        t = s.t + s.dt
        if doubt == "absent-with-pose":
            d = s.send(with_hand(s.poses), {"H": "absent"})
        else:
            stamp = {"nan-stamp": "NaN", "inf-stamp": "Infinity",
                     "future-stamp": repr(t + 0.2)}[doubt]
            s.t, s.seq = t, s.seq + 1
            poses = json.dumps(with_hand(s.poses, stamp="@")).replace('"@"', stamp)
            c.publish_raw(f'{{"schema": "{OBSERVATION_SCHEMA}", "time": {t!r}, "seq": {s.seq}, '
                          f'"humans": {{"H": "tracked"}}, "poses": {poses}}}')
            d = c.wait_decisions(s.seq, DEADLINE)["A1"]
        assert d.mode is Mode.HM and d.reason in STOPPED, d
        assert node.status()["rejected"] == 0
