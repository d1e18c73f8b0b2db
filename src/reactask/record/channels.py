"""Logs and the live view: the reactask channels written to an MCAP file, served over Foxglove's
WebSocket protocol, or both at once.

foxglove-sdk routes every message logged on a channel to every sink of the channel's
:class:`foxglove.Context` (an MCAP writer, a WebSocket server). Each :class:`Recording` has its
own context, so two recorders in one process never see each other's messages, and one
recording can feed a file and a server together (``Recording(spec, mcap=..., port=...)``).

Channels (JSON, each with a JSON schema; the scene is Foxglove's protobuf ``SceneUpdate``)::

    /reactask/spec               once, at the first tick: the task, its source, the engine options
    /reactask/observation        the wire format's observation (schema.encode_observation)
    /reactask/decision/<agent>   the wire format's decision (schema.encode_decision)
    /reactask/modes              mode, subtask, phase and a "state" string per robot
    /reactask/monitor            m_k per robot and the tick's mode switches (f, diag Ω_H, j*)
    /reactask/features           λ1..λ3 (and h) of each robot's current subtask
    /reactask/scene              foxglove.SceneUpdate of the cell, frame "cell"

Log time is the observation's time (seconds to nanoseconds), so Foxglove's timeline is the run's.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Mapping, Sequence

from ..core.engine import Engine
from ..core.task import TaskSpec
from ..core.types import Observation, Tick
from ..deploy.schema import (DECISION_SCHEMA, MODES_SCHEMA, MONITOR_SCHEMA,
                             OBSERVATION_SCHEMA)
from .messages import (FEATURES_SCHEMA, HAZARD_SCHEMA, SCHEMAS, SPEC_SCHEMA, TOPIC_DECISION,
                       TOPIC_FEATURES, TOPIC_HAZARDS, TOPIC_MODES, TOPIC_MONITOR,
                       TOPIC_OBSERVATION, TOPIC_SCENE, TOPIC_SPEC,
                       decision_bytes, encode, features_message, log_time, modes_message,
                       monitor_message, observation_bytes, spec_message)

__all__ = ["LiveView", "McapRecorder", "Recording"]


def _foxglove() -> Any:
    try:
        import foxglove
    except ImportError as e:
        raise ImportError(f"logs and the live view need foxglove-sdk (pip install "
                          f"'reactask[deploy]'): {e}") from e
    return foxglove


class _Channels:
    """The reactask channels on one foxglove context, and how a tick is written to them."""

    def __init__(self, spec: TaskSpec, context: Any, meta: Mapping[str, Any] | None) -> None:
        fg = _foxglove()
        from foxglove.channels import SceneUpdateChannel

        self.fg = fg
        self.spec = spec
        self.meta = dict(meta or {})
        self.context = context
        self.spec_channel = self._json(TOPIC_SPEC, SPEC_SCHEMA)
        self.observation = self._json(TOPIC_OBSERVATION, OBSERVATION_SCHEMA)
        self.decisions = {r.name: self._json(TOPIC_DECISION + r.name, DECISION_SCHEMA)
                          for r in spec.robots}
        self.modes = self._json(TOPIC_MODES, MODES_SCHEMA)
        self.monitor = self._json(TOPIC_MONITOR, MONITOR_SCHEMA)
        self.features = self._json(TOPIC_FEATURES, FEATURES_SCHEMA)
        self.scene = SceneUpdateChannel(TOPIC_SCENE, context=context)
        self.hazards: Any = None  # created when the first hazard is written
        self._scene_builder: Any = None
        self.ticks = 0
        self.spec_pending = True  # write the spec message at the next tick
        self._engine: Engine | None = None

    def _json(self, topic: str, schema_name: str) -> Any:
        fg = self.fg
        schema = fg.Schema(name=schema_name, encoding="jsonschema",
                           data=json.dumps(SCHEMAS[schema_name]).encode())
        return fg.Channel(topic, schema=schema, message_encoding="json", context=self.context)

    def write_spec(self, engine: Engine | None, time: float) -> None:
        msg = spec_message(self.spec, engine, self.meta, time)
        self.spec_channel.log(encode(msg), log_time=log_time(time))
        self.spec_pending = False

    def tick(self, obs: Observation, tick: Tick, engine: Engine, seq: int | None) -> int:
        t = obs.time
        lt = log_time(t)
        self._engine = engine
        if self.spec_pending:
            self.write_spec(engine, t)
        self.observation.log(observation_bytes(obs, engine, seq), log_time=lt)
        for agent, payload in decision_bytes(tick, t, seq):
            ch = self.decisions.get(agent)
            if ch is None:
                ch = self.decisions[agent] = self._json(TOPIC_DECISION + agent, DECISION_SCHEMA)
            ch.log(payload, log_time=lt)
        self.modes.log(encode(modes_message(tick, t, seq)), log_time=lt)
        self.monitor.log(encode(monitor_message(tick, engine, t, seq)), log_time=lt)
        self.features.log(encode(features_message(obs, tick, engine, seq)), log_time=lt)
        if self._scene_builder is None:
            from .scene import SceneBuilder

            self._scene_builder = SceneBuilder(self.spec, engine.entities)
        self.scene.log(self._scene_builder.update(obs, tick.decisions), log_time=lt)
        self.ticks += 1
        return lt

    def write_hazards(self, hazards: Sequence[Mapping[str, Any]]) -> int:
        if self.hazards is None:
            self.hazards = self._json(TOPIC_HAZARDS, HAZARD_SCHEMA)
        for h in hazards:
            self.hazards.log(encode({"schema": HAZARD_SCHEMA, **h}),
                             log_time=log_time(float(h.get("time") or 0.0)))
        return len(hazards)

    def close(self, time: float | None = None) -> None:
        if self.spec_pending and self.ticks == 0:
            # a log with no ticks still says which task it was for
            self.write_spec(self._engine, 0.0 if time is None else time)


def _listener() -> Any:
    """A server listener that re-sends the spec message when a live client subscribes to it
    (it is written once, at the first tick); its other callbacks are the SDK's no-ops."""
    from foxglove.websocket import ServerListener

    class _Listener(ServerListener):
        channels: "_Channels | None" = None

        def on_subscribe(self, client: Any, channel: Any) -> None:
            if self.channels is not None and getattr(channel, "topic", None) == TOPIC_SPEC:
                self.channels.spec_pending = True

    return _Listener()


class Recording:
    """The reactask channels to an MCAP file (``mcap=path``), a live Foxglove WebSocket
    server (``port=``; 0 picks a free one), or both.

    Call :meth:`tick` after each engine step with the observation the engine stepped on, the
    tick it returned and the engine; :meth:`close` at the end (or use ``with``).
    """

    def __init__(self, spec: TaskSpec, *, mcap: str | Path | None = None,
                 port: int | None = None, host: str = "127.0.0.1",
                 meta: Mapping[str, Any] | None = None, overwrite: bool = True) -> None:
        fg = _foxglove()
        self.spec = spec
        self.path = Path(mcap) if mcap is not None else None
        self.host = host
        self._context = fg.Context()
        self._writer: Any = None
        self._server: Any = None
        self._closed = False
        self._last_time: float | None = None
        listener = _listener() if port is not None else None
        try:
            if self.path is not None:
                try:
                    self._writer = fg.open_mcap(str(self.path), allow_overwrite=overwrite,
                                                context=self._context)
                except Exception as e:  # the SDK raises its own error types for I/O
                    raise OSError(f"cannot write {self.path}: {e}") from None
            if port is not None:
                from foxglove.websocket import Capability

                try:
                    self._server = fg.start_server(
                        name=f"reactask {spec.name}", host=host, port=int(port),
                        capabilities=[Capability.Time], server_listener=listener,
                        context=self._context)
                except Exception as e:
                    raise OSError(f"cannot serve on {host}:{port}: {e}") from None
            self._channels = _Channels(spec, self._context, meta)
        except BaseException:
            self._shutdown()
            raise
        if listener is not None:
            listener.channels = self._channels

    # -- the interface the CLI and `reactask serve` use ------------------------------------------

    def tick(self, obs: Observation, tick: Tick, engine: Engine, *, seq: int | None = None
             ) -> None:
        """Write one engine step: ``obs`` is what the engine stepped on, ``tick`` its result;
        ``seq`` is the publisher's counter when known (it goes into the wire messages)."""
        if self._closed:
            raise RuntimeError("this recording is closed")
        lt = self._channels.tick(obs, tick, engine, seq)
        self._last_time = obs.time
        if self._server is not None:
            self._server.broadcast_time(lt)

    def hazards(self, hazards: Sequence[Mapping[str, Any]]) -> int:
        """Write a run's hazards (``RunResult.hazards``: :mod:`reactask.eval.hazards`) to
        ``/reactask/hazards``, each at its start time; call once the run has ended (an event's
        end and verdict are known only then). Returns how many were written."""
        if self._closed:
            raise RuntimeError("this recording is closed")
        return self._channels.write_hazards(hazards)

    def close(self) -> None:
        """Finish the MCAP file and stop the server (idempotent)."""
        if self._closed:
            return
        try:
            self._channels.close(self._last_time)
        finally:
            self._shutdown()

    def _shutdown(self) -> None:
        self._closed = True
        if self._writer is not None:
            self._writer.close()
            self._writer = None
        if self._server is not None:
            self._server.stop()
            self._server = None

    def __enter__(self) -> "Recording":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    # -- what it is writing to -----------------------------------------------------------------

    @property
    def ticks(self) -> int:
        """Ticks written so far."""
        return self._channels.ticks

    @property
    def port(self) -> int | None:
        """The live server's port (the actual one when 0 was asked for); None without one."""
        return self._server.port if self._server is not None else None

    @property
    def url(self) -> str | None:
        """``ws://host:port`` of the live server, for Foxglove's Open connection dialog."""
        return f"ws://{self.host}:{self.port}" if self._server is not None else None


class McapRecorder(Recording):
    """Record a run to an MCAP file (``.tick(obs, tick, engine)`` per step, then ``.close()``).

    ``path`` is replaced when it exists. ``meta`` (JSON-able) goes into the spec message: the
    scenario, the world, the seed, whatever helps a reader of the log.
    """

    def __init__(self, spec: TaskSpec, path: str | Path, *,
                 meta: Mapping[str, Any] | None = None, overwrite: bool = True) -> None:
        super().__init__(spec, mcap=path, meta=meta, overwrite=overwrite)


class LiveView(Recording):
    """Serve a run live to Foxglove (Open connection → Foxglove WebSocket → ws://host:port).

    Loopback only by default; ``port=0`` picks a free port (see :attr:`port`)."""

    def __init__(self, spec: TaskSpec, *, host: str = "127.0.0.1", port: int = 8765,
                 meta: Mapping[str, Any] | None = None) -> None:
        super().__init__(spec, port=port, host=host, meta=meta)
