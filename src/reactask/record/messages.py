"""The JSON messages of a reactask log, one function per channel, and their JSON schemas.

Observations and decisions are written with the wire format's own encoders
(:mod:`reactask.deploy.schema`), byte for byte what a node sends and receives, so that a log
replays through the very decoder that serves a cell. The other channels are for people (the
Foxglove panels) and for :func:`reactask.record.replay` (the spec message).
"""

from __future__ import annotations

import json
from typing import Any, Mapping, Sequence

from ..core.engine import Engine
from ..core.task import TaskSpec
from ..core.types import Observation, Tick
from ..deploy.schema import (DECISION_SCHEMA, MODES_SCHEMA, MONITOR_SCHEMA, OBSERVATION_SCHEMA,
                             encode_decision, encode_observation_of, modes_dict,
                             monitor_dict)
from .features import tick_features
from .specdata import matrix_to_data, options_to_data, spec_to_data

SPEC_SCHEMA = "reactask.spec/1"
FEATURES_SCHEMA = "reactask.features/1"
HAZARD_SCHEMA = "reactask.hazard/1"
LOG_FORMAT = "reactask.log/1"

TOPIC_SPEC = "/reactask/spec"
TOPIC_OBSERVATION = "/reactask/observation"
TOPIC_DECISION = "/reactask/decision/"  # + agent
TOPIC_MODES = "/reactask/modes"
TOPIC_MONITOR = "/reactask/monitor"
TOPIC_FEATURES = "/reactask/features"
TOPIC_SCENE = "/reactask/scene"
TOPIC_HAZARDS = "/reactask/hazards"  # one message per event of reactask.eval.hazards


def _dumps(msg: Any) -> bytes:
    return json.dumps(msg, separators=(",", ":"), ensure_ascii=False).encode()


def log_time(t: float) -> int:
    """Simulated (or wall) seconds to MCAP nanoseconds (never negative)."""
    return max(0, int(round(t * 1e9)))


# -- per tick ----------------------------------------------------------------------------------

def observation_bytes(obs: Observation, engine: Engine, seq: int | None = None) -> bytes:
    """``obs`` in the wire format (:func:`reactask.deploy.schema.encode_observation_of`)."""
    return encode_observation_of(obs, engine.entities, humans=engine.model.human_names, seq=seq)


def decision_bytes(tick: Tick, time: float, seq: int | None = None) -> list[tuple[str, bytes]]:
    return [(d.agent, encode_decision(d, time, seq)) for d in tick.decisions]


def modes_message(tick: Tick, time: float, seq: int | None = None) -> dict[str, Any]:
    """The node's modes message (``schema.modes_dict``: ``modes`` = robot -> AM/HM) and, per
    robot, what it does with one ``state`` string for Foxglove's State Transitions panel
    (``/reactask/modes.robots.A1.state``)."""
    msg = modes_dict(tick.decisions, time, seq)
    robots = {}
    for d in tick.decisions:
        label = d.phase_label
        where = f"S{d.subtask} " if d.subtask else ""
        robots[d.agent] = {"mode": d.mode.value, "subtask": d.subtask,
                           "phase": d.phase.label if d.phase is not None else None,
                           "label": label, "reason": d.reason,
                           "state": f"{d.mode.value} {where}{label}"}
    msg["robots"] = robots
    return msg


def monitor_message(tick: Tick, engine: Engine, time: float, seq: int | None = None
                    ) -> dict[str, Any]:
    """The node's monitor message (``schema.monitor_dict``: ``monitor`` = robot -> m_k of
    Eq. 9, and the tick's mode switches with f, diag Ω_H and the cut-point), and per robot
    the index of its active phase, its subtask and phase."""
    msg = monitor_dict(engine, tick.switches, time, seq)
    robots = {}
    for d in tick.decisions:
        m = msg["monitor"].get(d.agent) or []
        robots[d.agent] = {"active": m.index(1) if 1 in m else None, "subtask": d.subtask,
                           "phase": d.phase.label if d.phase is not None else None}
    msg["robots"] = robots
    return msg


def features_message(obs: Observation, tick: Tick, engine: Engine, seq: int | None = None
                     ) -> dict[str, Any]:
    return {"schema": FEATURES_SCHEMA, "time": obs.time, "seq": seq,
            "robots": tick_features(engine.model, obs, tick.decisions)}


# -- once ---------------------------------------------------------------------------------------

def spec_message(spec: TaskSpec, engine: Engine | None, meta: Mapping[str, Any] | None,
                 time: float) -> dict[str, Any]:
    """The context of a log: the task (its source file, the file's text when readable, and the
    spec as data), the engine options, the robots' subtasks, and the caller's ``meta``."""
    from .. import __version__

    text = None
    if spec.source:
        try:
            with open(spec.source, encoding="utf-8") as f:
                text = f.read()
        except (OSError, UnicodeDecodeError):
            text = None
    options = options_to_data(engine.options) if engine is not None else None
    robots = {r.name: {"home": list(r.home),
                       "subtasks": [{"i": i, "label": s.label or f"{s.object}", "object": s.object,
                                     "pattern": s.pattern.value}
                                    for i, s in enumerate(r.subtasks, start=1)]}
              for r in spec.robots}
    return {
        "schema": SPEC_SCHEMA, "format": LOG_FORMAT, "time": time, "task": spec.name,
        "description": spec.description, "source": spec.source, "yaml": text,
        "spec": spec_to_data(spec), "reaction": matrix_to_data(spec.reaction),
        "options": options, "robots": robots,
        "entities": list(engine.entities) if engine is not None else None,
        "humans": [h.name for h in spec.humans], "objects": [o.name for o in spec.objects],
        "tolerances": {"engage": spec.tolerances.engage, "target": spec.tolerances.target,
                       "home": spec.tolerances.home, "contact": spec.tolerances.contact},
        "wire": {"observation": OBSERVATION_SCHEMA, "decision": DECISION_SCHEMA},
        "reactask": __version__, "meta": dict(meta or {}),
    }


def encode(msg: Mapping[str, Any]) -> bytes:
    return _dumps(msg)


# -- JSON schemas (what Foxglove shows for each channel) ----------------------------------------

_NUM = {"type": "number"}
_NUM_OR_NULL = {"type": ["number", "null"]}
_INT_OR_NULL = {"type": ["integer", "null"]}
_STR_OR_NULL = {"type": ["string", "null"]}
_VEC3 = {"type": "array", "items": _NUM, "minItems": 3, "maxItems": 3}


def _obj(props: Mapping[str, Any], required: Sequence[str] = (), title: str = "",
         extra: Any = False) -> dict[str, Any]:
    d: dict[str, Any] = {"type": "object", "properties": dict(props)}
    if required:
        d["required"] = list(required)
    if title:
        d["title"] = title
    if extra is not False:
        d["additionalProperties"] = extra
    return d


def _by_robot(item: Mapping[str, Any]) -> dict[str, Any]:
    return {"type": "object", "additionalProperties": item}


SCHEMAS: dict[str, dict[str, Any]] = {
    OBSERVATION_SCHEMA: _obj({
        "schema": {"const": OBSERVATION_SCHEMA}, "time": _NUM, "seq": {"type": "integer"},
        "poses": {"type": "object", "additionalProperties": _obj({
            "p": _VEC3, "q": {"type": "array", "items": _NUM, "minItems": 4, "maxItems": 4},
            "stamp": _NUM, "valid": {"type": "boolean"}}, ["p"])},
        "humans": {"type": "object", "additionalProperties": {
            "enum": ["tracked", "absent", "unknown"]}},
    }, ["schema", "time", "poses"], "reactask observation (wire format v1)"),
    DECISION_SCHEMA: _obj({
        "schema": {"const": DECISION_SCHEMA}, "agent": {"type": "string"}, "time": _NUM,
        "seq": _INT_OR_NULL, "mode": {"enum": ["AM", "HM"]}, "subtask": _INT_OR_NULL,
        "phase": {"enum": ["approach", "manipulate", "leave", None]},
        "label": {"type": "string"}, "waiting": {"type": "boolean"},
        "target": {"type": ["array", "null"], "items": _NUM}, "grip": {"type": "boolean"},
        "reason": {"type": "string"}, "withdraw": {"type": "boolean"},
    }, ["schema", "agent", "time", "mode", "waiting", "target", "grip"],
        "reactask decision (wire format v1)"),
    MODES_SCHEMA: _obj({
        "schema": {"const": MODES_SCHEMA}, "time": _NUM, "seq": _INT_OR_NULL,
        "modes": _by_robot({"enum": ["AM", "HM"]}),
        "robots": _by_robot(_obj({
            "mode": {"enum": ["AM", "HM"]}, "subtask": _INT_OR_NULL, "phase": _STR_OR_NULL,
            "label": {"type": "string"}, "reason": {"type": "string"},
            "state": {"type": "string"}})),
    }, ["schema", "time", "modes"], "reactask modes per robot"),
    MONITOR_SCHEMA: _obj({
        "schema": {"const": MONITOR_SCHEMA}, "time": _NUM, "seq": _INT_OR_NULL,
        "monitor": _by_robot({"type": "array", "items": {"type": "integer"}}),
        "robots": _by_robot(_obj({
            "active": _INT_OR_NULL, "subtask": _INT_OR_NULL, "phase": _STR_OR_NULL})),
        "switches": {"type": "array", "items": _obj({
            "agent": {"type": "string"}, "time": _NUM, "to": {"enum": ["AM", "HM"]},
            "reason": {"type": "string"},
            "features": {"type": ["array", "null"], "items": {"type": "integer"}},
            "omega_h": {"type": ["array", "null"], "items": {"type": "integer"}},
            "cut_subtask": _INT_OR_NULL, "cut_phase": _INT_OR_NULL,
            "next_subtask": _INT_OR_NULL})},
    }, ["schema", "time", "monitor", "switches"], "reactask task progress monitor m_k"),
    FEATURES_SCHEMA: _obj({
        "schema": {"const": FEATURES_SCHEMA}, "time": _NUM, "seq": _INT_OR_NULL,
        "robots": _by_robot(_obj({
            "subtask": _INT_OR_NULL, "l1": _NUM_OR_NULL, "l2": _NUM_OR_NULL,
            "l3": _NUM_OR_NULL, "h": _NUM_OR_NULL})),
    }, ["schema", "time", "robots"], "reactask features λ1..λ3 (and h) per robot, metres"),
    HAZARD_SCHEMA: _obj({
        "schema": {"const": HAZARD_SCHEMA}, "kind": {"enum": [
            "contact", "midair_release", "tug", "order_violation", "ssm"]},
        "time": _NUM, "end": _NUM_OR_NULL, "unsafe": {"type": "boolean"},
        "reason": {"type": "string"}, "robot": _STR_OR_NULL, "human": _STR_OR_NULL,
        "robot_part": _STR_OR_NULL, "human_part": _STR_OR_NULL, "object": _STR_OR_NULL,
    }, ["schema", "kind", "time", "unsafe", "reason"],
        "a hazard the evaluation measured on the world's ground truth, at its start time "
        "(written when the run ends)", extra=True),
    SPEC_SCHEMA: _obj({
        "schema": {"const": SPEC_SCHEMA}, "format": {"type": "string"}, "time": _NUM,
        "task": {"type": "string"}, "description": {"type": "string"},
        "source": _STR_OR_NULL, "yaml": _STR_OR_NULL, "spec": {"type": "object"},
        "reaction": _obj({"name": {"type": "string"}, "n_features": {"type": "integer"},
                          "table": {"type": "array"}}),
        "options": {"type": ["object", "null"]}, "robots": {"type": "object"},
        "entities": {"type": ["array", "null"], "items": {"type": "string"}},
        "humans": {"type": "array"}, "objects": {"type": "array"},
        "tolerances": {"type": "object"}, "wire": {"type": "object"},
        "reactask": {"type": "string"}, "meta": {"type": "object"},
    }, ["schema", "task", "spec"], "reactask task spec and engine options"),
}
