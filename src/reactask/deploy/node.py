"""The reactask node: the engine of one cell, served over Zenoh.

Keys (``<cell>`` names the cell, so several cells share one network without cross-talk)::

    reactask/<cell>/observation         in   schema.encode_observation (v1)
    reactask/<cell>/decision/<robot>    out  schema.encode_decision, one per robot per tick
    reactask/<cell>/modes               out  {"schema": "reactask.modes/1", "time", "seq",
                                              "modes": {robot: "AM" | "HM"}}
    reactask/<cell>/monitor             out  {"schema": "reactask.monitor/1", "time", "seq",
                                              "monitor": {robot: [one-hot m_k]},
                                              "switches": [mode switches of the tick]}
    reactask/<cell>/status              queryable: JSON counters (:meth:`ReactaskNode.status`)

The wire format is :mod:`reactask.deploy.schema`. ``time`` and ``seq`` of everything the node
publishes are those of the observation it answers (the publisher's clock), so a client matches
decisions to what it sent.

Default network: with ``config=None`` the node opens a router-mode session that listens on
``tcp/127.0.0.1:<port>`` (7447) **only**, with multicast scouting off
(:func:`reactask.deploy.session.loopback_config`); clients connect to it. Give a Zenoh JSON5 file
(or a ``zenoh.Config``) as ``config`` for anything else: other interfaces, TLS, access control.

Fail safe (a second layer, not a safety-rated function: docs/deploy.md), never down:

* **Watchdog.** A thread checks the age of the newest *accepted* observation (wall clock since it
  was received). Before the first one, or once it is older than ``max_age`` (0.2 s), the node
  publishes for every robot ``stop_decision(robot, hold, grip, reason)`` — mode HM, waiting,
  holding at the robot's last observed end-effector position with its gripper as last decided
  (an object held stays held) — with reason ``"no-observation"`` or ``"stale-observation"``, at
  ``stop_rate`` (20 Hz) until fresh data arrives. The first stop goes out ``max_age`` after the
  last observation; the stops carry the time and seq of the last accepted observation (null
  before the first).
* **Malformed input is dropped and counted**, never raised out of a Zenoh callback: every
  message that does not decode (:class:`SchemaError`), does not fit the task
  (:class:`ObservationError`) or does not move time forward is rejected, counted in
  ``status()["reasons"]`` under one of :data:`REJECT_REASONS`, and changes nothing.
* **Time must move as the wall clock does.** While the node is fresh (an observation accepted
  within ``max_age``), an observation whose time is not after the last accepted one's is
  rejected (``time-not-increasing``), and so is one whose time is ahead of it by more than the
  wall time elapsed since it plus :data:`MAX_LEAD` (``time-ahead``): one message from a clock
  far ahead can neither take the cell over nor lock the real stream out (it would otherwise
  make every later observation look old). Each step is compared with the last accepted one,
  so a replay faster than real time (``--speed 0``) passes.
* **A restarted publisher is picked up** (see :meth:`ReactaskNode._restart`): an observation
  whose time went back, or jumped ahead by more than the elapsed wall time plus ``MAX_LEAD``,
  is taken as a new time base only once the node has gone stale (nothing accepted for
  ``max_age``, so the watchdog already holds every robot). The engine keeps its state, and its
  clock continues from the last tick plus the wall time since it (an offset added to the
  publisher's time). A second, out-of-date or far-ahead publisher cannot take over a cell
  that is being served.
* **Several publishers: any report of a person wins.** A cell has one authoritative source of
  observations, or several whose reports of people are merged so that presence wins. A report
  in an accepted observation reaches the engine, whose own rule holds an absence for
  ``trigger.absent_hold`` after the last report of presence (engine time). A report in a
  message the engine never steps on — decoded, but refused for its time
  (``time-not-increasing``, ``time-ahead``) — is the node's: it remembers, per human, the wall
  time of the last such message that reported the human not absent (tracked or unknown), and
  an accepted observation that reports the human absent within ``trigger.absent_hold`` seconds
  (wall clock) after it is stepped with that human UNKNOWN (present and moving: every robot in
  HM), counted in ``presence_overrides``. So a second source that says "nobody here" never
  lets a robot move while another source sees a person, also when the other's clock makes all
  its messages refused.

The engine is guarded by one lock: Zenoh callbacks run on Zenoh's threads, the watchdog on its
own. Recorders (``.tick(obs, tick, engine)``, ``.close()``, e.g. :mod:`reactask.record`) are
called after each tick's decisions are out; an exception in one is counted
(``recorder_errors``) and never stops the node.
"""

from __future__ import annotations

import dataclasses
import json
import math
import threading
import time as _time
from collections import Counter
from typing import Any, Iterable

from ..core.engine import Engine, EngineOptions
from ..core.presence import in_cell
from ..core.task import TaskSpec
from ..core.types import Decision, Observation, ObservationError, Presence, Tick
from .schema import (MAX_MESSAGE_BYTES, SchemaError, decode_observation, encode_decision,
                     modes_dict, monitor_dict, stop_decision)
from .session import (DEFAULT_MAX_AGE, DEFAULT_PORT, cell_prefix, check_name, loopback_config,
                      open_session)

STATUS_SCHEMA = "reactask.status/1"
STOP_RATE_HZ = 20.0
NO_OBSERVATION = "no-observation"
STALE_OBSERVATION = "stale-observation"
WATCHDOG_REASONS = (NO_OBSERVATION, STALE_OBSERVATION)

# s: how far an observation's time may run ahead of the last accepted one beyond the wall time
# elapsed between them (while the node is fresh). Zenoh batches messages and this VM stalls for
# 30-95 ms twice a second, so arrival times lag publisher times by up to ~0.1 s, and a publisher
# whose own thread stalled sends a late burst; 1 s is ten times that, and still far below
# anything a wrong clock (a +1e6 s jump, a stamp in another epoch) produces.
MAX_LEAD = 1.0

#: Why an observation was rejected (the keys of ``status()["reasons"]``).
REJECT_REASONS = {
    "too-large": f"larger than {MAX_MESSAGE_BYTES} bytes",
    "not-json": "not UTF-8 JSON",
    "not-object": "JSON, but not an object",
    "wrong-schema": "no or another 'schema' than reactask.observation/1",
    "bad-time": "'time' missing, not a number, or not finite",
    "unknown-entity": "a pose or presence for a name the task does not have",
    "bad-field": "another field of the wrong type or shape",
    "time-not-increasing": "'time' not after the last accepted observation's",
    "time-ahead": f"'time' ahead of the last accepted observation's by more than the wall time "
                  f"since it plus {MAX_LEAD:g} s (while the node is fresh)",
    "observation-error": "the engine refused the observation",
    "engine-error": "the engine failed on the observation (every robot is stopped)",
    "malformed": "anything else that made decoding fail",
}


def reject_reason(e: SchemaError) -> str:
    """The :data:`REJECT_REASONS` key of a schema error."""
    f, msg = e.field, e.message
    if not f:
        if "larger than" in msg:
            return "too-large"
        if msg.startswith("not "):
            return "not-json"
        return "not-object"
    if f == "schema":
        return "wrong-schema"
    if f == "time":
        return "bad-time"
    if "no entity" in msg or "no such human" in msg:
        return "unknown-entity"
    return "bad-field"


class ReactaskNode:
    """The engine of one cell behind Zenoh keys ``reactask/<cell>/...`` (module docstring).

    Args:
        spec: the task.
        cell: the cell's name, one key chunk (letters, digits, ``_ - .``).
        config: a ``zenoh.Config``, a JSON5 file, or None for the loopback default (router mode,
            listening on ``tcp/127.0.0.1:<port>`` only, multicast scouting off).
        port: the loopback port when ``config`` is None.
        max_age: seconds after the newest accepted observation beyond which the robots are
            stopped (``stale-observation``).
        options: the engine's options.
        recorders: objects with ``.tick(obs, tick, engine)`` and ``.close()``.
        stop_rate: Hz at which the watchdog repeats its stops.

    The node runs from construction until :meth:`close` (also a context manager).
    """

    def __init__(self, spec: TaskSpec, cell: str, *, config: Any = None,
                 port: int = DEFAULT_PORT, max_age: float = DEFAULT_MAX_AGE,
                 options: EngineOptions | None = None, recorders: Iterable[Any] = (),
                 stop_rate: float = STOP_RATE_HZ) -> None:
        if not (isinstance(max_age, (int, float)) and math.isfinite(max_age) and max_age > 0):
            raise ValueError(f"max_age must be a positive number of seconds, got {max_age!r}")
        if not stop_rate > 0:
            raise ValueError(f"stop_rate must be positive, got {stop_rate!r}")
        self.spec = spec
        self.cell = cell
        self.prefix = cell_prefix(cell)
        self.max_age = float(max_age)
        self.stop_rate = float(stop_rate)
        self.engine = Engine(spec, options)
        self.robots = list(self.engine.model.robot_names)
        for r in self.robots:
            check_name(r, "robot")
        self._robot_rows = [self.engine.model.index[r] for r in self.robots]
        self._bounds = self.engine.model.bounds  # the cell
        self.recorders = list(recorders)
        self._clock = _time.monotonic
        self._lock = threading.Lock()
        self._closed = threading.Event()
        self._started = self._clock()
        # counters
        self.received = 0
        self.ticks = 0
        self.stale_stops = 0
        self.restarts = 0
        self.recorder_errors = 0
        self.reasons: Counter[str] = Counter()
        self._last_rejection: dict[str, Any] | None = None
        # the last accepted observation
        self._last_accept: float | None = None  # wall clock (monotonic) at receipt
        self._last_pub_time: float | None = None  # its time, the publisher's clock
        self._last_seq: int | None = None
        self._offset = 0.0  # engine time = publisher time + offset (changes on a restart)
        self._hold: dict[str, tuple[float, float, float] | None] = {r: None for r in self.robots}
        self._grip: dict[str, bool] = {r: False for r in self.robots}
        # the merge of several sources: per human, the wall clock (monotonic) of the last
        # message refused for its time (the engine never saw it) that reported them not absent
        self._reported: list[float | None] = [None] * len(self.engine.model.human_names)
        self.absent_hold = spec.trigger.absent_hold
        self.presence_overrides = 0

        self.session = open_session(config if config is not None
                                    else loopback_config(port, listen=True))
        try:
            self._declare()
        except Exception:
            self.session.close()
            raise
        self._watchdog = threading.Thread(target=self._watch, name=f"reactask-{cell}-watchdog",
                                          daemon=True)
        self._watchdog.start()

    # -- zenoh entities ----------------------------------------------------------------------

    def _declare(self) -> None:
        import zenoh

        s = self.session
        p = self.prefix
        self.keys = {"observation": f"{p}/observation", "decision": f"{p}/decision/<robot>",
                     "modes": f"{p}/modes", "monitor": f"{p}/monitor", "status": f"{p}/status"}
        # Zenoh's defaults: congestion control DROP (a stalled link never blocks the node; the
        # watchdog repeats its stops anyway) and batching (not ``express``: an express message
        # takes a whole slot of the transmit queue, and at 1 kHz on a loaded machine the queue
        # then overflows and drops; batched, it does not). Decisions go first (priority).
        self._decision_pubs = {r: s.declare_publisher(f"{p}/decision/{r}",
                                                      priority=zenoh.Priority.INTERACTIVE_HIGH)
                               for r in self.robots}
        self._modes_pub = s.declare_publisher(f"{p}/modes")
        self._monitor_pub = s.declare_publisher(f"{p}/monitor")
        self._queryable = s.declare_queryable(f"{p}/status", self._on_query)
        self._subscriber = s.declare_subscriber(f"{p}/observation", self._on_observation)

    # -- observations --------------------------------------------------------------------------

    def _on_observation(self, sample: Any) -> None:
        """The subscriber's callback (a Zenoh thread). Never raises."""
        now = self._clock()
        try:
            payload = sample.payload.to_bytes()
        except Exception:  # noqa: BLE001 - nothing from the wire may stop the node
            payload = None
        with self._lock:
            if self._closed.is_set():
                return
            self.received += 1
            try:
                self._handle(payload, now)
            except Exception as e:  # noqa: BLE001 - a bug here must not kill the callback
                self._reject("malformed", f"{type(e).__name__}: {e}")

    def _handle(self, payload: bytes | None, now: float) -> None:
        if payload is None:
            return self._reject("malformed", "no payload")
        if len(payload) > MAX_MESSAGE_BYTES:
            return self._reject("too-large", f"{len(payload)} bytes")
        try:
            obs, seq = decode_observation(payload, self.engine)
        except SchemaError as e:
            return self._reject(reject_reason(e), str(e))
        except ObservationError as e:
            return self._reject("observation-error", str(e))
        except Exception as e:  # noqa: BLE001
            return self._reject("malformed", f"{type(e).__name__}: {e}")
        t_pub = obs.time
        t = t_pub + self._offset
        late = not t > self.engine.state.time
        ahead = (not late and self._last_accept is not None
                 and t_pub - self._last_pub_time > now - self._last_accept + MAX_LEAD)
        if late or ahead:
            if not self._restart(t_pub, now):
                # The engine never sees this message: its report of a person is the merge's.
                self._note_presence(obs, now)
                age = now - (self._last_accept if self._last_accept is not None else now)
                return self._reject("time-not-increasing" if late else "time-ahead",
                                    f"time {t_pub!r} (seq {seq}) after {self._last_pub_time!r}"
                                    f" (seq {self._last_seq}) received {age:.3f} s ago")
            t = t_pub + self._offset
        if t != t_pub:
            stamps = obs.stamps + self._offset if obs.stamps is not None else None
            obs = dataclasses.replace(obs, time=t, stamps=stamps)
        obs, overrides = self._merge_presence(obs, now)
        try:
            tick = self.engine.step(obs)
        except ObservationError as e:
            return self._reject("observation-error", str(e))
        except Exception as e:  # noqa: BLE001 - e.g. a spec loop: stop everyone, keep serving
            self._reject("engine-error", f"{type(e).__name__}: {e}")
            self._publish_stops("engine-error")
            return
        self.ticks += 1
        self.presence_overrides += overrides
        self._last_accept = now
        self._last_pub_time = t_pub
        self._last_seq = seq
        pos = obs.positions
        valid = obs.valid
        for r, row in zip(self.robots, self._robot_rows):
            p = pos[row]
            # a pose the engine refuses as implausible must not become a stop's target
            if (valid is None or valid[row]) and in_cell(self._bounds, p):
                self._hold[r] = (float(p[0]), float(p[1]), float(p[2]))
        self._publish_tick(obs, tick, t_pub, seq)

    def _reject(self, reason: str, detail: str) -> None:
        self.reasons[reason] += 1
        self._last_rejection = {"reason": reason, "detail": detail[:200],
                                "uptime_s": round(self._clock() - self._started, 3)}

    def _note_presence(self, obs: Observation, now: float) -> None:
        """Remember ``now`` for every human a decoded message the engine will not step on
        reports not absent (tracked, or unknown: not mentioned at all included)."""
        for h, pr in enumerate(obs.humans or ()):
            if pr is not Presence.ABSENT:
                self._reported[h] = now

    def _merge_presence(self, obs: Observation, now: float) -> tuple[Observation, int]:
        """``obs`` with every human it reports absent, but that a refused message reported
        present within ``absent_hold`` seconds of wall time, made UNKNOWN (any report of a
        person wins: several sources of one cell never outvote a person); and how many were.

        Only refused messages count here: a report in an accepted one is the engine's to weigh,
        in the engine's time (its own ``absent_hold``). Counting it again in wall time would
        hold an absence of a faster-than-real-time replay for many times ``absent_hold`` of its
        time, and would hold every absence twice (the engine's hold starts when the override
        ends): the node would no longer decide as the same engine does locally."""
        humans = None
        for h, pr in enumerate(obs.humans or ()):
            if pr is not Presence.ABSENT:
                continue
            seen = self._reported[h]
            if seen is not None and now - seen <= self.absent_hold:
                if humans is None:
                    humans = list(obs.humans)
                humans[h] = Presence.UNKNOWN
        if humans is None:
            return obs, 0
        n = sum(a is not b for a, b in zip(humans, obs.humans))
        return dataclasses.replace(obs, humans=tuple(humans)), n

    def _restart(self, t_pub: float, now: float) -> bool:
        """Whether an observation whose time does not follow the last accepted one's starts a
        new time base (the publisher restarted, or its clock was set), and if so, shift the
        engine's clock.

        The rule: the time went *back* (not merely repeated), or jumped *ahead* by more than the
        wall time elapsed since the last accepted observation plus :data:`MAX_LEAD`, and the
        node is stale — nothing accepted for ``max_age`` — so every robot is already held by the
        watchdog's stops. Then the engine keeps its state and its clock goes on from the last
        tick by the wall time elapsed since then: ``offset = engine time of the last tick +
        elapsed - t_pub``. While the node is fresh the observation is refused instead
        (``time-not-increasing``, ``time-ahead``).

        Why this is the safe choice:

        * A restarted publisher (its clock from 0 again, or from wherever its new clock starts)
          has been silent while it restarted, so the node is stale by then and the robots hold;
          the restart costs no more than ``max_age`` of waiting. A live publisher, by contrast,
          keeps the node fresh, so another time base (a second publisher, a replay of an old
          log, a duplicate, one message from a clock far ahead) is rejected while the cell is
          being served, and cannot take it over, thrash the engine, or — ahead — make every
          later observation of the real stream look old. A publisher whose own clock jumps
          ahead is refused until the node goes stale, then taken as a new base.
        * Keeping the engine's state rather than resetting it keeps what the robots hold: a
          reset engine starts with every gripper open and would drop a carried object. What
          the engine does next is decided from the geometry it observes at every tick (which
          subtask is pending, the cut-point), so a cell that really started over is seen as
          objects off their targets, not as finished work. To start a new episode from scratch,
          restart the node.
        * The shifted clock keeps engine time strictly increasing and its gaps real (the
          person's motion estimators see the true elapsed time, not a jump back).
        """
        if self._last_accept is None or self._last_pub_time is None:
            return False
        elapsed = now - self._last_accept
        if not elapsed > self.max_age:
            return False
        back = t_pub < self._last_pub_time
        ahead = t_pub - self._last_pub_time > elapsed + MAX_LEAD
        if not (back or ahead):
            return False
        offset = self.engine.state.time + elapsed - t_pub
        if not t_pub + offset > self.engine.state.time:
            # a time so large that the offset swallows the elapsed time (float resolution):
            # no usable time base, refuse the message
            return False
        self._offset = offset
        self.restarts += 1
        return True

    def _publish_tick(self, obs: Observation, tick: Tick, t_pub: float, seq: int | None) -> None:
        for d in tick.decisions:
            self._decision_pubs[d.agent].put(encode_decision(d, t_pub, seq))
            self._grip[d.agent] = d.grip
        self._modes_pub.put(_json(modes_dict(tick.decisions, t_pub, seq)))
        self._monitor_pub.put(_json(monitor_dict(self.engine, tick.switches, t_pub, seq)))
        for rec in self.recorders:
            try:
                rec.tick(obs, tick, self.engine)
            except Exception:  # noqa: BLE001 - a recorder never stops the node
                self.recorder_errors += 1

    # -- the watchdog ----------------------------------------------------------------------------

    def _publish_stops(self, reason: str) -> None:
        stops: list[Decision] = []
        for r in self.robots:
            d = stop_decision(r, self._hold[r], self._grip[r], reason)
            self._decision_pubs[r].put(encode_decision(d, self._last_pub_time, self._last_seq))
            stops.append(d)
        self._modes_pub.put(_json(modes_dict(stops, self._last_pub_time, self._last_seq)))

    def _watch(self) -> None:
        """Sleep until the newest observation is ``max_age`` old; from then on, while nothing
        fresh comes, stop every robot ``stop_rate`` times a second."""
        period = 1.0 / self.stop_rate
        while not self._closed.is_set():
            with self._lock:
                if self._closed.is_set():
                    return
                if self._last_accept is None:
                    reason, wait = NO_OBSERVATION, period
                else:
                    due = self._last_accept + self.max_age - self._clock()
                    reason, wait = (STALE_OBSERVATION, period) if due < 0 else (None, due + 1e-3)
                if reason is not None:
                    try:
                        self._publish_stops(reason)
                        self.stale_stops += 1
                    except Exception:  # noqa: BLE001 - e.g. the session is closing
                        pass
            self._closed.wait(wait)

    # -- status ---------------------------------------------------------------------------------

    def status(self) -> dict[str, Any]:
        """The counters the ``status`` queryable answers with."""
        with self._lock:
            now = self._clock()
            age = None if self._last_accept is None else now - self._last_accept
            return {
                "schema": STATUS_SCHEMA,
                "cell": self.cell,
                "task": self.spec.name,
                "robots": list(self.robots),
                "healthy": age is not None and age <= self.max_age,
                "ticks": self.ticks,
                "received": self.received,
                "rejected": sum(self.reasons.values()),
                "stale_stops": self.stale_stops,
                "restarts": self.restarts,
                "presence_overrides": self.presence_overrides,
                "recorder_errors": self.recorder_errors,
                "last_tick_time": self._last_pub_time,
                "last_seq": self._last_seq,
                "last_observation_age_s": None if age is None else round(age, 6),
                "max_age_s": self.max_age,
                "uptime_s": round(now - self._started, 3),
                "reasons": dict(sorted(self.reasons.items())),
                "last_rejection": self._last_rejection,
                "key_prefix": self.prefix,
            }

    def _on_query(self, query: Any) -> None:
        try:
            query.reply(self.keys["status"], _json(self.status()))
        except Exception:  # noqa: BLE001 - a querier that went away
            pass

    # -- lifecycle --------------------------------------------------------------------------------

    def close(self) -> None:
        """Stop the watchdog, undeclare everything, close the session and the recorders."""
        if self._closed.is_set():
            return
        with self._lock:
            self._closed.set()
        self._watchdog.join(timeout=2.0)
        try:
            self.session.close()
        except Exception:  # noqa: BLE001
            pass
        for rec in self.recorders:
            try:
                rec.close()
            except Exception:  # noqa: BLE001
                self.recorder_errors += 1

    def __enter__(self) -> "ReactaskNode":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def run(self, duration: float = 0.0) -> None:
        """Serve for ``duration`` seconds (0: until KeyboardInterrupt or :meth:`close`)."""
        end = None if not duration else self._clock() + duration
        while not self._closed.is_set():
            left = 0.5 if end is None else min(0.5, end - self._clock())
            if left <= 0:
                return
            self._closed.wait(left)


def _json(d: dict[str, Any]) -> bytes:
    return json.dumps(d, separators=(",", ":")).encode()


__all__ = ["MAX_LEAD", "NO_OBSERVATION", "REJECT_REASONS", "STALE_OBSERVATION", "WATCHDOG_REASONS",
           "ReactaskNode", "reject_reason"]
