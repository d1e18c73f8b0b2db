"""Replay a recorded run through a fresh engine and compare the decisions it makes.

The log's ``/reactask/spec`` message carries the task as data (and its source path, and the
YAML text when it was readable) and the engine options: the engine is rebuilt from those, each
recorded observation is decoded with the wire format's own decoder and stepped, and every
decision is compared with the recorded one. A deterministic run gives no differences; a
tampered log, another engine version or another matrix does.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

from ..core.engine import Engine
from ..core.reaction import MatrixError
from ..core.task import SpecError, TaskSpec
from ..core.types import ObservationError
from ..deploy.schema import SchemaError, decision_dict, decode_decision, decode_observation
from .messages import SPEC_SCHEMA, TOPIC_DECISION, TOPIC_OBSERVATION, TOPIC_SPEC
from .specdata import options_from_data, spec_from_data

__all__ = ["COMPARED", "ReplayError", "read_log", "replay"]

COMPARED = ("mode", "subtask", "phase", "waiting", "target", "grip", "reason", "withdraw")
TARGET_TOL = 1e-9


class ReplayError(ValueError):
    """A file that is not a reactask log (or cannot be read)."""


def read_log(path: str | Path) -> dict[str, Any]:
    """``{"spec": msg, "observations": [bytes], "decisions": {agent: [bytes]}}`` in write
    order. Raises :class:`ReplayError` when the file cannot be read as MCAP."""
    try:
        from mcap.reader import make_reader
    except ImportError as e:
        raise ReplayError(f"reading a log needs the mcap package (pip install "
                          f"'reactask[deploy]'): {e}") from None
    p = Path(path)
    truncated = False
    try:
        with open(p, "rb") as f:
            log = _collect(p, ((c.topic, m.data) for _s, c, m in
                               make_reader(f).iter_messages(log_time_order=False)))
    except ReplayError:
        raise
    except OSError as e:
        raise ReplayError(f"cannot read {p}: {e.strerror or e}") from None
    except Exception as e:  # mcap raises its own errors for a file that is not MCAP
        # A writer that died (a crash, a kill) leaves no summary and an unfinished chunk:
        # read its records in order up to the first incomplete one.
        log = _read_stream(p, e)
        truncated = True
    if not isinstance(log["spec"], dict) or log["spec"].get("schema") != SPEC_SCHEMA:
        raise ReplayError(f"{p} has no {TOPIC_SPEC} message: it is not a reactask log")
    log["truncated"] = truncated
    return log


def _collect(p: Path, messages) -> dict[str, Any]:
    spec_msg = None
    observations: list[bytes] = []
    decisions: dict[str, list[bytes]] = {}
    for topic, data in messages:
        if topic == TOPIC_OBSERVATION:
            observations.append(data)
        elif topic.startswith(TOPIC_DECISION):
            decisions.setdefault(topic[len(TOPIC_DECISION):], []).append(data)
        elif topic == TOPIC_SPEC and spec_msg is None:
            try:
                spec_msg = json.loads(data)
            except (ValueError, UnicodeDecodeError):
                raise ReplayError(f"{p}: the spec message is not JSON") from None
    return {"spec": spec_msg, "observations": observations, "decisions": decisions}


def _read_stream(p: Path, first_error: Exception) -> dict[str, Any]:
    from mcap.records import Channel, Message
    from mcap.stream_reader import StreamReader

    topics: dict[int, str] = {}
    got: list[tuple[str, bytes]] = []
    try:
        with open(p, "rb") as f:
            for r in StreamReader(f).records:
                if isinstance(r, Channel):
                    topics[r.id] = r.topic
                elif isinstance(r, Message) and r.channel_id in topics:
                    got.append((topics[r.channel_id], r.data))
    except OSError as e:
        raise ReplayError(f"cannot read {p}: {e.strerror or e}") from None
    except Exception:  # noqa: BLE001 - the end of what the writer finished
        pass
    if not got:
        raise ReplayError(f"{p} is not a readable MCAP file ({type(first_error).__name__}: "
                          f"{first_error})") from None
    return _collect(p, got)


def _spec(msg: dict[str, Any]) -> TaskSpec:
    """The task from the spec message: its data first, else the YAML text, else the source."""
    source = msg.get("source")
    errors = []
    if isinstance(msg.get("spec"), dict):
        try:
            return spec_from_data(msg["spec"], msg.get("reaction"), source=source)
        except (SpecError, MatrixError, TypeError, ValueError) as e:
            errors.append(f"spec data: {e}")
    from ..specs.loader import load_task

    if isinstance(msg.get("yaml"), str):
        fd, tmp = tempfile.mkstemp(suffix=".yaml", prefix="reactask-replay-")
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as f:
                f.write(msg["yaml"])
            return load_task(tmp)
        except SpecError as e:
            errors.append(f"yaml text: {e}")
        finally:
            os.unlink(tmp)
    if isinstance(source, str) and Path(source).is_file():
        try:
            return load_task(source)
        except SpecError as e:
            errors.append(f"source: {e}")
    raise ReplayError("cannot rebuild the task from the log's spec message"
                      + (f" ({'; '.join(errors)})" if errors else ""))


def _same(field: str, a: Any, b: Any) -> bool:
    if field == "target" and a is not None and b is not None:
        try:
            return len(a) == len(b) and all(
                (math.isnan(x) and math.isnan(y)) or abs(x - y) <= TARGET_TOL
                for x, y in zip(a, b))
        except TypeError:
            return False
    return a == b


def replay(path: str | Path) -> dict[str, Any]:
    """Step a fresh engine through a log's observations; compare its decisions with the log's.

    Returns ``{"file", "task", "spec_source", "options", "agents", "ticks", "truncated",
    "differences": [{"tick", "time", "agent", "field", "recorded", "replayed"}]}``; ``tick``
    counts from 0. ``truncated``: the writer never closed the file (it crashed or was killed);
    the ticks up to its last complete chunk are replayed.
    Raises :class:`ReplayError` for a file that is not a readable reactask log.
    """
    log = read_log(path)
    msg = log["spec"]
    spec = _spec(msg)
    try:
        options = options_from_data(msg.get("options"))
    except (TypeError, ValueError) as e:
        raise ReplayError(f"bad engine options in the log: {e}") from None
    engine = Engine(spec, options)
    agents = [r.name for r in spec.robots]
    recorded = log["decisions"]
    if log["truncated"]:
        # The last tick may have lost some of its decisions with the unfinished chunk: compare
        # the ticks that were written whole.
        whole = min([len(log["observations"])] + [len(recorded.get(a, [])) for a in agents])
        log["observations"] = log["observations"][:whole]
        recorded = {a: rows[:whole] for a, rows in recorded.items()}
    diffs: list[dict[str, Any]] = []

    def diff(n: int, t: Any, agent: str | None, field: str, rec: Any, rep: Any) -> None:
        diffs.append({"tick": n, "time": t, "agent": agent, "field": field, "recorded": rec,
                      "replayed": rep})

    for agent in sorted(set(recorded) - set(agents)):
        diff(0, None, agent, "agent", f"{len(recorded[agent])} decisions", "no such robot")
    n_ticks = len(log["observations"])
    for n, payload in enumerate(log["observations"]):
        try:
            obs, seq = decode_observation(payload, engine)
            tick = engine.step(obs)
        except (SchemaError, ObservationError) as e:
            diff(n, None, None, "observation", str(e), None)
            continue
        for d in tick.decisions:
            mine = decision_dict(d, obs.time, seq)
            rows = recorded.get(d.agent, [])
            if n >= len(rows):
                diff(n, obs.time, d.agent, "decision", None, mine)
                continue
            try:
                decode_decision(rows[n])  # it must be a valid wire decision
                theirs = json.loads(rows[n])
            except (SchemaError, ValueError) as e:
                diff(n, obs.time, d.agent, "decision", f"unreadable: {e}", mine)
                continue
            for field in COMPARED:
                if not _same(field, theirs.get(field), mine[field]):
                    diff(n, obs.time, d.agent, field, theirs.get(field), mine[field])
    for agent in agents:
        extra = len(recorded.get(agent, [])) - n_ticks
        if extra > 0:
            diff(n_ticks, None, agent, "decision", f"{extra} more than observations", None)
    return {"file": str(path), "task": spec.name, "spec_source": msg.get("source"),
            "options": msg.get("options"), "agents": agents, "ticks": n_ticks,
            "meta": msg.get("meta") or {}, "truncated": log["truncated"],
            "differences": diffs}
