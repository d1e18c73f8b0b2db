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
declared ``present: false``: not yet added). A human's presence, when ``humans`` does not give
it, is ``tracked`` if the human has an entry in ``poses`` (valid or not) and ``unknown``
otherwise — never ``absent``: a person is absent only when the message says so (the engine
then also asks for no pose inside the cell, for ``trigger.absent_hold``; see
:mod:`reactask.core.presence`). The decoder resolves no doubt itself, it passes on what it was
told and the engine decides; what it refuses (:class:`SchemaError`) is a message of the wrong
shape:

* ``valid`` is a JSON boolean (``"false"``, ``0``, ``null`` are refused, not read as truthy);
  ``stamp`` a number; ``q`` four numbers; ``p`` three numbers; a presence one of
  ``"tracked"``, ``"absent"``, ``"unknown"``. A field, when present, has its type: ``null``
  is not a value (only ``seq`` and ``humans`` may be null, meaning not given).
* A finite coordinate of ``p`` or component of ``q`` beyond ±:data:`MAX_COORDINATE` is refused
  ("coordinate out of range"). NaN and ±Infinity (Python's JSON reader takes them) are not
  refused: the row is not finite, and the engine treats it as invalid.
* A stamp that is NaN, infinite or later than ``time`` (a pose of unknown age) passes through
  unchanged: the engine reads such a pose as unusable. A non-unit or non-finite ``q`` passes
  too (the engine marks that entity invalid).
* ``time`` must be a finite number (not a boolean).

Decision (``reactask/<cell>/decision/<agent>``), one per robot per observation::

    {"schema": "reactask.decision/2", "agent": "A1", "time": 12.34, "seq": 1021,
     "mode": "AM", "subtask": 2, "phase": "approach", "label": "approach", "waiting": false,
     "target": [x, y, z], "grip": false, "reason": "", "withdraw": false,
     "speed_scale": 1.0}

``phase`` is approach / manipulate / leave or null (idle); ``label`` is what a timeline shows
(also "wait" and "idle"); ``target`` may be null when the robot is idle with no home, and in a
stop that knows no position (:func:`stop_decision` with no target: the node's watchdog before
any observation, a client's ``stale-decision`` / ``no-decision``), where it means *hold where
you are now*: a bridge keeps the arm where it is, it never drives to a default. ``speed_scale``
(new in ``/2``) is the fraction of the robot's speed it may move at (speed and separation
monitoring, ISO/TS 15066): a bridge must never exceed it; a message without one is a stop.
"""

from __future__ import annotations

import json
import math
from typing import Any, Mapping

import numpy as np

from ..core.engine import Engine
from ..core.types import Decision, Mode, ModeSwitch, Observation, Phase, Presence

OBSERVATION_SCHEMA = "reactask.observation/1"
DECISION_SCHEMA = "reactask.decision/2"
MODES_SCHEMA = "reactask.modes/1"
MONITOR_SCHEMA = "reactask.monitor/1"
MAX_MESSAGE_BYTES = 1 << 20
# m: the largest |coordinate| (and |quaternion component|) a message may carry. Far beyond any
# cell (the engine's own cell bounds refuse a pose long before this), and small enough that the
# squares and sums of distances computed from it never overflow to inf (1e200 would: its square
# is inf, and inf - inf is NaN), which would otherwise turn a finite, "valid" pose into NaN
# arithmetic inside the engine.
MAX_COORDINATE = 1000.0
_PRESENCES = {p.value: p for p in Presence}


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


def _coords(v: Any, n: int, field: str) -> list[float]:
    """``n`` numbers, each finite one within ±MAX_COORDINATE. NaN and ±inf pass: they make the
    row unusable (the engine's reading), where a huge finite number would look usable."""
    out = _vec(v, n, field)
    for x in out:
        if abs(x) > MAX_COORDINATE and math.isfinite(x):
            raise SchemaError(field, f"coordinate out of range (|{x:g}| > {MAX_COORDINATE:g})")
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
    "valid"?}`` or directly to a position.

    The mirror of :func:`decode_observation`: ``valid``, when given, must be a boolean (Python
    or numpy) and is written as a JSON boolean — a string such as ``"false"`` raises
    :class:`SchemaError` here rather than being written as ``true``."""
    out_poses: dict[str, Any] = {}
    for name, v in poses.items():
        if isinstance(v, Mapping):
            d = {"p": [float(x) for x in v["p"]]}
            if v.get("q") is not None:
                d["q"] = [float(x) for x in v["q"]]
            if v.get("stamp") is not None:
                d["stamp"] = float(v["stamp"])
            if v.get("valid") is not None:
                ok = v["valid"]
                if not isinstance(ok, (bool, np.bool_)):
                    raise SchemaError(f"poses.{name}.valid", f"expected true or false, got "
                                                             f"{ok!r:.40}")
                d["valid"] = bool(ok)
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
    engine steps on, and the publisher's ``seq`` (None when absent).

    Fail safe (module docstring): a human the message does not report is UNKNOWN (TRACKED when
    it has a pose entry), never ABSENT; doubtful values (NaN, a stamp of unknown age, a non-unit
    quaternion) are passed to the engine, which decides; a value of the wrong type or a
    coordinate out of range raises :class:`SchemaError`."""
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
        pos[k] = _coords(v["p"], 3, f"poses.{name}.p")
        # A JSON boolean only: bool("false") is True, and a string or a number here is a
        # producer's bug whose meaning nobody knows.
        ok = v.get("valid", True)
        if not isinstance(ok, bool):
            raise SchemaError(f"poses.{name}.valid", f"expected true or false, got {ok!r:.40}")
        valid[k] = ok
        if "q" in v:
            if quat is None:
                quat = np.tile(np.array([1.0, 0.0, 0.0, 0.0]), (n, 1))
            quat[k] = _coords(v["q"], 4, f"poses.{name}.q")
        if "stamp" in v:
            if stamps is None:
                stamps = np.full(n, float(t))
            # Any number, NaN / inf / later than ``time`` included: the engine reads a pose of
            # unknown age as unusable; refusing the message would hide the rest of it.
            st = v["stamp"]
            if isinstance(st, bool) or not isinstance(st, (int, float)):
                raise SchemaError(f"poses.{name}.stamp", f"expected a number, got {st!r:.40}")
            stamps[k] = _vec([st], 1, f"poses.{name}.stamp")[0]
    hum = d.get("humans")
    if hum is None:
        hum = {}
    if not isinstance(hum, dict):
        raise SchemaError("humans", "expected an object of human -> tracked/absent/unknown")
    extra = set(hum) - set(engine.model.human_names)
    if extra:
        raise SchemaError(f"humans.{sorted(extra)[0]}", "no such human in this task")
    presence = []
    for h in engine.model.human_names:
        if h not in hum:
            # Not reported: a pose entry (valid or not) says someone is being tracked; nothing
            # at all is a doubt, i.e. present and moving. Never absent (issue 10).
            presence.append(Presence.TRACKED if h in poses else Presence.UNKNOWN)
            continue
        p = hum[h]
        if not isinstance(p, str) or p not in _PRESENCES:
            raise SchemaError(f"humans.{h}", f"expected tracked, absent or unknown, got "
                                             f"{p!r:.40}")
        presence.append(_PRESENCES[p])
    obs = Observation(time=float(t), positions=pos, valid=valid, orientations=quat,
                      humans=tuple(presence), stamps=stamps)
    return obs, seq


def decision_dict(d: Decision, time: float, seq: int | None = None) -> dict[str, Any]:
    return {"schema": DECISION_SCHEMA, "agent": d.agent, "time": time, "seq": seq,
            "mode": d.mode.value, "subtask": d.subtask,
            "phase": d.phase.label if d.phase is not None else None, "label": d.phase_label,
            "waiting": d.waiting,
            "target": list(d.target) if d.target is not None else None, "grip": d.grip,
            "reason": d.reason, "withdraw": d.withdraw, "speed_scale": d.speed_scale}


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
                        bool(d.get("withdraw", False)), _scale(d.get("speed_scale", 0.0)))
    except (KeyError, ValueError, TypeError, AttributeError) as e:
        raise SchemaError("", f"malformed decision: {e}") from None


def _scale(v: Any) -> float:
    """``speed_scale`` of a decision message: in [0, 1]; missing or not a number is 0 (a
    message that does not say how fast is a stop, fail safe)."""
    try:
        s = float(v)
    except (TypeError, ValueError):
        return 0.0
    return min(1.0, s) if s > 0.0 else 0.0


def stop_decision(agent: str, target: Any, grip: bool, reason: str) -> Decision:
    """The human-aware stop sent when the input cannot be trusted (stale or no data): mode HM,
    waiting, no subtask. ``target`` None means *hold where you are now* (nobody knows a better
    position: no observation yet, or a client that lost its node); a bridge then keeps the arm
    where it is and never drives to a default."""
    t = tuple(float(x) for x in target) if target is not None else None
    return Decision(agent, Mode.HM, None, None, True, t, grip, reason, speed_scale=0.0)


# -- helpers shared by the node, its clients and recorders ---------------------------------------

def _usable_numbers(v: list[float]) -> bool:
    return all(math.isfinite(x) and abs(x) <= MAX_COORDINATE for x in v)


def observation_poses(obs: Observation, entities: list[str]) -> dict[str, dict[str, Any]]:
    """``poses`` of an observation message for an :class:`Observation` whose rows follow
    ``entities`` (``Engine.entities``): decoding the message gives the engine the same reading.

    A row that is not finite, or beyond ±:data:`MAX_COORDINATE`, is left out (it is unusable
    either way, and the decoder would refuse the whole message for the latter); an invalid row
    is sent with ``valid: false``. A row whose orientation or stamp is not finite is sent with
    ``valid: false`` and without that field: JSON has no NaN, and leaving only the field out
    would make the row look usable (identity orientation, measured at ``time``) where the
    engine reads it as unusable."""
    pos = obs.positions.tolist()
    valid = obs.valid.tolist() if obs.valid is not None else None
    quat = obs.orientations.tolist() if obs.orientations is not None else None
    stamps = obs.stamps.tolist() if obs.stamps is not None else None
    out: dict[str, dict[str, Any]] = {}
    for k, name in enumerate(entities):
        p = pos[k]
        if not _usable_numbers(p):
            continue
        d: dict[str, Any] = {"p": p}
        ok = valid is None or bool(valid[k])
        if quat is not None:
            if _usable_numbers(quat[k]):
                d["q"] = quat[k]
            else:
                ok = False
        if stamps is not None and stamps[k] != obs.time:
            if math.isfinite(stamps[k]):
                d["stamp"] = stamps[k]
            else:
                ok = False
        if not ok:
            d["valid"] = False
        out[name] = d
    return out


def encode_observation_of(obs: Observation, entities: list[str], *,
                          humans: list[str] | None = None, seq: int | None = None) -> bytes:
    """An observation message for an :class:`Observation` (see :func:`observation_poses`);
    ``humans`` names the presences of ``obs.humans`` (``TaskModel.human_names``).

    Every named human's presence is written, TRACKED when ``obs.humans`` is None: what the
    engine was told is what the message says (a human left out would decode as unknown, which
    is not what an explicit ``absent`` says)."""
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
