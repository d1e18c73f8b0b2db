"""The robot side of a cell: publish observations to a reactask node, receive its decisions.

Example::

    with RobotClient("demo") as cell:              # connects to tcp/127.0.0.1:7447
        cell.wait_for_node()
        cell.publish_observation(0.0, {"A1": [0.4, 0.0, 0.3], "O1": [0.5, 0.1, 0.02]},
                                 humans={"H": "absent"}, seq=0)   # left out: unknown, HM
        d = cell.wait_decisions(0, timeout=1.0)["A1"]
        robot.move_to(d.target, gripper_closed=d.grip)   # or hold still when d.mode is HM
        now = cell.decisions()["A1"]   # later: the command now (a stop once stale)

``decisions()`` is what each robot must do *now*: the latest message (the node's watchdog stops
included) while it is fresh, else a stop made here — a robot whose latest decision came more than
``max_age`` ago (local monotonic clock) gets ``stop_decision(robot, None, last_grip,
"stale-decision")``, and a robot the client knows by name but never heard about gets
``"no-decision"``. Such a stop has mode HM and ``target`` None, which means *hold where you are
now*: the bridge keeps the arm where it is (nobody here knows a better position) and never
drives to a default; its ``grip`` is the last decided one (False when none was: keep the gripper
as it is). ``node_lost`` says the node itself is silent. ``wait_decisions(seq)`` waits for the
engine's answers to the observation ``seq`` (a stop, the node's or the client's, is never taken
for one).

``on_decision(callback)`` calls ``callback(decision, message)`` on one dispatcher thread per
client with the newest decision of each robot: when a callback is slower than the decisions
come, the ones it had no time for are skipped, never queued (a backlog would hand a robot a
decision seconds late), and the Zenoh thread that receives them is never held up.
"""

from __future__ import annotations

import json
import math
import threading
import time as _time
from collections import OrderedDict
from typing import Any, Callable, Mapping

from ..core.types import Decision, ModeSwitch, Observation
from .schema import (SchemaError, decision_from_dict, encode_observation,
                     encode_observation_of, stop_decision, switch_from_dict)
from .session import (DEFAULT_MAX_AGE, DEFAULT_PORT, _zenoh, cell_prefix, loopback_config,
                      open_session)

STALE_DECISION = "stale-decision"  # the robot's latest decision is older than max_age
NO_DECISION = "no-decision"  # no decision for the robot was ever received
CLIENT_STOPS = (STALE_DECISION, NO_DECISION)  # the stops decisions() makes itself
NODE_STOPS = (  # stops that are not answers of the engine: the node's own, and the client's
    "no-observation", "stale-observation", "engine-error") + CLIENT_STOPS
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
        max_age: seconds after which a robot's latest decision is stale (:meth:`decisions`
            then stops it) and the node is lost (:attr:`node_lost`). None: the node's own
            ``max_age_s``, from its status once :meth:`status` has been answered (0.2 s until
            then).
    """

    def __init__(self, cell: str, *, config: Any = None, port: int = DEFAULT_PORT,
                 agents: list[str] | None = None, monitor: bool = False,
                 block: bool = False, max_age: float | None = None) -> None:
        if max_age is not None and not (isinstance(max_age, (int, float))
                                        and not isinstance(max_age, bool)
                                        and math.isfinite(max_age) and max_age > 0):
            raise ValueError(f"max_age must be a positive number of seconds, got {max_age!r}")
        self.cell = cell
        self.prefix = cell_prefix(cell)
        self.agents = list(agents) if agents is not None else None
        self._max_age = float(max_age) if max_age is not None else None
        self._node_max_age: float | None = None  # from the node's status
        self._clock = _time.monotonic
        self._lock = threading.Lock()
        self._cond = threading.Condition(self._lock)  # decisions, switches arrived
        self._wake = threading.Condition(self._lock)  # the dispatcher has work, or must stop
        self._latest: dict[str, Decision] = {}
        self._latest_msg: dict[str, dict[str, Any]] = {}
        self._received_at: dict[str, float] = {}  # local monotonic clock, per robot
        self._last_received: float | None = None  # ... of the newest decision of any robot
        self._engine: dict[str, tuple[Decision, dict[str, Any]]] = {}
        self._switches: OrderedDict[int, list[ModeSwitch]] = OrderedDict()
        self._callbacks: list[Callable[[Decision, dict[str, Any]], Any]] = []
        self._every: list[Callable[[Decision, dict[str, Any]], Any]] = []  # on Zenoh's thread
        self._pending: dict[str, tuple[Decision, dict[str, Any]]] = {}  # for the dispatcher
        self._dispatcher: threading.Thread | None = None
        self._closing = False
        self.received = 0
        self.malformed = 0
        self.callback_errors = 0
        self.callback_calls = 0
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
        """Zenoh's thread: decode, store the latest per robot, wake whoever waits. It never
        runs a user callback (the dispatcher does), so a slow one cannot hold the stream up."""
        now = self._clock()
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
            self._received_at[d.agent] = now
            self._last_received = now
            if d.reason not in NODE_STOPS:
                self._engine[d.agent] = (d, msg)
            self._cond.notify_all()
            if self._callbacks:
                self._pending[d.agent] = (d, msg)  # replaces one the dispatcher had no time for
                self._wake.notify()
            every = list(self._every) if self._every else ()
        for cb in every:  # on_decision(..., every=True): measurements only
            try:
                cb(d, msg)
            except Exception:  # noqa: BLE001 - a user callback must not kill Zenoh's thread
                with self._cond:
                    self.callback_errors += 1

    def _dispatch(self) -> None:
        """The dispatcher thread: take the newest pending decision of each robot, call the
        callbacks outside the lock, repeat until :meth:`close`."""
        while True:
            with self._lock:
                while not self._pending and not self._closing:
                    self._wake.wait()
                if self._closing:
                    return
                batch = list(self._pending.values())
                self._pending.clear()
                callbacks = list(self._callbacks)
            for d, msg in batch:
                for cb in callbacks:
                    ok = True
                    try:
                        cb(d, msg)
                    except Exception:  # noqa: BLE001 - a user callback must not kill the thread
                        ok = False
                    with self._lock:
                        self.callback_calls += 1
                        self.callback_errors += not ok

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
        """What each robot must do *now*: its latest decision (the node's watchdog stops
        included) while fresh; else an HM stop made here, ``stop_decision(robot, None,
        last_grip, "stale-decision")`` when the latest came more than ``max_age`` ago (local
        monotonic clock), or ``"no-decision"`` for a robot known by name (``agents``, or learned
        from the node's status) of which nothing was ever received. ``target`` None means hold
        where you are now."""
        now = self._clock()
        max_age = self.max_age
        with self._cond:
            names = list(self.agents or ())
            names += [a for a in self._latest if a not in names]
            out = {}
            for a in names:
                d = self._latest.get(a)
                if d is None:
                    out[a] = stop_decision(a, None, False, NO_DECISION)
                elif now - self._received_at[a] > max_age:
                    out[a] = stop_decision(a, None, d.grip, STALE_DECISION)
                else:
                    out[a] = d
            return out

    @property
    def max_age(self) -> float:
        """Seconds after which a decision is stale: the constructor's ``max_age``, else the
        node's ``max_age_s`` once its status was answered, else 0.2."""
        if self._max_age is not None:
            return self._max_age
        if self._node_max_age is not None:
            return self._node_max_age
        return DEFAULT_MAX_AGE

    @property
    def last_decision_age(self) -> float | None:
        """Seconds since the newest decision of any robot was received (local monotonic clock),
        None before the first."""
        with self._cond:
            last = self._last_received
        return None if last is None else self._clock() - last

    @property
    def node_lost(self) -> bool:
        """True when no decision at all has been received within ``max_age`` (or ever): the
        node, or the way to it, is gone. A live node publishes at least its watchdog stops
        (20 Hz) even without observations, so silence means the node is not there. Every
        robot is then stopped by :meth:`decisions`; a bridge may also raise an alarm."""
        age = self.last_decision_age
        return age is None or age > self.max_age

    def messages(self) -> dict[str, dict[str, Any]]:
        """The latest decision message per robot, as JSON (with ``time`` and ``seq``)."""
        with self._cond:
            return {k: dict(v) for k, v in self._latest_msg.items()}

    def _agents(self, timeout: float) -> list[str]:
        if self.agents is None:
            self.status(timeout)  # learns the robots
            if self.agents is None:
                raise RuntimeError(f"the status of cell {self.cell!r} names no robots")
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

    def on_decision(self, callback: Callable[[Decision, dict[str, Any]], Any], *,
                    every: bool = False) -> None:
        """Call ``callback(decision, message)`` with the newest decision of each robot, on the
        client's dispatcher thread (started here on the first callback, stopped by
        :meth:`close`). A callback slower than the stream sees the newest decision when it is
        next called, not a queue of old ones: decisions it had no time for are skipped
        (``callback_calls`` counts the calls). Exceptions are counted in ``callback_errors``.

        ``every=True`` is for measurements (latency, drop counts) only: the callback runs on
        the Zenoh thread for every decision received, as it arrives. It must take
        microseconds: while it runs no other decision is received, ``decisions()`` included,
        and a slow one builds a backlog that hands the robots old decisions."""
        with self._cond:
            if self._closing:
                raise RuntimeError("the client is closed")
            if every:
                self._every.append(callback)
                return
            self._callbacks.append(callback)
            if self._dispatcher is None:
                self._dispatcher = threading.Thread(target=self._dispatch, daemon=True,
                                                    name=f"reactask-{self.cell}-callbacks")
                self._dispatcher.start()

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
                st = json.loads(ok.payload.to_bytes())
            except ValueError:
                continue
            self._learn(st)
            return st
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

    def _learn(self, st: Any) -> None:
        """Keep what a status says about the cell: its robots (when not given), its max_age."""
        if not isinstance(st, dict):
            return
        robots = st.get("robots")
        age = st.get("max_age_s")
        with self._cond:
            if self.agents is None and isinstance(robots, list) and all(
                    isinstance(r, str) for r in robots):
                self.agents = list(robots)
            if (isinstance(age, (int, float)) and not isinstance(age, bool)
                    and math.isfinite(age) and age > 0):
                self._node_max_age = float(age)

    # -- lifecycle -----------------------------------------------------------------------------

    def close(self) -> None:
        """Close the session, then stop the dispatcher (a callback running finishes first)."""
        try:
            self.session.close()
        except Exception:  # noqa: BLE001
            pass
        with self._lock:
            self._closing = True
            self._pending.clear()
            self._wake.notify_all()
            dispatcher = self._dispatcher
        if dispatcher is not None and dispatcher is not threading.current_thread():
            dispatcher.join(timeout=5.0)

    def __enter__(self) -> "RobotClient":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()
