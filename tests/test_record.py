"""Logs and live view (reactask.record): MCAP channels, the scene, replay, the CLI, the server."""

from __future__ import annotations

import dataclasses
import json
import shutil
import socket
import struct
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("foxglove")
mcap_reader = pytest.importorskip("mcap.reader")

from mcap.writer import Writer  # noqa: E402

from reactask.core import Engine, EngineOptions  # noqa: E402
from reactask.core.reaction import CoefficientMatrix, builtin_matrix  # noqa: E402
from reactask.deploy.schema import decode_decision, decode_observation  # noqa: E402
from reactask.eval.features import run_with_features  # noqa: E402
from reactask.eval.methods import engine_for  # noqa: E402
from reactask.eval.runner import run_episode  # noqa: E402
from reactask.record import (LiveView, McapRecorder, Recording, replay, spec_from_data,  # noqa: E402
                             spec_to_data)
from reactask.record.specdata import matrix_to_data  # noqa: E402
from reactask.specs import find_scenario, find_task, task_names  # noqa: E402

PER_TICK = ["/reactask/observation", "/reactask/decision/A1", "/reactask/modes",
            "/reactask/monitor", "/reactask/features", "/reactask/scene"]


def read(path: Path) -> dict[str, list]:
    """topic -> [(schema name, schema encoding, message encoding, log_time, data)]."""
    out: dict[str, list] = {}
    with open(path, "rb") as f:
        for schema, channel, m in mcap_reader.make_reader(f).iter_messages(
                log_time_order=False):
            out.setdefault(channel.topic, []).append(
                (schema.name, schema.encoding, channel.message_encoding, m.log_time, m.data))
    return out


@pytest.fixture(scope="module")
def s_c(tmp_path_factory):
    sc = find_scenario("S-c")
    spec = find_task(sc.task)
    path = tmp_path_factory.mktemp("log") / "s-c.mcap"
    with McapRecorder(spec, path, meta={"scenario": "S-c"}) as rec:
        result, feats = run_with_features(spec, sc, on_step=rec.tick)
        assert rec.hazards(result.hazards) == len(result.hazards)
    assert rec.ticks == result.ticks
    return spec, result, feats, path, read(path)


# -- the file -------------------------------------------------------------------------------------

def test_channels_and_message_counts(s_c):
    spec, result, _, _, msgs = s_c
    assert result.completed
    # (S-(c) now runs without a hazard: the hazards channel is tested on a run with some below)
    assert set(msgs) - {"/reactask/hazards"} == set(PER_TICK) | {"/reactask/spec"}
    for topic in PER_TICK:
        assert len(msgs[topic]) == result.ticks, topic
    assert len(msgs["/reactask/spec"]) == 1
    # every hazard of the run, at its time (S-(c): the forearm on the gripper)
    logged = [json.loads(r[4]) for r in msgs.get("/reactask/hazards", [])]
    assert [(h["kind"], h["time"], h["unsafe"]) for h in logged] == [
        (h["kind"], h["time"], h["unsafe"]) for h in result.hazards]
    assert [r[3] for r in msgs.get("/reactask/hazards", [])] == [round(h["time"] * 1e9)
                                                         for h in result.hazards]
    for topic, rows in msgs.items():
        name, enc, menc = rows[0][:3]
        if topic == "/reactask/scene":
            assert (name, enc, menc) == ("foxglove.SceneUpdate", "protobuf", "protobuf")
        else:
            assert (enc, menc) == ("jsonschema", "json") and name.startswith("reactask.")


def test_log_time_is_the_observation_time(s_c):
    _, result, _, _, msgs = s_c
    times = [json.loads(r[4])["time"] for r in msgs["/reactask/observation"]]
    assert times == sorted(times) and len(set(times)) == len(times)
    assert [r[3] for r in msgs["/reactask/observation"]] == [round(t * 1e9) for t in times]
    assert [r[3] for r in msgs["/reactask/scene"]] == [r[3] for r in msgs["/reactask/observation"]]
    assert times[-1] == pytest.approx(result.sim_time)


def test_observations_and_decisions_are_the_wire_format(s_c):
    spec, result, _, _, msgs = s_c
    engine = Engine(spec)
    timeline = []
    for payload, dec in zip((r[4] for r in msgs["/reactask/observation"]),
                            (r[4] for r in msgs["/reactask/decision/A1"])):
        obs, seq = decode_observation(payload, engine)
        d = decode_decision(dec)
        assert d.agent == "A1" and seq is None
        assert json.loads(dec)["time"] == obs.time
        timeline.append((d.subtask, d.phase_label, d.mode.value))
    # the decisions are those of the run: the same sequence of (subtask, phase, mode)
    segs = [(s.subtask, s.phase, s.mode) for s in result.segments("A1")]
    changes = [k for k in range(len(timeline)) if k == 0 or timeline[k] != timeline[k - 1]]
    assert [timeline[k] for k in changes if timeline[k][1] != "idle"] == segs


def test_spec_modes_monitor_and_features(s_c):
    spec, result, feats, _, msgs = s_c
    sm = json.loads(msgs["/reactask/spec"][0][4])
    assert sm["task"] == "stacking" and sm["source"] == spec.source
    assert sm["meta"] == {"scenario": "S-c"} and sm["options"]["trigger"] == "human-aware"
    assert [s["label"] for s in sm["robots"]["A1"]["subtasks"]][:3] == ["blue 1", "blue 2",
                                                                      "yellow 1"]
    assert "name: stacking" in sm["yaml"]
    modes = [json.loads(r[4]) for r in msgs["/reactask/modes"]]
    assert all(m["modes"]["A1"] == m["robots"]["A1"]["mode"] for m in modes)
    modes = [m["robots"]["A1"] for m in modes]
    assert {m["mode"] for m in modes} == {"AM", "HM"}
    assert any(m["state"] == "AM S3 manipulate" for m in modes)
    switches = [s for r in msgs["/reactask/monitor"] for s in json.loads(r[4])["switches"]]
    assert len(switches) == len(result.mode_switches)
    cut = [s for s in switches if s["reason"] == "cut-point"]
    assert cut and cut[0]["features"] == [1, 0, 1, 1] and cut[0]["cut_phase"] == 1
    assert cut[0]["next_subtask"] == 2
    mon = [json.loads(r[4]) for r in msgs["/reactask/monitor"]]
    assert all(len(m["monitor"]["A1"]) == 3 * len(spec.robots[0].subtasks) for m in mon)
    assert any(m["monitor"]["A1"][3 * 2 + 1] == 1 and m["robots"]["A1"]["active"] == 7
               for m in mon)  # S3 manipulate, one-hot
    # λ1..λ3 as the figures' recorder computes them (reactask.eval.features)
    a1 = feats["robots"]["A1"]
    rows = [json.loads(r[4])["robots"]["A1"] for r in msgs["/reactask/features"]]
    for key in ("subtask", "l1", "l2", "l3", "h"):
        assert [row[key] for row in rows] == a1[key], key


# -- the scene --------------------------------------------------------------------------------------

def _pb(buf: bytes):
    """Protobuf wire fields: (number, value); length-delimited values as bytes."""
    i = 0

    def varint():
        nonlocal i
        shift = v = 0
        while True:
            b = buf[i]
            i += 1
            v |= (b & 0x7F) << shift
            shift += 7
            if not b & 0x80:
                return v

    while i < len(buf):
        key = varint()
        num, wt = key >> 3, key & 7
        if wt == 0:
            yield num, varint()
        elif wt == 1:
            yield num, struct.unpack_from("<d", buf, i)[0]
            i += 8
        elif wt == 2:
            n = varint()
            yield num, bytes(buf[i:i + n])
            i += n
        elif wt == 5:
            i += 4
        else:
            raise ValueError(wt)


def scene(payload: bytes) -> dict[str, dict]:
    """SceneUpdate -> {entity id: {"frame", "cubes", "spheres": [[x, y, z], ...]}}."""
    out = {}
    for num, ent in _pb(payload):
        if num != 2:  # entities
            continue
        e = {"frame": None, "cubes": 0, "spheres": []}
        eid = None
        for n, v in _pb(ent):
            if n == 2:
                e["frame"] = v.decode()
            elif n == 3:
                eid = v.decode()
            elif n == 8:
                e["cubes"] += 1
            elif n == 9:
                pose = dict(_pb(v)).get(1, b"")
                pos = dict(_pb(dict(_pb(pose)).get(1, b"")))
                e["spheres"].append([pos.get(k, 0.0) for k in (1, 2, 3)])
        out[eid] = e
    return out


def test_scene_entities(s_c):
    spec, _, _, _, msgs = s_c
    obs = [json.loads(r[4]) for r in msgs["/reactask/observation"]]
    scenes = [scene(r[4]) for r in msgs["/reactask/scene"]]
    first = scenes[0]
    assert {"table", "robot/A1", "target/A1", "object/O1", "object/O2", "object/O3"} <= set(first)
    assert all(e["frame"] == "cell" for e in first.values())
    assert first["table"]["cubes"] == 1 and first["object/O1"]["cubes"] == 1
    # O4 and O5 are not in the cell (present: false, never added in S-c)
    assert not any("object/O4" in s or "object/O5" in s for s in scenes)
    # the end effector is drawn where it was observed
    for k in (0, len(scenes) // 2, len(scenes) - 1):
        assert scenes[k]["robot/A1"]["spheres"][0] == pytest.approx(obs[k]["poses"]["A1"]["p"])
    # the person is drawn only while in the cell
    with_h = [k for k, s in enumerate(scenes) if "human/H" in s]
    assert 0 < len(with_h) < len(scenes)
    assert all(obs[k]["humans"]["H"] != "absent" for k in with_h)
    assert "human/H" not in scenes[0]


# -- replay -------------------------------------------------------------------------------------

def test_replay_of_a_deterministic_run_has_no_differences(s_c):
    spec, result, _, path, _ = s_c
    out = replay(path)
    assert out["ticks"] == result.ticks and out["differences"] == []
    assert out["task"] == "stacking" and out["spec_source"] == spec.source
    assert out["meta"] == {"scenario": "S-c"}


def rewrite(src: Path, dst: Path, edit) -> None:
    """Copy an MCAP file, passing each (topic, index on the topic, data) through ``edit``."""
    with open(src, "rb") as f, open(dst, "wb") as g:
        w = Writer(g)
        w.start(profile="", library="test")
        schemas: dict[int, int] = {}
        channels: dict[int, int] = {}
        counts: dict[str, int] = {}
        for schema, ch, m in mcap_reader.make_reader(f).iter_messages(log_time_order=False):
            if schema.id not in schemas:
                schemas[schema.id] = w.register_schema(schema.name, schema.encoding, schema.data)
            if ch.id not in channels:
                channels[ch.id] = w.register_channel(ch.topic, ch.message_encoding,
                                                     schemas[schema.id])
            n = counts.get(ch.topic, 0)
            counts[ch.topic] = n + 1
            w.add_message(channels[ch.id], m.log_time, edit(ch.topic, n, m.data), m.publish_time)
        w.finish()


def test_a_tampered_decision_is_reported(s_c, tmp_path):
    _, _, _, path, _ = s_c
    bad = tmp_path / "tampered.mcap"

    def edit(topic, n, data):
        if topic == "/reactask/decision/A1" and n == 500:
            d = json.loads(data)
            d["mode"] = "HM" if d["mode"] == "AM" else "AM"
            d["target"] = [x + 1e-6 for x in d["target"]]
            return json.dumps(d).encode()
        return data

    rewrite(path, bad, edit)
    diffs = replay(bad)["differences"]
    assert {(d["tick"], d["agent"], d["field"]) for d in diffs} == {
        (500, "A1", "mode"), (500, "A1", "target")}
    d = next(d for d in diffs if d["field"] == "mode")
    assert d["recorded"] != d["replayed"] and d["time"] == pytest.approx(5.0, abs=0.02)


def test_another_matrix_in_the_log_gives_other_decisions(s_c, tmp_path):
    """The same observations through Ω_H^1 instead of the recorded Ω_H^3: S-c's cut-point
    (f = [1, 0, 1, 1]) goes to manipulate instead of approach."""
    _, _, _, path, _ = s_c
    bad = tmp_path / "omega1.mcap"

    def edit(topic, n, data):
        if topic == "/reactask/spec":
            d = json.loads(data)
            d["spec"]["reaction"] = {"matrix": 1}
            d["reaction"] = matrix_to_data(builtin_matrix(1))
            return json.dumps(d).encode()
        return data

    rewrite(path, bad, edit)
    diffs = replay(bad)["differences"]
    assert diffs and {d["agent"] for d in diffs} == {"A1"}
    assert {"phase", "target"} <= {d["field"] for d in diffs}
    assert all(set(d) == {"tick", "time", "agent", "field", "recorded", "replayed"}
               for d in diffs)


def test_replay_uses_the_recorded_engine_options(tmp_path):
    sc = find_scenario("S-c")
    spec = find_task(sc.task)
    path = tmp_path / "presence.mcap"
    engine = Engine(spec, EngineOptions(trigger="presence", cut_points=False, separation=False))
    with McapRecorder(spec, path) as rec:
        run_episode(spec, sc, engine=engine, max_time=8.0, on_step=rec.tick)
    out = replay(path)
    assert out["options"] == {"collaboration": True, "trigger": "presence",
                              "cut_points": False, "separation": False}
    assert out["differences"] == [] and out["ticks"] == 800


def test_hazards_are_logged_at_their_time(tmp_path):
    """S-(e) with the method as printed: the gripper closes on the handing hand faster than a
    contact may be; every hazard is a message on /reactask/hazards at its time."""
    sc = find_scenario("S-e")
    spec = find_task(sc.task)
    path = tmp_path / "s-e.mcap"
    with McapRecorder(spec, path, meta={"scenario": "S-e"}) as rec:
        result = run_episode(spec, sc, engine=engine_for(spec, "paper"), on_step=rec.tick)
        assert rec.hazards(result.hazards) == len(result.hazards) >= 1
    msgs = read(path)
    logged = [json.loads(r[4]) for r in msgs["/reactask/hazards"]]
    assert [(h["kind"], h["time"], h["unsafe"]) for h in logged] == [
        (h["kind"], h["time"], h["unsafe"]) for h in result.hazards]
    assert [r[3] for r in msgs["/reactask/hazards"]] == [round(h["time"] * 1e9)
                                                         for h in result.hazards]
    assert any(h["kind"] == "contact" and h["unsafe"] for h in logged)


def test_spec_data_round_trips():
    for name in task_names():
        spec = find_task(name)
        again = spec_from_data(json.loads(json.dumps(spec_to_data(spec))),
                               source=spec.source)
        assert again == spec, name
    spec = find_task("stacking")
    table = CoefficientMatrix.from_truth_table("mine", [("1,-,-,-", 2), ("0,-,-,-", 3)])
    for m in (table, builtin_matrix(3, literal=True), builtin_matrix(2, literal=True)):
        s = dataclasses.replace(spec, reaction=m)
        data = json.loads(json.dumps(spec_to_data(s)))
        assert spec_from_data(data, matrix_to_data(m), source=s.source) == s


# -- the CLI ----------------------------------------------------------------------------------

def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "reactask.cli.main", *args],
                          capture_output=True, text=True, timeout=120)


def test_cli_run_mcap_then_replay(tmp_path, s_c):
    f = tmp_path / "run.mcap"
    p = cli("run", "stacking", "--scenario", "S-c", "--mcap", str(f), "--json")
    assert p.returncode == 0, p.stderr  # completed, no hazard
    assert json.loads(p.stdout)["mcap"] == str(f) and f.stat().st_size > 0
    p = cli("replay", str(f), "--json")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["differences"] == [] and out["ticks"] == s_c[1].ticks
    assert out["meta"]["scenario"] == "S-c"
    p = cli("replay", str(f))
    assert p.returncode == 0 and "no differences" in p.stdout
    # a log whose decisions differ: exit 2
    bad = tmp_path / "bad.mcap"
    rewrite(f, bad, lambda topic, n, data: data.replace(b'"grip":false', b'"grip":true')
            if topic == "/reactask/decision/A1" and n == 10 else data)
    p = cli("replay", str(bad), "--json")
    assert p.returncode == 2
    assert [(d["tick"], d["field"]) for d in json.loads(p.stdout)["differences"]] == [
        (10, "grip")]
    # not a log: exit 1, one line
    junk = tmp_path / "junk.mcap"
    junk.write_text("not mcap")
    for target in (junk, tmp_path / "missing.mcap"):
        p = cli("replay", str(target))
        assert p.returncode == 1 and p.stderr.startswith("error:") and "Traceback" not in p.stderr


# -- several recorders, the live view -------------------------------------------------------------

def _step_a_few(spec, *recorders, n: int = 5) -> None:
    from reactask.worlds.kinematic import KinematicWorld

    world = KinematicWorld(spec, None)
    engine = Engine(spec)
    for _ in range(n):
        obs = world.observe()
        tick = engine.step(obs)
        for r in recorders:
            r.tick(obs, tick, engine)
        world.step(tick.decisions)


def test_two_recorders_in_one_process_and_file_plus_server(tmp_path):
    a, b = find_task("stacking"), find_task("packing")
    pa, pb, pc = tmp_path / "a.mcap", tmp_path / "b.mcap", tmp_path / "c.mcap"
    ra, rb = McapRecorder(a, pa), McapRecorder(b, pb)
    both = Recording(a, mcap=pc, port=0)
    try:
        assert both.port and both.port > 0
        _step_a_few(a, ra, both, n=7)
        _step_a_few(b, rb, n=3)
    finally:
        ra.close()
        rb.close()
        both.close()
    ma, mb, mc = read(pa), read(pb), read(pc)
    assert len(ma["/reactask/observation"]) == 7 and len(mb["/reactask/observation"]) == 3
    assert len(mc["/reactask/observation"]) == 7
    assert "/reactask/decision/A2" in mb and "/reactask/decision/A2" not in ma
    assert replay(pa)["differences"] == [] and replay(pb)["differences"] == []
    assert replay(pc)["ticks"] == 7


def test_live_view_serves_on_loopback_and_stops(tmp_path):
    spec = find_task("stacking")
    live = LiveView(spec, port=0)
    port, url = live.port, live.url
    assert port > 0 and url == f"ws://127.0.0.1:{port}"
    try:
        try:
            from websockets.sync.client import connect
        except ImportError:
            connect = None
        if connect is None:
            with socket.create_connection(("127.0.0.1", port), timeout=5):
                pass
            _step_a_few(spec, live)
        else:
            with connect(url, subprotocols=["foxglove.sdk.v1"], open_timeout=5) as ws:
                info = json.loads(ws.recv(timeout=5))
                assert info["op"] == "serverInfo" and "time" in info["capabilities"]
                channels = {}
                while not {"/reactask/spec", "/reactask/decision/A1"} <= set(channels):
                    msg = json.loads(ws.recv(timeout=5))
                    if msg["op"] == "advertise":
                        channels.update({c["topic"]: c["id"] for c in msg["channels"]})
                from reactask.worlds.kinematic import KinematicWorld

                world, engine = KinematicWorld(spec, None), Engine(spec)
                for _ in range(3):  # the spec message goes out at the first tick ...
                    obs = world.observe()
                    tick = engine.step(obs)
                    live.tick(obs, tick, engine)
                    world.step(tick.decisions)
                # ... and again to a client that subscribes to it later
                subs = {1: "/reactask/spec", 2: "/reactask/decision/A1"}
                ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                    {"id": k, "channelId": channels[t]} for k, t in subs.items()]}))
                got: dict[str, list] = {}
                deadline = time.monotonic() + 10
                while len(got) < len(subs) and time.monotonic() < deadline:
                    obs = world.observe()
                    tick = engine.step(obs)
                    live.tick(obs, tick, engine)
                    world.step(tick.decisions)
                    try:
                        while True:
                            m = ws.recv(timeout=0.02)
                            if isinstance(m, bytes) and m[0] == 1:  # message data
                                sub, _log_time = struct.unpack_from("<IQ", m, 1)
                                got.setdefault(subs[sub], []).append(m[13:])
                    except TimeoutError:
                        pass
                assert set(got) == set(subs.values())
                assert json.loads(got["/reactask/spec"][0])["task"] == "stacking"
                assert decode_decision(got["/reactask/decision/A1"][0]).agent == "A1"
    finally:
        live.close()
    live.close()  # idempotent
    # the server stops listening (its shutdown may finish on its own thread: allow 5 s)
    deadline = time.monotonic() + 5.0
    while True:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=1).close()
        except OSError:
            break
        assert time.monotonic() < deadline, f"port {port} still accepts after close()"
        time.sleep(0.05)
    with pytest.raises(RuntimeError):
        _step_a_few(spec, live, n=1)


def test_recorder_refuses_an_unwritable_path(tmp_path):
    with pytest.raises(OSError):
        McapRecorder(find_task("stacking"), tmp_path / "no" / "such" / "dir" / "x.mcap")


def test_replay_of_a_copy_elsewhere_needs_no_spec_file(s_c, tmp_path):
    """The spec travels in the log: a log whose source path is gone still replays."""
    _, result, _, path, _ = s_c
    moved = tmp_path / "elsewhere.mcap"

    def edit(topic, n, data):
        if topic == "/reactask/spec":
            d = json.loads(data)
            d["source"] = "/nonexistent/stacking.yaml"
            return json.dumps(d).encode()
        return data

    rewrite(path, moved, edit)
    out = replay(moved)
    assert out["differences"] == [] and out["ticks"] == result.ticks
    shutil.copy(moved, tmp_path / "copy.mcap")
    assert replay(tmp_path / "copy.mcap")["ticks"] == result.ticks


def test_a_log_whose_writer_died_replays_up_to_its_last_complete_chunk(tmp_path):
    """A recorder killed mid-run (no close, no summary) leaves an unfinished MCAP: replay reads
    it up to the last complete chunk, says so, and finds no differences there."""
    import subprocess
    import sys

    from reactask.record import replay

    log = tmp_path / "crash.mcap"
    script = (
        "import os, sys\n"
        "from reactask.record import McapRecorder\n"
        "from reactask.eval.runner import run_episode\n"
        "from reactask.specs import find_task, find_scenario\n"
        "spec = find_task('stacking'); sc = find_scenario('S-c')\n"
        "rec = McapRecorder(spec, sys.argv[1]); n = [0]\n"
        "def on_step(obs, tick, engine):\n"
        "    rec.tick(obs, tick, engine); n[0] += 1\n"
        "    if n[0] == 1500: os._exit(0)\n"
        "run_episode(spec, sc, on_step=on_step)\n")
    subprocess.run([sys.executable, "-c", script, str(log)], check=True, timeout=120)
    r = replay(log)
    assert r["truncated"] is True
    assert 0 < r["ticks"] < 1500
    assert r["differences"] == []
