"""The robot side of a cell: publish observations to a reactask node, receive its decisions.

Example::

    with RobotClient("demo") as cell:              # connects to tcp/127.0.0.1:7447
        cell.wait_for_node()
        cell.publish_observation(0.0, {"A1": [0.4, 0.0, 0.3], "O1": [0.5, 0.1, 0.02]}, seq=0)
        d = cell.wait_decisions(0, timeout=1.0)["A1"]
        robot.move_to(d.target, gripper_closed=d.grip)   # or hold still when d.mode is HM

``decisions()`` is what each robot must do *now* (the latest message, the node's watchdog stops
included); ``wait_decisions(seq)`` waits for the engine's answers to the observation ``seq`` (a
watchdog stop is never taken for one).
"""

from __future__ import annotations

import json
import threading
import time as _time
from collections import OrderedDict
from typing import Any, Callable, Mapping

from ..core.types import Decision, ModeSwitch, Observation
from .schema import (SchemaError, decision_from_dict, encode_observation,
                     encode_observation_of, switch_from_dict)
from .session import DEFAULT_PORT, _zenoh, cell_prefix, loopback_config, open_session

NODE_STOPS = (  # the node's own stops, not answers of the engine
    "no-observation", "stale-observation", "engine-error")
_KEEP_SWITCHES = 4096  # ticks of mode switches kept for wait_switches


class RobotClient:
    """Observations out, decisions in, for one cell (``reactask/<cell>/...``).

    Args:
        cell: the cell's name.
        config: a ``zenoh.Config``, a JSON5 file, or None: a peer on the loopback that connects
            to ``tcp/127.0.0.1:<port>`` (it may start before the node; it reconnects when the
            node restarts), multicast scouting off.
        port: the node's loopback port when ``config`` is None.
        agents: the cell's robots; asked from the node's status when needed and not given.
        monitor: also receive ``reactask/<cell>/monitor`` (for :meth:`wait_switches`).
        block: publish observations with congestion control BLOCK: when Zenoh's transmit
            queue is full, wait instead of dropping (a replay or a flood that must arrive
            whole; a live sensor stream keeps the default, DROP).
    """

    def __init__(self, cell: str, *, config: Any = None, port: int = DEFAULT_PORT,
                 agents: list[str] | None = None, monitor: bool = False,
                 block: bool = False) -> None:
        self.cell = cell
        self.prefix = cell_prefix(cell)
        self.agents = list(agents) if agents is not None else None
        self._cond = threading.Condition()
        self._latest: dict[str, Decision] = {}
        self._latest_msg: dict[str, dict[str, Any]] = {}
        self._engine: dict[str, tuple[Decision, dict[str, Any]]] = {}
        self._switches: OrderedDict[int, list[ModeSwitch]] = OrderedDict()
        self._callbacks: list[Callable[[Decision, dict[str, Any]], Any]] = []
        self.received = 0
        self.malformed = 0
        self.callback_errors = 0
        self.session = open_session(config if config is not None
                                    else loopback_config(port, listen=False))
        try:
            # Batched, not express (see ReactaskNode._declare): no drops at 1 kHz.
            zenoh = _zenoh()
            cc = zenoh.CongestionControl.BLOCK if block else zenoh.CongestionControl.DROP
            self._pub = self.session.declare_publisher(
                f"{self.prefix}/observation", priority=zenoh.Priority.INTERACTIVE_HIGH,
                congestion_control=cc)
            self._sub = self.session.declare_subscriber(f"{self.prefix}/decision/*",
                                                        self._on_decision)
            self._msub = (self.session.declare_subscriber(f"{self.prefix}/monitor",
                                                          self._on_monitor)
                          if monitor else None)
        except Exception:
            self.session.close()
            raise

    # -- out ------------------------------------------------------------------------------------

    def publish_observation(self, time: float, poses: Mapping[str, Any],
                            humans: Mapping[str, Any] | None = None,
                            seq: int | None = None) -> None:
        """Publish one observation (see :func:`reactask.deploy.schema.encode_observation`)."""
        self._pub.put(encode_observation(time, poses, humans=humans, seq=seq))

    def publish(self, obs: Observation, entities: list[str], humans: list[str] | None = None,
                seq: int | None = None) -> None:
        """Publish an :class:`Observation` whose rows follow ``entities`` (``Engine.entities``;
        ``humans``: ``TaskModel.human_names``, for the presences)."""
        self._pub.put(encode_observation_of(obs, entities, humans=humans, seq=seq))

    def publish_raw(self, payload: bytes | str) -> None:
        """Publish bytes as they are on the observation key (tests, replays)."""
        self._pub.put(payload)

    # -- in -------------------------------------------------------------------------------------

    def _on_decision(self, sample: Any) -> None:
        try:
            msg = json.loads(sample.payload.to_bytes())
            d = decision_from_dict(msg)
        except (ValueError, SchemaError, RecursionError):
            with self._cond:
                self.malformed += 1
            return
        with self._cond:
            self.received += 1
            self._latest[d.agent] = d
            self._latest_msg[d.agent] = msg
            if d.reason not in NODE_STOPS:
                self._engine[d.agent] = (d, msg)
            self._cond.notify_all()
            callbacks = list(self._callbacks)
        for cb in callbacks:
            try:
                cb(d, msg)
            except Exception:  # noqa: BLE001 - a user callback must not kill Zenoh's thread
                self.callback_errors += 1

    def _on_monitor(self, sample: Any) -> None:
        try:
            msg = json.loads(sample.payload.to_bytes())
            seq = msg.get("seq")
            switches = [switch_from_dict(s) for s in msg.get("switches", [])]
        except (ValueError, SchemaError, AttributeError, TypeError, RecursionError):
            with self._cond:
                self.malformed += 1
            return
        if not isinstance(seq, int):
            return
        with self._cond:
            self._switches[seq] = switches
            while len(self._switches) > _KEEP_SWITCHES:
                self._switches.popitem(last=False)
            self._cond.notify_all()

    def decisions(self) -> dict[str, Decision]:
        """The latest decision per robot (what it must do now; watchdog stops included)."""
        with self._cond:
            return dict(self._latest)

    def messages(self) -> dict[str, dict[str, Any]]:
        """The latest decision message per robot, as JSON (with ``time`` and ``seq``)."""
        with self._cond:
            return {k: dict(v) for k, v in self._latest_msg.items()}

    def _agents(self, timeout: float) -> list[str]:
        if self.agents is None:
            self.agents = list(self.status(timeout)["robots"])
        return self.agents

    def wait_decisions(self, seq: int, timeout: float = 1.0) -> dict[str, Decision]:
        """The engine's decisions for observation ``seq`` (or a later one), one per robot;
        :class:`TimeoutError` when they have not all come within ``timeout`` seconds."""
        end = _time.monotonic() + timeout
        agents = self._agents(timeout)

        def ready() -> bool:
            for a in agents:
                e = self._engine.get(a)
                s = e[1].get("seq") if e is not None else None
                if not isinstance(s, int) or s < seq:
                    return False
            return True

        with self._cond:
            while not ready():
                left = end - _time.monotonic()
                if left <= 0:
                    missing = [a for a in agents if a not in self._engine]
                    raise TimeoutError(f"no decisions for observation {seq} from cell "
                                       f"{self.cell!r} within {timeout:g} s"
                                       + (f" (never heard from {missing})" if missing else ""))
                self._cond.wait(left)
            return {a: self._engine[a][0] for a in agents}

    def wait_switches(self, seq: int, timeout: float = 1.0) -> list[ModeSwitch]:
        """The mode switches of the tick that answered observation ``seq`` (``monitor=True``).
        Their ``time`` is the observation's (the publisher's clock)."""
        if self._msub is None:
            raise RuntimeError("RobotClient(..., monitor=True) receives the mode switches")
        end = _time.monotonic() + timeout
        with self._cond:
            while seq not in self._switches:
                left = end - _time.monotonic()
                if left <= 0:
                    raise TimeoutError(f"no monitor for observation {seq} from cell "
                                       f"{self.cell!r} within {timeout:g} s")
                self._cond.wait(left)
            return list(self._switches[seq])

    def on_decision(self, callback: Callable[[Decision, dict[str, Any]], Any]) -> None:
        """Call ``callback(decision, message)`` for every decision received (on a Zenoh
        thread: keep it short). Exceptions are counted in ``callback_errors``."""
        with self._cond:
            self._callbacks.append(callback)

    # -- status ---------------------------------------------------------------------------------

    def status(self, timeout: float = 2.0) -> dict[str, Any]:
        """The node's counters (a Zenoh get on ``reactask/<cell>/status``);
        :class:`TimeoutError` when no node answers within ``timeout`` seconds."""
        key = f"{self.prefix}/status"
        for reply in self.session.get(key, timeout=timeout):
            ok = reply.ok
            if ok is None:
                continue
            try:
                return json.loads(ok.payload.to_bytes())
            except ValueError:
                continue
        raise TimeoutError(f"no reactask node answered on {key} within {timeout:g} s")

    def wait_for_node(self, timeout: float = 10.0) -> dict[str, Any]:
        """:meth:`status`, retried until a node answers (it may still be starting)."""
        end = _time.monotonic() + timeout
        while True:
            left = end - _time.monotonic()
            try:
                return self.status(max(0.05, min(0.5, left)))
            except TimeoutError:
                if _time.monotonic() >= end:
                    raise TimeoutError(f"no reactask node for cell {self.cell!r} within "
                                       f"{timeout:g} s") from None
                _time.sleep(0.05)

    # -- lifecycle -----------------------------------------------------------------------------

    def close(self) -> None:
        try:
            self.session.close()
        except Exception:  # noqa: BLE001
            pass

    def __enter__(self) -> "RobotClient":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()
