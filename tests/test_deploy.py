"""The Zenoh node and its robot-side client (issue 5): behaviour across OS processes on the
loopback. Nothing here asserts a timing; waits are deadlines for something to happen."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from reactask.core.engine import Engine
from reactask.core.types import Mode
from reactask.deploy.client import RobotClient
from reactask.deploy.node import REJECT_REASONS, ReactaskNode, reject_reason
from reactask.deploy.schema import (OBSERVATION_SCHEMA, SchemaError, decision_dict,
                                    decode_observation)
from reactask.deploy.session import DeployError, loopback_config
from zenoh_helpers import DEADLINE, eventually, free_port, serve
from reactask.eval.runner import run_episode
from reactask.specs import find_scenario, find_task
from reactask.worlds.kinematic import KinematicWorld

pytest.importorskip("zenoh")  # the deploy extra

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "kinematic_cell.py"
def observe(client: RobotClient, engine: Engine, obs, seq: int) -> None:
    client.publish(obs, engine.entities, engine.model.human_names, seq=seq)


# -- pieces without a network ------------------------------------------------------------------

def test_default_configs_stay_on_the_loopback_without_multicast():
    node = loopback_config(7447, listen=True)
    assert json.loads(node.get_json("mode")) == "router"
    assert json.loads(node.get_json("listen/endpoints")) == ["tcp/127.0.0.1:7447"]
    assert json.loads(node.get_json("scouting/multicast/enabled")) is False
    client = loopback_config(7447, listen=False)
    assert json.loads(client.get_json("mode")) == "peer"
    assert json.loads(client.get_json("listen/endpoints")) == []
    assert json.loads(client.get_json("connect/endpoints")) == ["tcp/127.0.0.1:7447"]
    assert json.loads(client.get_json("scouting/multicast/enabled")) is False
    with pytest.raises(DeployError):
        loopback_config(0, listen=True)


def test_every_malformed_message_has_a_reason():
    engine = Engine(find_task("stacking"))
    cases = {
        b"\xff\xfe garbage": "not-json",
        b"{not json": "not-json",
        b"[1, 2, 3]": "not-object",
        b'{"schema": "other/1", "time": 1, "poses": {}}': "wrong-schema",
        b'{"schema": "%s", "time": NaN, "poses": {}}': "bad-time",
        b'{"schema": "%s", "time": Infinity, "poses": {}}': "bad-time",
        b'{"schema": "%s", "time": 1' + b"0" * 400 + b', "poses": {}}': "bad-time",
        b'{"schema": "%s", "time": 1, "poses": {"Z9": {"p": [0, 0, 0]}}}': "unknown-entity",
        b'{"schema": "%s", "time": 1, "poses": {}, "humans": {"Q": "absent"}}':
            "unknown-entity",
        b'{"schema": "%s", "time": 1, "poses": {"A1": {"p": [0, 0]}}}': "bad-field",
        b'{"schema": "%s", "time": 1, "poses": {"A1": {"p": [1' + b"0" * 400 + b', 0, 0]}}}':
            "bad-field",
        b'{"schema": "%s", "time": 1, "poses": {}, "humans": {"H": "dancing"}}': "bad-field",
        b"[" * 100_000: "not-json",
        b" " * (1 << 21): "too-large",
    }
    for payload, reason in cases.items():
        payload = payload.replace(b"%s", OBSERVATION_SCHEMA.encode())
        with pytest.raises(SchemaError) as e:
            decode_observation(payload, engine)
        assert reject_reason(e.value) == reason, payload[:80]
        assert reason in REJECT_REASONS


# -- across processes ---------------------------------------------------------------------------

def test_without_observations_every_robot_is_stopped():
    with serve("assembly", "nodata") as s, RobotClient("nodata", port=s.port) as c:
        msgs = eventually(lambda: (m := c.messages()) and len(m) == 2 and m,
                          "a stop for both robots")
        for agent in ("A1", "A2"):
            m = msgs[agent]
            assert m["mode"] == "HM" and m["waiting"] is True
            assert m["reason"] == "no-observation"
            assert m["time"] is None and m["seq"] is None
        st = c.status()
        assert st["healthy"] is False and st["ticks"] == 0 and st["stale_stops"] > 0
        assert st["cell"] == "nodata" and st["task"] == "assembly"
        assert st["robots"] == ["A1", "A2"]
    assert s.final["ticks"] == 0 and s.final["received"] == 0


def _local_decisions(spec, scenario):
    rows = []
    result = run_episode(spec, scenario, on_tick=lambda t, tick: rows.append(
        {"time": t, "decisions": [decision_dict(d, t) for d in tick.decisions]}))
    return rows, result


@pytest.mark.parametrize("scenario", [None, "S-c"])
def test_a_kinematic_episode_through_zenoh_decides_as_a_local_run(tmp_path, scenario):
    spec = find_task("stacking")
    sc = find_scenario(scenario) if scenario else None
    local, result = _local_decisions(spec, sc)
    log = tmp_path / "decisions.jsonl"
    with serve("stacking", "same", "--max-age", "5") as s:
        args = [sys.executable, str(EXAMPLE), "--task", "stacking", "--cell", "same",
                "--port", str(s.port), "--speed", "0", "--decisions", str(log), "--json"]
        if scenario:
            args += ["--scenario", scenario]
        run = subprocess.run(args, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    outcome = json.loads(run.stdout)
    assert outcome["completed"] and outcome["timeouts"] == 0
    remote = [json.loads(line) for line in log.read_text().splitlines()]
    assert len(remote) == len(local) == result.ticks
    assert remote == local  # every decision of every tick, bit for bit
    assert outcome["sim_time"] == round(result.sim_time, 4)
    assert outcome["mode_switches"] == result.to_json()["mode_switches"]
    assert s.final["ticks"] == result.ticks and s.final["rejected"] == 0


def test_silence_stops_the_robots_until_fresh_data_and_old_time_is_refused_while_fresh():
    spec = find_task("stacking")
    engine = Engine(spec)
    world = KinematicWorld(spec)
    with serve("stacking", "quiet", "--max-age", "1.0") as s, \
            RobotClient("quiet", port=s.port, agents=["A1"]) as c:
        seq = 0
        for _ in range(150):  # lockstep, until the robot carries the first block
            obs = world.observe()
            observe(c, engine, obs, seq)
            ds = c.wait_decisions(seq, DEADLINE)
            world.step([ds["A1"]])
            seq += 1
        last = ds["A1"]
        assert last.mode is Mode.AM
        held = tuple(obs.positions[engine.model.index["A1"]])  # the last observed pose
        # Another publisher with an older time base while the cell is served: refused.
        c.publish_observation(0.5, {"A1": world.ee["A1"]}, seq=0)
        eventually(lambda: c.status()["reasons"].get("time-not-increasing") == 1,
                   "the old observation refused")
        assert c.status()["restarts"] == 0
        # Silence: stale stops, holding where the robot last was, the gripper as it was.
        stop = eventually(lambda: (m := c.messages()["A1"])["reason"] == "stale-observation"
                          and m, "a stale-observation stop")
        assert stop["mode"] == "HM" and stop["waiting"] is True
        assert tuple(stop["target"]) == pytest.approx(held, abs=1e-9)
        assert stop["grip"] == last.grip
        assert stop["seq"] == seq - 1
        st = c.status()
        assert st["healthy"] is False and st["stale_stops"] > 0
        # Fresh data again: the engine decides again.
        obs = world.observe()
        observe(c, engine, obs, seq)
        ds = c.wait_decisions(seq, DEADLINE)
        assert ds["A1"].reason not in ("stale-observation", "no-observation")
        assert c.messages()["A1"]["time"] == obs.time
        # A restarted publisher (time from 0) once the node is stale: a new time base.
        eventually(lambda: c.messages()["A1"]["reason"] == "stale-observation",
                   "stale again")
        seq += 1
        c.publish_observation(0.0, {"A1": world.ee["A1"], **{
            o: p for o, p in world.object_positions().items() if p is not None}}, seq=seq)
        ds = c.wait_decisions(seq, DEADLINE)
        assert c.messages()["A1"]["time"] == 0.0
        assert c.status()["restarts"] == 1
    assert s.final["restarts"] == 1 and s.final["reasons"] == {"time-not-increasing": 1}


def test_a_killed_and_restarted_publisher_is_picked_up():
    with serve("stacking", "restart") as s, RobotClient("restart", port=s.port) as c:
        first = subprocess.Popen([sys.executable, str(EXAMPLE), "--task", "stacking",
                                  "--cell", "restart", "--port", str(s.port), "--speed", "1"],
                                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            eventually(lambda: c.status()["ticks"] >= 100, "the first publisher served")
        finally:
            first.kill()
            first.wait()
        before = c.status()["ticks"]
        second = subprocess.run([sys.executable, str(EXAMPLE), "--task", "stacking",
                                 "--cell", "restart", "--port", str(s.port), "--speed", "0",
                                 "--json"], capture_output=True, text=True, timeout=300)
        assert second.returncode == 0, second.stderr
        outcome = json.loads(second.stdout)
        assert outcome["completed"]  # the new publisher's episode ran to the end
        st = c.status()
        assert st["restarts"] == 1
        # Every observation of the new publisher was answered, except perhaps its very first:
        # should the node read the killed publisher's last messages late, it still looks fresh
        # when the first new one comes, refuses it (its time goes back), and takes the next,
        # once stale, as the restart. That costs the publisher one tick's timeout.
        assert outcome["timeouts"] <= 1, st["last_rejection"]
        assert st["rejected"] == outcome["timeouts"], st["last_rejection"]
        assert st["ticks"] >= before + outcome["ticks"] - outcome["timeouts"]


def _flood():
    """(payload, reason) pairs: 10 000 messages that must all be refused."""
    sch = OBSERVATION_SCHEMA
    ok_pose = '"A1": {"p": [0.1, 0.2, 0.3]}'
    kinds = [
        (lambda i: os.urandom(32) + b"\xff", "not-json"),
        (lambda i: b"{\"schema\": " + str(i).encode(), "not-json"),
        (lambda i: json.dumps([i, i]).encode(), "not-object"),
        (lambda i: json.dumps({"schema": "reactask.observation/2", "time": i,
                               "poses": {}}).encode(), "wrong-schema"),
        (lambda i: f'{{"schema": "{sch}", "time": NaN, "poses": {{{ok_pose}}}}}'.encode(),
         "bad-time"),
        (lambda i: f'{{"schema": "{sch}", "time": -Infinity, "poses": {{}}}}'.encode(),
         "bad-time"),
        (lambda i: json.dumps({"schema": sch, "time": 10 ** 400, "poses": {}}).encode(),
         "bad-time"),
        (lambda i: json.dumps({"schema": sch, "time": 1e9 + i, "poses": {
            f"X{i}": {"p": [0, 0, 0]}}}).encode(), "unknown-entity"),
        (lambda i: json.dumps({"schema": sch, "time": 1e9 + i, "poses": {
            "A1": {"p": [0, "x", 0]}}}).encode(), "bad-field"),
        (lambda i: json.dumps({"schema": sch, "time": 1e9 + i, "poses": {
            "A1": {"p": [10 ** 400, 0, 0]}}}).encode(), "bad-field"),
        (lambda i: json.dumps({"schema": sch, "time": 1e9 + i, "seq": "one",
                               "poses": {}}).encode(), "bad-field"),
        # the time of the one observation accepted so far: never a publisher restart (and
        # "absent": a refused message that reports a person would hold the robots for
        # trigger.absent_hold by design, see test_wire_failsafe)
        (lambda i: json.dumps({"schema": sch, "time": 0.0, "poses": {
            "A1": {"p": [0, 0, 0]}}, "humans": {"H": "absent"}}).encode(),
         "time-not-increasing"),
    ]
    out = []
    for i in range(9_990):
        make, reason = kinds[i % len(kinds)]
        out.append((make(i), reason))
    out += [(b"[" * 50_000, "not-json")] * 7
    out += [(b'{"pad": "' + b"x" * (1 << 20) + b'"}', "too-large")] * 3
    return out


def test_a_flood_of_malformed_messages_is_counted_and_changes_nothing():
    spec = find_task("stacking")
    engine = Engine(spec)
    flood = _flood()
    assert len(flood) == 10_000
    expected: dict[str, int] = {}
    for _, reason in flood:
        expected[reason] = expected.get(reason, 0) + 1
    with serve("stacking", "flood") as s, \
            RobotClient("flood", port=s.port, agents=["A1"], block=True) as c:
        world = KinematicWorld(spec)
        local = Engine(spec)  # the same engine, without the flood
        obs = world.observe()
        local.step(obs)
        observe(c, engine, obs, 0)
        c.wait_decisions(0, DEADLINE)
        for payload, _ in flood:
            c.publish_raw(payload)
        st = eventually(lambda: (st := c.status())["received"] == 10_001 and st,
                        "every message received")
        assert st["reasons"] == expected
        assert st["rejected"] == 10_000 and st["ticks"] == 1
        # Still serving, with the engine where it was.
        world.step([c.decisions()["A1"]])
        obs = world.observe()
        observe(c, engine, obs, 1)
        d = c.wait_decisions(1, DEADLINE)["A1"]
        assert d == local.step(obs).decisions[0]
        # A NaN pose is not refused: the engine itself stops the robot (pose-invalid). (Its
        # time follows the last one: a time seconds ahead of a fresh node is refused.)
        c.publish_raw(f'{{"schema": "{OBSERVATION_SCHEMA}", "time": {obs.time + 0.01!r}, '
                      f'"seq": 2, "poses": {{"A1": {{"p": [NaN, 0, 0]}}}}}}')
        d = c.wait_decisions(2, DEADLINE)["A1"]
        assert d.mode is Mode.HM and d.reason == "pose-invalid"
    assert s.final["rejected"] == 10_000 and s.final["ticks"] == 3


def test_two_cells_on_one_network_do_not_cross_talk(tmp_path):
    p1, p2 = free_port(), free_port()
    cfg = tmp_path / "cell-b.json5"
    cfg.write_text("{\n  // a second router on the same loopback network, linked to the first\n"
                   '  mode: "router",\n'
                   f'  listen: {{ endpoints: ["tcp/127.0.0.1:{p2}"] }},\n'
                   f'  connect: {{ endpoints: ["tcp/127.0.0.1:{p1}"] }},\n'
                   "  scouting: { multicast: { enabled: false } },\n}\n")
    stacking, assembly = find_task("stacking"), find_task("assembly")
    with serve("stacking", "ca", port=p1) as a, \
            serve("assembly", "cb", "--config", str(cfg), port=p2) as b:
        # Both clients reach the network through the first node only.
        with RobotClient("ca", port=p1, agents=["A1"]) as ca, \
                RobotClient("cb", port=p1, agents=["A1", "A2"]) as cb:
            eventually(lambda: _answers(cb), "cell cb reachable through the first node")
            ea, eb = Engine(stacking), Engine(assembly)
            wa, wb = KinematicWorld(stacking), KinematicWorld(assembly)
            for seq in range(20):
                observe(ca, ea, wa.observe(), seq)
                observe(cb, eb, wb.observe(), seq)
                da = ca.wait_decisions(seq, DEADLINE)
                db = cb.wait_decisions(seq, DEADLINE)
                wa.step([da["A1"]])
                wb.step([db["A1"], db["A2"]])
            assert set(ca.decisions()) == {"A1"} and set(cb.decisions()) == {"A1", "A2"}
            sa, sb = ca.status(), cb.status()
            assert (sa["cell"], sa["task"], sa["ticks"], sa["received"]) == ("ca", "stacking",
                                                                             20, 20)
            assert (sb["cell"], sb["task"], sb["ticks"], sb["received"]) == ("cb", "assembly",
                                                                             20, 20)
    assert a.final["received"] == 20 and b.final["received"] == 20


def _answers(client: RobotClient) -> bool:
    try:
        client.status(0.5)
        return True
    except TimeoutError:
        return False


def test_a_failing_recorder_is_counted_and_never_stops_the_node():
    class Failing:
        closed = False

        def tick(self, obs, tick, engine):
            raise RuntimeError("disk full")

        def close(self):
            self.closed = True

    spec = find_task("stacking")
    rec = Failing()
    port = free_port()
    with ReactaskNode(spec, "rec", port=port, recorders=[rec]) as node, \
            RobotClient("rec", port=port, agents=["A1"]) as c:
        c.wait_for_node(DEADLINE)
        world = KinematicWorld(spec)
        for seq in range(5):
            observe(c, node.engine, world.observe(), seq)
            world.step([c.wait_decisions(seq, DEADLINE)["A1"]])
        st = c.status()
        assert st["ticks"] == 5 and st["recorder_errors"] == 5
    assert rec.closed


def test_serve_reports_bad_input_in_one_line():
    run = subprocess.run([sys.executable, "-m", "reactask.cli.main", "serve", "stacking",
                          "--cell", "a/b", "--duration", "1"], capture_output=True, text=True,
                         timeout=60)
    assert run.returncode == 1 and "cell name" in run.stderr and "Traceback" not in run.stderr
    port = free_port()
    with serve("stacking", "busy", port=port):
        run = subprocess.run([sys.executable, "-m", "reactask.cli.main", "serve", "stacking",
                              "--cell", "other", "--port", str(port), "--duration", "1"],
                             capture_output=True, text=True, timeout=60)
    assert run.returncode == 1 and "Traceback" not in run.stderr
    assert f"127.0.0.1:{port}" in run.stderr


def test_deploy_bench_returns_its_figures():
    from reactask.eval.bench import deploy_bench, format_bench

    r = deploy_bench(rate_hz=200.0, duration=1.0)
    assert r["sent"] == 200 and r["received"] + r["drops"] == r["sent"]
    assert r["received"] > 0 and r["robots"] == ["A1", "A2"]
    assert 0 < r["p50_ms"] <= r["p99_ms"] <= r["max_ms"] and math.isfinite(r["p99_ms"])
    assert r["node"]["rejected"] == 0
    assert "Zenoh round trip" in format_bench({"deploy": r})


def test_an_observation_sent_whole_keeps_a_poseless_human_tracked_not_absent():
    """encode_observation_of writes every human's presence: a tracked human whose pose is not
    finite must reach the node as tracked-without-pose (the engine stops for it, "unknown"),
    never as absent (the engine would carry on)."""
    import numpy as np

    from reactask.core import Engine, Presence
    from reactask.deploy.schema import decode_observation, encode_observation_of
    from reactask.specs import find_task

    engine = Engine(find_task("stacking"))
    obs = engine.observation(0.01, {"A1": [0.1, 0.2, 0.3], "O1": [0, 0, 0.02]})
    pos = obs.positions.copy()
    pos[engine.entities.index("H")] = np.nan
    from reactask.core import Observation

    bare = Observation(0.01, pos)  # humans=None: every human tracked
    back, _ = decode_observation(
        encode_observation_of(bare, engine.entities, humans=engine.model.human_names), engine)
    assert back.humans == (Presence.TRACKED,)
    d = engine.step(back).decisions[0]
    # "human-unknown" once the engine's presence rule (issue 10) names the doubt apart
    assert d.mode is Mode.HM and d.reason in ("human-moving", "human-unknown")
