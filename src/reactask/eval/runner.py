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
from .hazards import HazardMonitor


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
    """One episode. ``completed``: every object at its final target, no robot busy, the script
    ended. ``success`` (strict): completed, and no unsafe contact, mid-air release, tug or order
    violation (:mod:`.hazards`); ``hazards`` lists every event with its time and reason."""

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
    completed: bool = False
    hazards: list[dict[str, Any]] = field(default_factory=list)

    def to_json(self) -> dict[str, Any]:
        return {
            "task": self.task,
            "scenario": self.scenario,
            "success": self.success,
            "completed": self.completed,
            "sim_time": round(self.sim_time, 4),
            "timeline": [s.as_dict() for s in self.timeline],
            "mode_switches": [switch_json(s) for s in self.mode_switches],
            "ticks": self.ticks,
            "failure": self.failure,
            "metrics": self.metrics,
            "hazards": self.hazards,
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


# What makes a completed run unsuccessful (strict success), in the order a failure names them.
HAZARD_COUNTS = ("unsafe_contacts", "midair_releases", "tugs", "order_violations")


def episode_metrics(spec: TaskSpec, result: "RunResult", hazards: HazardMonitor | None,
                    toppled: list[str]) -> dict[str, Any]:
    """The outcome of a run as measured on the world's ground truth (:mod:`.hazards`):
    strict success, completion, every hazard count, drops, time and idling."""
    idle = {r.name: 0.0 for r in spec.robots}
    last_change = 0.0
    for s in result.timeline:
        if s.phase == "wait":
            idle[s.agent] += s.end - s.start
        last_change = max(last_change, s.start)
    dropped = [name for name, p in result.final_objects.items()
               if p is not None and p[2] < -0.02]  # below the table top: fell off
    h = hazards.metrics() if hazards is not None else {}
    return {
        "success": result.success,
        "completed": result.completed,
        # None: not measured (a world without ground truth), never "none found"
        **{k: h.get(k) for k in HAZARD_COUNTS},
        "human_robot_contacts": h.get("human_robot_contacts"),
        "min_separation": h.get("min_separation"),
        "ssm_violation_time": h.get("ssm_violation_time"),
        "peak_contact_force": h.get("peak_contact_force", {}),
        "dropped_objects": len(dropped),
        "toppled_objects": len(toppled),
        "stuck": (not result.completed) and result.sim_time - last_change >= STUCK_AFTER,
        "cycle_time": round(result.sim_time, 3) if result.completed else None,
        "idle_time": {k: round(v, 3) for k, v in idle.items()},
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
    hazards = HazardMonitor(spec, world.dt) if hasattr(world, "truth") else None
    t = 0.0
    ticks = 0
    done_since: float | None = None
    success = False
    n_steps = int(math.ceil(max_time / world.dt))
    for n in range(n_steps):
        obs = world.observe()
        t = obs.time
        truth = world.truth() if hazards is not None else None
        tick = engine.step(obs)
        ticks += 1
        rec.add(t, tick.decisions)
        switches.extend(tick.switches)
        if on_tick is not None:
            on_tick(t, tick)
        if on_step is not None:
            on_step(obs, tick, engine)
        if hazards is not None:
            hazards.add(truth, tick.decisions, obs)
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
    completed = success
    if hazards is None:
        # A world without ground truth cannot show that the run was safe: no success (fail safe).
        success = False
        failure = ("completed, but " if completed else failure.rstrip("; ") + "; ") + \
            "hazards not measured (the world has no truth())"
    else:
        hazards.finish(t)
        counts = hazards.metrics()
        bad = [f"{counts[k]} {k.replace('_', ' ')}" for k in HAZARD_COUNTS if counts[k]]
        if bad:
            success = False
            failure = ("completed, but " if completed else failure.rstrip("; ") + "; ") + \
                ", ".join(bad)
    result = RunResult(task=spec.name, scenario=scenario.name if scenario else None,
                       success=success, sim_time=t, timeline=rec.finish(t),
                       mode_switches=switches, ticks=ticks,
                       final_objects=world.object_positions(), failure=failure.rstrip("; "),
                       completed=completed,
                       hazards=hazards.hazards_json() if hazards is not None else [])
    toppled = world.toppled() if hasattr(world, "toppled") else []
    result.metrics = episode_metrics(spec, result, hazards, toppled)
    return result
