"""Run one episode: a world, the engine in the loop, and what happened, as a timeline."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

from ..core.engine import Engine
from ..core.task import TaskSpec
from ..core.types import Decision, Mode, ModeSwitch
from ..specs.scenario import Scenario
from ..worlds.kinematic import KinematicWorld


@dataclass
class Segment:
    agent: str
    subtask: int | None
    phase: str
    mode: str
    start: float
    end: float

    def as_dict(self) -> dict[str, Any]:
        return {"agent": self.agent, "subtask": self.subtask, "phase": self.phase,
                "mode": self.mode, "start": round(self.start, 4), "end": round(self.end, 4)}


@dataclass
class RunResult:
    task: str
    scenario: str | None
    success: bool
    sim_time: float
    timeline: list[Segment]
    mode_switches: list[ModeSwitch]
    ticks: int
    final_objects: dict[str, Any] = field(default_factory=dict)
    failure: str = ""
    metrics: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return {
            "task": self.task,
            "scenario": self.scenario,
            "success": self.success,
            "sim_time": round(self.sim_time, 4),
            "timeline": [s.as_dict() for s in self.timeline],
            "mode_switches": [switch_json(s) for s in self.mode_switches],
            "ticks": self.ticks,
            "failure": self.failure,
            "metrics": self.metrics,
        }

    def segments(self, agent: str) -> list[Segment]:
        return [s for s in self.timeline if s.agent == agent]


def switch_json(s: ModeSwitch) -> dict[str, Any]:
    return {"agent": s.agent, "time": round(s.time, 4), "to": s.to.value, "reason": s.reason,
            "features": list(s.features) if s.features is not None else None,
            "omega_h": list(s.omega_h) if s.omega_h is not None else None,
            "cut_subtask": s.cut_subtask, "cut_phase": s.cut_phase,
            "next_subtask": s.next_subtask}


class TimelineRecorder:
    """Turns per-tick decisions into contiguous (subtask, phase, mode) segments per robot."""

    def __init__(self) -> None:
        self.open: dict[str, Segment] = {}
        self.closed: list[Segment] = []

    def add(self, t: float, decisions: tuple[Decision, ...]) -> None:
        for d in decisions:
            label = d.phase_label
            key = (d.subtask, label, d.mode.value)
            seg = self.open.get(d.agent)
            if seg is not None and (seg.subtask, seg.phase, seg.mode) == key:
                continue
            if seg is not None:
                seg.end = t
                if seg.phase != "idle" and seg.end > seg.start:
                    self.closed.append(seg)
            self.open[d.agent] = Segment(d.agent, d.subtask, label, d.mode.value, t, t)

    def finish(self, t: float) -> list[Segment]:
        for seg in self.open.values():
            seg.end = t
            if seg.phase != "idle" and seg.end > seg.start:
                self.closed.append(seg)
        self.open = {}
        return sorted(self.closed, key=lambda s: (s.agent, s.start))


def final_targets(spec: TaskSpec) -> dict[str, tuple[tuple[float, float, float], str | None]]:
    """Per object, the target of the last subtask that handles it (and the frame it is in)."""
    out: dict[str, tuple[tuple[float, float, float], str | None]] = {}
    for r in spec.robots:
        for s in r.subtasks:
            out[s.object] = (s.target, s.relative_to)
    return out


def objects_at_targets(spec: TaskSpec, objects: dict[str, Any]) -> list[str]:
    """Objects that are in the world but not at their final target."""
    tol = spec.tolerances.target
    off = []
    for name, (tgt, rel) in final_targets(spec).items():
        p = objects.get(name)
        if p is None:
            continue
        if rel is not None:
            b = objects[rel]
            tgt = (b[0] + tgt[0], b[1] + tgt[1], b[2] + tgt[2])
        if math.dist(p, tgt) > tol:
            off.append(name)
    return off


STUCK_AFTER = 20.0  # s without any robot changing phase or mode, while not done


class ContactCounter:
    """Episodes of a hand touching a robot, and those that began with both moving: a moving
    robot touching a moving hand. (A hand-over that ends with both moving apart began with the
    hand still: it is a contact, not a hit.)"""

    def __init__(self, moving_speed: float) -> None:
        self.moving_speed = moving_speed
        self.open: dict[tuple[str, str], bool] = {}  # pair -> moved during the episode
        self.episodes = 0
        self.while_moving = 0

    def add(self, contacts: list[tuple[str, str, float]], robot_moving: dict[str, bool]
            ) -> None:
        now = {}
        for human, robot, speed in contacts:
            key = (human, robot)
            if key in self.open:
                now[key] = self.open[key]
            else:
                self.episodes += 1
                now[key] = speed > self.moving_speed and robot_moving.get(robot, True)
        for key, moved in self.open.items():
            if key not in now and moved:
                self.while_moving += 1
        self.open = now

    def close(self) -> None:
        self.while_moving += sum(1 for moved in self.open.values() if moved)
        self.open = {}


def episode_metrics(spec: TaskSpec, result: "RunResult", contacts: ContactCounter,
                    toppled: list[str]) -> dict[str, Any]:
    """The outcome of a run as measured (issue 3): success, contacts, drops, time, idling."""
    idle = {r.name: 0.0 for r in spec.robots}
    last_change = 0.0
    for s in result.timeline:
        if s.phase == "wait":
            idle[s.agent] += s.end - s.start
        last_change = max(last_change, s.start)
    dropped = [name for name, p in result.final_objects.items()
               if p is not None and p[2] < -0.02]  # below the table top: fell off
    return {
        "success": result.success,
        "cycle_time": round(result.sim_time, 3) if result.success else None,
        "idle_time": {k: round(v, 3) for k, v in idle.items()},
        "human_robot_contacts": contacts.episodes,
        "contacts_while_human_moving": contacts.while_moving,
        "dropped_objects": len(dropped),
        "toppled_objects": len(toppled),
        "stuck": (not result.success) and result.sim_time - last_change >= STUCK_AFTER,
    }


def run_episode(spec: TaskSpec, scenario: Scenario | None = None, *, dt: float = 0.01,
                max_time: float = 240.0, seed: int = 0, world: Any = None,
                engine: Engine | None = None, hand_noise: float = 0.0,
                on_tick: Callable[[float, Any], None] | None = None,
                on_step: Callable[[Any, Any, Engine], None] | None = None,
                progress: Callable[[float], None] | None = None) -> RunResult:
    """Tick ``engine`` against ``world`` (a kinematic world by default) until the task is done
    and the script has ended, or ``max_time`` of simulated time has passed.

    ``on_tick(t, tick)`` is called after each engine step; ``on_step(obs, tick, engine)`` too,
    with the observation the engine stepped on (for recorders: reactask.record)."""
    engine = engine or Engine(spec)
    world = world or KinematicWorld(spec, scenario, dt=dt, seed=seed, hand_noise=hand_noise)
    rec = TimelineRecorder()
    switches: list[ModeSwitch] = []
    counter = ContactCounter(spec.trigger.speed_on)
    watch_contacts = hasattr(world, "contacts")
    t = 0.0
    ticks = 0
    done_since: float | None = None
    success = False
    n_steps = int(math.ceil(max_time / world.dt))
    for n in range(n_steps):
        obs = world.observe()
        t = obs.time
        tick = engine.step(obs)
        ticks += 1
        rec.add(t, tick.decisions)
        switches.extend(tick.switches)
        if on_tick is not None:
            on_tick(t, tick)
        if on_step is not None:
            on_step(obs, tick, engine)
        if watch_contacts:
            counter.add(world.contacts(), {d.agent: d.mode is Mode.AM and not d.waiting
                                           and d.phase is not None for d in tick.decisions})
        all_done = all(d.reason == "done" and d.mode is Mode.AM for d in tick.decisions)
        if all_done and world.script_done and not objects_at_targets(spec,
                                                                     world.object_positions()):
            done_since = t if done_since is None else done_since
            if t - done_since >= 0.5:
                success = True
                break
        else:
            done_since = None
        if progress is not None and n % 100 == 0:
            progress(t)
        world.step(tick.decisions)
    failure = ""
    if not success:
        off = objects_at_targets(spec, world.object_positions())
        busy = [d.agent for d in tick.decisions if d.reason != "done"]
        failure = (f"not finished after {max_time:g} s: "
                   + (f"objects off target {off}; " if off else "")
                   + (f"robots still busy {busy}; " if busy else "")
                   + ("" if world.script_done else "the scripted person has not finished"))
    result = RunResult(task=spec.name, scenario=scenario.name if scenario else None,
                       success=success, sim_time=t, timeline=rec.finish(t),
                       mode_switches=switches, ticks=ticks,
                       final_objects=world.object_positions(), failure=failure.rstrip("; "))
    counter.close()
    toppled = world.toppled() if hasattr(world, "toppled") else []
    result.metrics = episode_metrics(spec, result, counter, toppled)
    return result
