"""The benchmark of the engine's per-tick cost. A benchmark, never a timed test.

Targets (from the issue):

* ≤ 20 µs a step (``Engine.step``) on each of the paper's tasks (stacking, assembly, packing);
* ≥ 10× faster than the same logic as a py_trees behaviour tree
  (:mod:`reactask.baselines.pytrees_tree`) on the same observations;
* ≤ 5 ms a step at 1000 robots × 10 subtasks;
* over Zenoh (issue 5, :func:`deploy_bench`, only with ``run_bench(deploy=True)`` /
  ``reactask bench --deploy``): observation → decision p99 ≤ 2 ms at 1 kHz, no drops.

Timings depend on the machine, so nothing here asserts them: the tests check that the benchmark
runs and returns well-formed numbers, and :func:`format_bench` prints PASS/MISS against the
targets for a person to read.

Method:

* Paper tasks: one kinematic episode in automatic mode (``run_episode(spec)``, no scenario)
  records every observation the engine saw. These are replayed through a fresh
  ``Engine(spec)`` per repeat, and each ``engine.step(obs)`` is timed on its own with
  ``time.perf_counter_ns()``. The same observations are replayed through a fresh py_trees
  planner (``PyTreesPlanner.step``: observation handling plus ``root.tick_once()``). The engine is
  deterministic, so every replay makes the same decisions as the recorded run.
* Scaling: a synthetic task (:func:`scaling_spec`) with R robots, each with S pick-and-place
  subtasks on its own objects, robots on a 2 m grid so that none interacts with another, no
  collaboration terms. A kinematic world drives it for :data:`SCALING_TICKS` ticks at
  ``dt = 0.01`` (3 s of simulated time: every robot is in the middle of its first subtasks), the
  observations are recorded, and they are replayed through a fresh engine per repeat, timing
  ``engine.step`` only.
* Every figure is the **median over all timed steps of all repeats** (the steps of the repeats
  pooled, not a median of per-repeat medians).
* The garbage collector is disabled during each timed replay loop (``gc.disable()``, restored
  afterwards; ``gc.collect()`` before each loop) so that a collection, whose cost depends on
  everything else alive in the process, does not land in a step. The figures are the cost of
  the step itself. A control loop that keeps the collector on pays it too: ``Engine.step``
  turns the positions into one Python list per entity each tick, and at 1000 robots × 10
  subtasks (11 001 entities) those allocations trigger collections often enough to move the
  median and, much more, the tail (``gc.freeze()`` after building the engine helps).
"""

from __future__ import annotations

import datetime as _dt
import gc
import math
import os
import platform
import statistics
import sys
import time
from typing import Any, Callable, Sequence

import numpy as np

from ..core.engine import Engine
from ..core.task import HumanSpec, ObjectSpec, Pattern, RobotSpec, SubtaskSpec, TaskSpec
from ..core.types import Observation
from ..specs.registry import find_task
from ..worlds.kinematic import KinematicWorld
from .runner import RunResult, run_episode

PAPER_TASKS = ("stacking", "assembly", "packing")
DEFAULT_SCALING: tuple[tuple[int, int], ...] = ((1, 10), (10, 10), (100, 10), (1000, 10))
SCALING_TICKS = 300  # ticks driven for each scaling size (3 s at dt = 0.01)
SCALING_DT = 0.01

TARGET_STEP_US = 20.0  # per step on each paper task
TARGET_SPEEDUP = 10.0  # engine vs the py_trees tree
TARGET_SCALE_US = 5000.0  # per step at ...
TARGET_SCALE_SIZE = (1000, 10)  # ... 1000 robots x 10 subtasks

GRID = 2.0  # m between neighbouring robots of the scaling task


# -- recording --------------------------------------------------------------------------------

def record_episode(spec: TaskSpec, scenario: Any = None, *, dt: float = 0.01, seed: int = 0
                   ) -> tuple[list[Observation], RunResult]:
    """Run one kinematic episode (``run_episode``) and keep every observation the engine saw."""
    world = KinematicWorld(spec, scenario, dt=dt, seed=seed)
    observations: list[Observation] = []
    observe = world.observe

    def recording_observe() -> Observation:
        obs = observe()
        observations.append(obs)
        return obs

    world.observe = recording_observe  # type: ignore[method-assign]
    result = run_episode(spec, scenario, world=world)
    return observations, result


def drive(spec: TaskSpec, ticks: int, *, dt: float = SCALING_DT) -> list[Observation]:
    """Drive a kinematic world with the engine for ``ticks`` ticks; the observations seen."""
    world = KinematicWorld(spec, dt=dt)
    engine = Engine(spec)
    out = []
    for _ in range(ticks):
        obs = world.observe()
        out.append(obs)
        world.step(engine.step(obs).decisions)
    return out


# -- timing -----------------------------------------------------------------------------------

def _timed(step: Callable[[Observation], Any], observations: Sequence[Observation],
           out: list[int]) -> None:
    clock = time.perf_counter_ns
    append = out.append
    enabled = gc.isenabled()
    gc.disable()
    try:
        for obs in observations:
            t0 = clock()
            step(obs)
            append(clock() - t0)
    finally:
        if enabled:
            gc.enable()


def _time_fresh(make: Callable[[], Callable[[Observation], Any]],
                observations: Sequence[Observation], repeats: int) -> list[int]:
    times: list[int] = []
    for _ in range(max(1, repeats)):
        step = make()
        gc.collect()
        _timed(step, observations, times)
    return times


def time_engine(spec: TaskSpec, observations: Sequence[Observation], repeats: int) -> list[int]:
    """Per-step ``Engine.step`` times in ns, a fresh engine per repeat, all repeats pooled."""
    return _time_fresh(lambda: Engine(spec).step, observations, repeats)


def time_pytrees(spec: TaskSpec, observations: Sequence[Observation], repeats: int
                 ) -> list[int]:
    """Per-step times in ns of the py_trees baseline, a fresh tree per repeat, pooled."""
    from ..baselines.pytrees_tree import build_tree

    return _time_fresh(lambda: build_tree(spec).step, observations, repeats)


def _median_us(times_ns: Sequence[int]) -> float:
    return statistics.median(times_ns) / 1000.0


# -- the synthetic scaling task -----------------------------------------------------------------

def scaling_spec(robots: int, subtasks: int) -> TaskSpec:
    """R robots on a 2 m grid, each with S pick-and-place subtasks on its own objects.

    Each robot's objects lie on a ring of radius 0.22 m around the point below its home and go
    to a ring of radius 0.10 m (angles interleaved, so no object starts on another's target). No
    collaboration terms; one human (absent: no scenario).
    """
    if robots < 1 or subtasks < 1:
        raise ValueError("need at least one robot and one subtask")
    cols = max(1, math.ceil(math.sqrt(robots)))
    robot_specs = []
    objects = []
    for k in range(robots):
        bx, by = (k % cols) * GRID, (k // cols) * GRID
        home = (bx, by, 0.30)
        subs = []
        for i in range(subtasks):
            a = 2.0 * math.pi * i / subtasks
            b = a + math.pi / subtasks
            name = f"o{k}_{i + 1}"
            objects.append(ObjectSpec(name, (bx + 0.22 * math.cos(a), by + 0.22 * math.sin(a),
                                             0.02)))
            subs.append(SubtaskSpec(object=name, pattern=Pattern.PICK_AND_PLACE,
                                    target=(bx + 0.10 * math.cos(b), by + 0.10 * math.sin(b),
                                            0.02),
                                    label=f"place {name}"))
        robot_specs.append(RobotSpec(name=f"R{k}", home=home, subtasks=tuple(subs),
                                     base=(bx, by - 0.3, 0.0)))
    return TaskSpec(name=f"scaling_{robots}x{subtasks}", robots=tuple(robot_specs),
                    objects=tuple(objects), humans=(HumanSpec("H", (0.0, -1.0, 0.25)),),
                    description=f"synthetic: {robots} robots x {subtasks} pick-and-place "
                                f"subtasks, no interaction")


# -- machine ------------------------------------------------------------------------------------

def _cpu_model() -> str:
    found: dict[str, str] = {}
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as f:
            for line in f:
                key, sep, value = line.partition(":")
                key = key.strip().lower()
                if sep and value.strip() and key in ("model name", "hardware", "model",
                                                     "cpu model"):
                    found.setdefault(key, value.strip())
    except OSError:
        pass
    for key in ("model name", "cpu model", "hardware", "model"):
        if key in found:
            return found[key]
    return platform.processor() or platform.machine() or "unknown"


def machine_info() -> dict[str, Any]:
    try:
        from importlib.metadata import PackageNotFoundError, version

        pt = version("py_trees")
    except PackageNotFoundError:  # pragma: no cover - py_trees is needed for the baseline
        pt = "missing"
    return {
        "platform": platform.platform(),
        "python": platform.python_version(),
        "implementation": sys.implementation.name,
        "cpu": _cpu_model(),
        "cores": os.cpu_count(),
        "numpy": np.__version__,
        "py_trees": pt,
        "date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
    }


# -- the benchmark ------------------------------------------------------------------------------

def run_bench(*, repeats: int = 5,
              scaling: Sequence[tuple[int, int]] = DEFAULT_SCALING,
              progress: Callable[[str], None] | None = None,
              physics: bool = True, deploy: bool = False) -> dict[str, Any]:
    """Run the benchmark (see the module docstring); all times are median µs per step.

    Returns ``{"machine": {...}, "tasks": {name: {"step_us", "py_trees_us", "ticks"}},
    "scaling": [{"robots", "subtasks", "step_us"}, ...], "physics": {name: {"sim_s",
    "wall_s", "realtime_factor"}}}`` (``physics`` only when asked and mujoco is installed),
    and with ``deploy=True`` ``"deploy"``: :func:`deploy_bench` (a minute, two processes).
    """
    say = progress or (lambda msg: None)
    out: dict[str, Any] = {"machine": machine_info(), "tasks": {}, "scaling": []}
    for name in PAPER_TASKS:
        spec = find_task(name)
        observations, result = record_episode(spec)
        if not result.completed:
            raise RuntimeError(f"the {name} episode did not complete: {result.failure}")
        eng = _median_us(time_engine(spec, observations, repeats))
        tree = _median_us(time_pytrees(spec, observations, repeats))
        out["tasks"][name] = {"step_us": eng, "py_trees_us": tree, "ticks": len(observations)}
        say(f"{name}: {len(observations)} ticks, engine {eng:.1f} µs/step, "
            f"py_trees {tree:.1f} µs/step ({tree / eng:.1f}x)")
    for robots, subtasks in scaling:
        spec = scaling_spec(robots, subtasks)
        observations = drive(spec, SCALING_TICKS)
        us = _median_us(time_engine(spec, observations, repeats))
        del observations
        out["scaling"].append({"robots": robots, "subtasks": subtasks, "step_us": us})
        say(f"scaling {robots} robots x {subtasks} subtasks: engine {us:.1f} µs/step")
    if physics:
        out["physics"] = physics_speed(say)
        cases = physics_cases(say)
        if cases:
            out["physics_cases"] = cases
    if deploy:
        out["deploy"] = deploy_bench(progress=say)
    return out


PHYSICS_SECONDS = 15.0  # simulated seconds per task for the real-time factor
TARGET_REALTIME = 20.0  # issue 3: a closed-loop episode >= 20x faster than real time


def physics_speed(say: Callable[[str], None] = lambda msg: None) -> dict[str, Any]:
    """Real-time factor of a closed-loop MuJoCo episode (engine, IK, physics) per paper task:
    simulated seconds per wall-clock second over the first ``PHYSICS_SECONDS`` of automatic
    mode. Empty when the ``sim`` extra is not installed."""
    try:
        from ..worlds.mujoco.world import MujocoWorld
    except ImportError:
        return {}
    out: dict[str, Any] = {}
    for name in PAPER_TASKS:
        spec = find_task(name)
        world = MujocoWorld(spec)
        t0 = time.perf_counter()
        result = run_episode(spec, world=world, max_time=PHYSICS_SECONDS)
        wall = time.perf_counter() - t0
        factor = result.sim_time / wall if wall > 0 else math.inf
        out[name] = {"sim_s": round(result.sim_time, 2), "wall_s": round(wall, 3),
                     "realtime_factor": round(factor, 1)}
        say(f"physics {name}: {factor:.1f}x real time")
    return out


TARGET_CASES_S = 180.0  # issue 3: all 13 cases in physics in <= 3 minutes


def physics_cases(say: Callable[[str], None] = lambda msg: None) -> dict[str, Any]:
    """Every interaction case in MuJoCo, one after the other on one core: total wall time,
    simulated time, and whether each completed. Empty without the ``sim`` extra."""
    try:
        from ..worlds.mujoco.world import MujocoWorld
    except ImportError:
        return {}
    from ..specs.registry import find_scenario, scenario_names
    per: dict[str, Any] = {}
    t_all = time.perf_counter()
    for name in scenario_names():
        sc = find_scenario(name)
        spec = find_task(sc.task)
        t0 = time.perf_counter()
        r = run_episode(spec, sc, world=MujocoWorld(spec, sc), max_time=120.0)
        per[name] = {"success": r.success, "completed": r.completed,
                     "sim_s": round(r.sim_time, 2), "wall_s": round(time.perf_counter() - t0, 2)}
        say(f"physics case {name}: {'completed' if r.completed else 'NOT COMPLETED'}"
            f"{'' if r.success or not r.completed else ' with hazards'}, "
            f"{per[name]['wall_s']:.1f} s wall for {r.sim_time:.1f} s")
    wall = time.perf_counter() - t_all
    return {"cases": len(per), "wall_s": round(wall, 1),
            "sim_s": round(sum(c["sim_s"] for c in per.values()), 1),
            "all_success": all(c["success"] for c in per.values()),
            "all_completed": all(c["completed"] for c in per.values()), "per_case": per}


def _verdict(ok: bool) -> str:
    return "PASS" if ok else "MISS"


def format_bench(result: dict[str, Any]) -> str:
    """A plain-text table of :func:`run_bench`'s figures, with PASS/MISS against the targets."""
    m = result.get("machine", {})
    lines = [
        "reactask benchmark (median µs per step; a benchmark, not a test)",
        f"  {m.get('date', '?')}  {m.get('cpu', '?')} ({m.get('cores', '?')} cores)",
        f"  Python {m.get('python', '?')}, numpy {m.get('numpy', '?')}, "
        f"py_trees {m.get('py_trees', '?')}, {m.get('platform', '?')}",
        "",
        f"{'task':<10} {'ticks':>6} {'engine':>10} {'≤20 µs':>7} {'py_trees':>10} "
        f"{'speed-up':>9} {'≥10×':>5}",
    ]
    for name, r in result.get("tasks", {}).items():
        eng, tree = r["step_us"], r["py_trees_us"]
        speed = tree / eng if eng > 0 else math.inf
        lines.append(f"{name:<10} {r['ticks']:>6d} {eng:>10.1f} "
                     f"{_verdict(eng <= TARGET_STEP_US):>7} {tree:>10.1f} {speed:>8.1f}× "
                     f"{_verdict(speed >= TARGET_SPEEDUP):>5}")
    if result.get("scaling"):
        lines += ["", f"{'robots × subtasks':<18} {'engine µs':>11} {'µs/robot':>9} "
                      f"{'≤5 ms at 1000×10':>17}"]
        for r in result["scaling"]:
            size = (r["robots"], r["subtasks"])
            verdict = (_verdict(r["step_us"] <= TARGET_SCALE_US)
                       if size == TARGET_SCALE_SIZE else "—")
            lines.append(f"{r['robots']:>7d} × {r['subtasks']:<8d} {r['step_us']:>11.1f} "
                         f"{r['step_us'] / r['robots']:>9.2f} {verdict:>17}")
    if result.get("physics"):
        lines += ["", f"{'MuJoCo episode':<18} {'× real time':>11} {'≥20×':>5}"]
        for name, r in result["physics"].items():
            f = r["realtime_factor"]
            lines.append(f"{name:<18} {f:>11.1f} {_verdict(f >= TARGET_REALTIME):>5}")
    c = result.get("physics_cases")
    if c:
        done = c.get("all_completed", c.get("all_success"))
        lines += ["", f"all {c['cases']} cases in MuJoCo, one core: {c['wall_s']:.1f} s wall for "
                      f"{c['sim_s']:.1f} s simulated, "
                      f"{'all complete' if done else 'NOT all complete'} "
                      f"(≤{TARGET_CASES_S:.0f} s: "
                      f"{_verdict(c['wall_s'] <= TARGET_CASES_S and done)})"
                      + ("" if c.get("all_success", done) else
                         "; some with hazards (reactask run shows them)")]
    d = result.get("deploy")
    if d:
        lines += ["", f"Zenoh round trip, {d.get('task', '?')} on loopback, two processes, "
                      f"{d['rate_hz']:g} Hz for {d.get('duration_s', 0):g} s "
                      f"(observation published -> every robot's decision received):",
                  f"  p50 {d['p50_ms']:.3f} ms, p99 {d['p99_ms']:.3f} ms "
                  f"(≤{TARGET_DEPLOY_P99_MS:g} ms: {_verdict(d['p99_ms'] <= TARGET_DEPLOY_P99_MS)}),"
                  f" max {d.get('max_ms', float('nan')):.3f} ms; "
                  f"{d['drops']} dropped of {d['sent']} sent "
                  f"({_verdict(d['drops'] == 0)})"]
        if "publisher_late_p99_ms" in d:
            lines.append(f"  the publisher's own 1 ms sleeps ran late by p99 "
                         f"{d['publisher_late_p99_ms']:.3f} ms, max "
                         f"{d['publisher_late_max_ms']:.1f} ms (the machine's scheduling)")
    return "\n".join(lines)


TARGET_DEPLOY_P99_MS = 2.0  # issue 5: p99 <= 2 ms at 1 kHz, no drops
DEPLOY_WARMUP_S = 1.0  # observations published before the measured ones (not counted)
DEPLOY_GRACE_S = 1.0  # how long after the last one to wait for late decisions


def _free_port() -> int:
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def deploy_bench(rate_hz: float = 1000.0, duration: float = 60.0, port: int | None = None, *,
                 task: str = "assembly",
                 progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Latency of the Zenoh node: observation published -> decision received, on loopback.

    Two processes: ``reactask serve <task>`` (a subprocess) and this one, which publishes
    observations at ``rate_hz`` for ``duration`` seconds (after :data:`DEPLOY_WARMUP_S` of
    warm-up, not counted) through a :class:`reactask.deploy.client.RobotClient` and receives
    the decisions. Both ends of a latency are read in this process with one clock
    (``time.perf_counter_ns``): just before the observation is put, and when the last of its
    robots' decisions has been decoded by the client. A measured observation whose decisions
    have not all come :data:`DEPLOY_GRACE_S` after the last one was sent is a drop.

    The observations are those of a recorded automatic-mode episode of ``task`` (assembly: two
    robots, two decisions a tick), replayed in a loop, encoded before the clock starts; their
    times go on 0.01 s a tick. The publisher paces itself with ``time.sleep`` on an absolute
    schedule (a late one is sent at once, the rate is kept on average).

    Returns ``{"rate_hz", "p50_ms", "p99_ms", "drops", "sent", "received", "p90_ms",
    "p999_ms", "over_2ms", "max_ms", "mean_ms", "duration_s", "achieved_hz",
    "publisher_late_p99_ms", "publisher_late_max_ms", "task", "robots", "node"}`` (``node``: the
    node's counters at the end). ``publisher_late_*`` is how late the publisher put its
    observations against its schedule: a bare sleep loop's jitter, i.e. what the machine's
    scheduling alone costs, which bounds what the latencies can show.
    """
    import subprocess

    from ..deploy.client import NODE_STOPS, RobotClient
    from ..deploy.schema import encode_observation_of

    say = progress or (lambda msg: None)
    spec = find_task(task)
    observations, _ = record_episode(spec)
    engine = Engine(spec)
    entities, humans = engine.entities, engine.model.human_names
    agents = list(engine.model.robot_names)
    warm = int(round(rate_hz * DEPLOY_WARMUP_S))
    n = warm + int(round(rate_hz * duration))
    if n <= warm:
        raise ValueError("duration too short for the rate")
    payloads = []
    for k in range(n):
        o = observations[k % len(observations)]
        payloads.append(encode_observation_of(Observation(
            round(0.01 * k, 9), o.positions, o.valid, o.orientations, o.humans, o.stamps),
            entities, humans=humans, seq=k))
    port = port or _free_port()
    cell = f"bench{os.getpid()}"
    node = subprocess.Popen([sys.executable, "-m", "reactask.cli.main", "serve", task,
                             "--cell", cell, "--port", str(port), "--json"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    sent_ns = np.zeros(n, dtype=np.int64)
    recv_ns = np.zeros(n, dtype=np.int64)
    count = np.zeros(n, dtype=np.int16)
    n_agents = len(agents)
    clock = time.perf_counter_ns
    node_status: dict[str, Any] = {}
    try:
        with RobotClient(cell, port=port, agents=agents) as client:
            client.wait_for_node(30.0)

            def on_decision(d: Any, msg: dict[str, Any]) -> None:
                t = clock()
                seq = msg.get("seq")
                if d.reason in NODE_STOPS or not isinstance(seq, int) or not 0 <= seq < n:
                    return
                count[seq] += 1
                if count[seq] == n_agents:
                    recv_ns[seq] = t

            client.on_decision(on_decision, every=True)
            say(f"deploy: {task}, {rate_hz:g} Hz for {duration:g} s (+{DEPLOY_WARMUP_S:g} s "
                f"warm-up) on tcp/127.0.0.1:{port}")
            put = client.publish_raw
            period = 1e9 / rate_hz
            sleep = time.sleep
            start = clock() + 20_000_000
            enabled = gc.isenabled()
            gc.disable()
            try:
                for k in range(n):
                    target = start + int(k * period)
                    delay = target - clock()
                    if delay > 0:
                        sleep(delay / 1e9)
                    sent_ns[k] = clock()
                    put(payloads[k])
            finally:
                if enabled:
                    gc.enable()
            end = clock()
            wait_until = time.monotonic() + DEPLOY_GRACE_S
            while time.monotonic() < wait_until and not (count[warm:] >= n_agents).all():
                time.sleep(0.01)
            try:
                node_status = client.status(5.0)
            except TimeoutError:
                node_status = {}
    finally:
        node.terminate()
        try:
            node.communicate(timeout=10)
        except subprocess.TimeoutExpired:  # pragma: no cover
            node.kill()
            node.communicate()
    ok = count[warm:] >= n_agents
    scheduled = start + (np.arange(n, dtype=np.float64) * period).astype(np.int64)
    late_ms = np.maximum(sent_ns[warm:] - scheduled[warm:], 0) / 1e6
    lat_ms = (recv_ns[warm:][ok] - sent_ns[warm:][ok]) / 1e6
    measured = n - warm
    received = int(ok.sum())
    span_s = (end - sent_ns[warm]) / 1e9 if measured > 1 else 0.0
    out = {
        "rate_hz": float(rate_hz),
        "duration_s": float(duration),
        "task": task,
        "robots": agents,
        "sent": measured,
        "received": received,
        "drops": measured - received,
        "p50_ms": float(np.percentile(lat_ms, 50)) if received else math.nan,
        "p99_ms": float(np.percentile(lat_ms, 99)) if received else math.nan,
        "p90_ms": float(np.percentile(lat_ms, 90)) if received else math.nan,
        "p999_ms": float(np.percentile(lat_ms, 99.9)) if received else math.nan,
        "over_2ms": int((lat_ms > TARGET_DEPLOY_P99_MS).sum()),
        "max_ms": float(lat_ms.max()) if received else math.nan,
        "mean_ms": float(lat_ms.mean()) if received else math.nan,
        "achieved_hz": float(round(measured / span_s, 1)) if span_s > 0 else math.nan,
        # How late the publisher itself put its observations (its own scheduling): a stall of
        # the machine shows here as well as in the latencies.
        "publisher_late_p99_ms": float(np.percentile(late_ms, 99)),
        "publisher_late_max_ms": float(late_ms.max()),
        "node": {k: node_status.get(k) for k in ("ticks", "received", "rejected", "reasons",
                                                 "stale_stops")},
    }
    say(f"deploy: p50 {out['p50_ms']:.3f} ms, p99 {out['p99_ms']:.3f} ms, "
        f"{out['drops']} drops of {measured}")
    return out


def main() -> None:  # pragma: no cover - a convenience: python -m reactask.eval.bench
    t0 = time.perf_counter()
    result = run_bench(progress=lambda s: print(s, file=sys.stderr, flush=True))
    print(format_bench(result))
    print(f"\ntotal {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":  # pragma: no cover
    main()
