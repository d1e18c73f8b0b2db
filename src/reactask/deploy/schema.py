"""The wire format between a reactask node and a cell, version 1 (JSON, UTF-8).

Everything that crosses a process boundary — Zenoh payloads, MCAP messages, a replayed log —
uses these encoders and decoders, so a recording can be replayed through the very code that
served it. A message that does not fit raises :class:`SchemaError` with the field that is wrong;
the node counts and drops such messages, it never stops for one.

Observation (``reactask/<cell>/observation``)::

    {"schema": "reactask.observation/1",
     "time": 12.34,                      # seconds, strictly increasing
     "seq": 1021,                        # optional, publisher's counter (for drop counts)
     "poses": {"A1": {"p": [x, y, z]},   # metres, the cell frame; every robot's end effector,
               "H":  {"p": [...], "stamp": 12.31},   # humans (stamp: when measured),
               "O2": {"p": [...], "q": [w, x, y, z], "valid": true}},   # and objects
     "humans": {"H": "tracked"}}         # optional: tracked / absent / unknown per human

An entity missing from ``poses`` is invalid this tick (a robot: the node stops it; an object
declared ``present: false``: not yet added); a human missing from ``poses`` and ``humans`` is
absent.

Decision (``reactask/<cell>/decision/<agent>``), one per robot per observation::

    {"schema": "reactask.decision/1", "agent": "A1", "time": 12.34, "seq": 1021,
     "mode": "AM", "subtask": 2, "phase": "approach", "label": "approach", "waiting": false,
     "target": [x, y, z], "grip": false, "reason": "", "withdraw": false}

``phase`` is approach / manipulate / leave or null (idle); ``label`` is what a timeline shows
(also "wait" and "idle"); ``target`` may be null only when the robot is idle with no home.
"""

from __future__ import annotations

import json
import math
from typing import Any, Mapping

import numpy as np

from ..core.engine import Engine
from ..core.types import Decision, Mode, ModeSwitch, Observation, Phase, Presence

OBSERVATION_SCHEMA = "reactask.observation/1"
DECISION_SCHEMA = "reactask.decision/1"
MODES_SCHEMA = "reactask.modes/1"
MONITOR_SCHEMA = "reactask.monitor/1"
MAX_MESSAGE_BYTES = 1 << 20


class SchemaError(ValueError):
    """A message that does not fit the schema; ``field`` names where."""

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        self.message = message
        super().__init__(f"{field}: {message}" if field else message)


def _vec(v: Any, n: int, field: str) -> list[float]:
    if not isinstance(v, (list, tuple)) or len(v) != n:
        raise SchemaError(field, f"expected {n} numbers")
    out = []
    for x in v:
        if isinstance(x, bool) or not isinstance(x, (int, float)):
            raise SchemaError(field, f"expected {n} numbers, got {x!r}")
        try:
            out.append(float(x))
        except OverflowError:  # an integer too large for a float
            raise SchemaError(field, "number out of range") from None
    return out


def _finite(x: int | float) -> bool:
    try:
        return math.isfinite(x)
    except OverflowError:  # an integer too large for a float
        return False


def _load(payload: bytes | bytearray | memoryview | str) -> Any:
    if isinstance(payload, str):
        text = payload
    else:
        raw = bytes(payload)
        if len(raw) > MAX_MESSAGE_BYTES:
            raise SchemaError("", f"message of {len(raw)} bytes is larger than "
                                  f"{MAX_MESSAGE_BYTES}")
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError:
            raise SchemaError("", "not UTF-8") from None
    try:
        return json.loads(text)
    except (ValueError, RecursionError) as e:  # JSONDecodeError, or an int of > 4300 digits
        raise SchemaError("", f"not JSON: {e}") from None


def encode_observation(time: float, poses: Mapping[str, Mapping[str, Any] | Any], *,
                       humans: Mapping[str, str | Presence] | None = None,
                       seq: int | None = None) -> bytes:
    """An observation message. ``poses`` maps a name to ``{"p": [...], "q"?, "stamp"?,
    "valid"?}`` or directly to a position."""
    out_poses: dict[str, Any] = {}
    for name, v in poses.items():
        if isinstance(v, Mapping):
            d = {"p": [float(x) for x in v["p"]]}
            if v.get("q") is not None:
                d["q"] = [float(x) for x in v["q"]]
            if v.get("stamp") is not None:
                d["stamp"] = float(v["stamp"])
            if v.get("valid") is not None:
                d["valid"] = bool(v["valid"])
        else:
            d = {"p": [float(x) for x in v]}
        out_poses[name] = d
    msg: dict[str, Any] = {"schema": OBSERVATION_SCHEMA, "time": float(time), "poses": out_poses}
    if seq is not None:
        msg["seq"] = int(seq)
    if humans:
        msg["humans"] = {h: (p.value if isinstance(p, Presence) else str(p))
                         for h, p in humans.items()}
    return json.dumps(msg, separators=(",", ":"), allow_nan=False).encode()


def decode_observation(payload: bytes | str, engine: Engine) -> tuple[Observation, int | None]:
    """Parse and validate an observation message for ``engine``'s task: the Observation the
    engine steps on, and the publisher's ``seq`` (None when absent)."""
    d = _load(payload)
    if not isinstance(d, dict):
        raise SchemaError("", "expected a JSON object")
    if d.get("schema") != OBSERVATION_SCHEMA:
        raise SchemaError("schema", f"expected {OBSERVATION_SCHEMA!r}, got {d.get('schema')!r}")
    t = d.get("time")
    if isinstance(t, bool) or not isinstance(t, (int, float)) or not _finite(t):
        raise SchemaError("time", "expected a finite number of seconds")
    seq = d.get("seq")
    if seq is not None and (isinstance(seq, bool) or not isinstance(seq, int)):
        raise SchemaError("seq", "expected an integer")
    poses = d.get("poses")
    if not isinstance(poses, dict):
        raise SchemaError("poses", "expected an object of name -> {p, q?, stamp?, valid?}")
    index = engine.model.index
    names = engine.entities
    n = len(names)
    pos = np.full((n, 3), np.nan)
    valid = np.zeros(n, dtype=bool)
    quat = None
    stamps = None
    for name, v in poses.items():
        k = index.get(name)
        if k is None or k >= n:
            raise SchemaError(f"poses.{name}", f"no entity {name!r} in this task")
        if not isinstance(v, dict) or "p" not in v:
            raise SchemaError(f"poses.{name}", "expected {p: [x, y, z], q?, stamp?, valid?}")
        pos[k] = _vec(v["p"], 3, f"poses.{name}.p")
        valid[k] = bool(v.get("valid", True))
        if v.get("q") is not None:
            if quat is None:
                quat = np.tile(np.array([1.0, 0.0, 0.0, 0.0]), (n, 1))
            quat[k] = _vec(v["q"], 4, f"poses.{name}.q")
        if v.get("stamp") is not None:
            if stamps is None:
                stamps = np.full(n, float(t))
            stamps[k] = _vec([v["stamp"]], 1, f"poses.{name}.stamp")[0]
    hum = d.get("humans") or {}
    if not isinstance(hum, dict):
        raise SchemaError("humans", "expected an object of human -> tracked/absent/unknown")
    presence = []
    for h in engine.model.human_names:
        p = hum.get(h)
        if p is None:
            presence.append(Presence.TRACKED if valid[index[h]] else Presence.ABSENT)
            continue
        try:
            presence.append(Presence(p))
        except ValueError:
            raise SchemaError(f"humans.{h}", "expected tracked, absent or unknown") from None
    extra = set(hum) - set(engine.model.human_names)
    if extra:
        raise SchemaError(f"humans.{sorted(extra)[0]}", "no such human in this task")
    obs = Observation(time=float(t), positions=pos, valid=valid, orientations=quat,
                      humans=tuple(presence), stamps=stamps)
    return obs, seq


def decision_dict(d: Decision, time: float, seq: int | None = None) -> dict[str, Any]:
    return {"schema": DECISION_SCHEMA, "agent": d.agent, "time": time, "seq": seq,
            "mode": d.mode.value, "subtask": d.subtask,
            "phase": d.phase.label if d.phase is not None else None, "label": d.phase_label,
            "waiting": d.waiting,
            "target": list(d.target) if d.target is not None else None, "grip": d.grip,
            "reason": d.reason, "withdraw": d.withdraw}


def encode_decision(d: Decision, time: float, seq: int | None = None) -> bytes:
    return json.dumps(decision_dict(d, time, seq), separators=(",", ":")).encode()


def decode_decision(payload: bytes | str) -> Decision:
    """A decision message back into a :class:`Decision` (for robot-side clients)."""
    return decision_from_dict(_load(payload))


def decision_from_dict(d: Any) -> Decision:
    """:func:`decode_decision` for a message already parsed from JSON."""
    if not isinstance(d, dict) or d.get("schema") != DECISION_SCHEMA:
        raise SchemaError("schema", f"expected {DECISION_SCHEMA!r}")
    try:
        phase = Phase[d["phase"].upper()] if d.get("phase") else None
        target = tuple(_vec(d["target"], 3, "target")) if d.get("target") is not None else None
        return Decision(str(d["agent"]), Mode(d["mode"]), d.get("subtask"), phase,
                        bool(d["waiting"]), target, bool(d["grip"]), str(d.get("reason", "")),
                        bool(d.get("withdraw", False)))
    except (KeyError, ValueError, TypeError, AttributeError) as e:
        raise SchemaError("", f"malformed decision: {e}") from None


def stop_decision(agent: str, target: Any, grip: bool, reason: str) -> Decision:
    """The human-aware stop a node sends when it cannot trust its input (stale or no data)."""
    t = tuple(float(x) for x in target) if target is not None else None
    return Decision(agent, Mode.HM, None, None, True, t, grip, reason)


# -- helpers shared by the node, its clients and recorders ---------------------------------------

def observation_poses(obs: Observation, entities: list[str]) -> dict[str, dict[str, Any]]:
    """``poses`` of an observation message for an :class:`Observation` whose rows follow
    ``entities`` (``Engine.entities``): decoding the message gives the engine the same tick.
    A row that is not finite is left out (it is invalid either way); an invalid finite row is
    sent with ``valid: false``; a non-finite orientation or stamp is left out."""
    pos = obs.positions.tolist()
    valid = obs.valid.tolist() if obs.valid is not None else None
    quat = obs.orientations.tolist() if obs.orientations is not None else None
    stamps = obs.stamps.tolist() if obs.stamps is not None else None
    out: dict[str, dict[str, Any]] = {}
    for k, name in enumerate(entities):
        p = pos[k]
        if not all(math.isfinite(x) for x in p):
            continue
        d: dict[str, Any] = {"p": p}
        if valid is not None and not valid[k]:
            d["valid"] = False
        if quat is not None and all(math.isfinite(x) for x in quat[k]):
            d["q"] = quat[k]
        if stamps is not None and math.isfinite(stamps[k]) and stamps[k] != obs.time:
            d["stamp"] = stamps[k]
        out[name] = d
    return out


def encode_observation_of(obs: Observation, entities: list[str], *,
                          humans: list[str] | None = None, seq: int | None = None) -> bytes:
    """An observation message for an :class:`Observation` (see :func:`observation_poses`);
    ``humans`` names the presences of ``obs.humans`` (``TaskModel.human_names``).

    Every named human's presence is written, TRACKED when ``obs.humans`` is None: left out, a
    human whose row is not finite would decode as absent, where the engine reads a tracked
    human without a pose as unknown, i.e. moving."""
    presence = None
    if humans is not None:
        pres = obs.humans if obs.humans is not None else (Presence.TRACKED,) * len(humans)
        presence = dict(zip(humans, pres))
    return encode_observation(obs.time, observation_poses(obs, entities), humans=presence,
                              seq=seq)


def switch_dict(s: ModeSwitch, time: float | None = None) -> dict[str, Any]:
    """A mode switch as JSON (``time``: the publisher's time of the tick, when given)."""
    return {"agent": s.agent, "time": s.time if time is None else time, "to": s.to.value,
            "reason": s.reason,
            "features": list(s.features) if s.features is not None else None,
            "omega_h": list(s.omega_h) if s.omega_h is not None else None,
            "cut_subtask": s.cut_subtask, "cut_phase": s.cut_phase,
            "next_subtask": s.next_subtask}


def switch_from_dict(d: Mapping[str, Any]) -> ModeSwitch:
    """:func:`switch_dict` back into a :class:`ModeSwitch`."""
    try:
        return ModeSwitch(str(d["agent"]), float(d["time"]), Mode(d["to"]), str(d["reason"]),
                          tuple(d["features"]) if d.get("features") is not None else None,
                          tuple(d["omega_h"]) if d.get("omega_h") is not None else None,
                          d.get("cut_subtask"), d.get("cut_phase"), d.get("next_subtask"))
    except (KeyError, ValueError, TypeError) as e:
        raise SchemaError("switches", f"malformed mode switch: {e}") from None


def modes_dict(decisions: Any, time: float | None, seq: int | None = None) -> dict[str, Any]:
    """``reactask/<cell>/modes``: every robot's mode after a tick."""
    return {"schema": MODES_SCHEMA, "time": time, "seq": seq,
            "modes": {d.agent: d.mode.value for d in decisions}}


def monitor_dict(engine: Engine, switches: Any, time: float | None, seq: int | None = None
                 ) -> dict[str, Any]:
    """``reactask/<cell>/monitor``: every robot's task progress monitor m_k (Eq. 9, one-hot
    over its subtasks' phases) and the mode switches of the tick."""
    return {"schema": MONITOR_SCHEMA, "time": time, "seq": seq,
            "monitor": {a: list(engine.monitor(a)) for a in engine.model.robot_names},
            "switches": [switch_dict(s, time) for s in switches]}
