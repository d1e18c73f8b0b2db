"""A cell over Zenoh: the kinematic world plays the robots and the sensors, a reactask node
decides. A stand-in for a real cell's bridge, and a check that the wire changes nothing.

    reactask serve stacking --cell demo                                        # terminal 1
    python examples/kinematic_cell.py --task stacking --scenario S-c --cell demo   # terminal 2

Every control period (``--dt``, paced at ``--speed`` × real time; 0 = as fast as the node
answers) the world's observation is published on ``reactask/<cell>/observation`` with a
sequence number; the world then steps with the node's decisions *for that observation* (so the
run is the same as a local ``reactask run``, tick for tick). If the node does not answer within
``--timeout`` seconds the robots hold still (HM) for that tick; after ``--give-up`` seconds of
no answers the run stops. The run ends when the task is complete (as in ``reactask run``) and
prints its outcome (with the hazards the evaluation measured); exit 0 when the task completed,
1 otherwise, 2 on a usage error.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from typing import Any

from reactask.core.model import TaskModel
from reactask.core.types import Tick
from reactask.deploy.client import RobotClient
from reactask.deploy.schema import decision_dict, stop_decision
from reactask.eval.runner import run_episode
from reactask.specs import find_scenario, find_task
from reactask.worlds.kinematic import KinematicWorld


class RemoteEngine:
    """What ``run_episode`` calls ``engine.step(obs)`` on: publish the observation, wait for the
    node's decisions (and mode switches) of that observation."""

    def __init__(self, client: RobotClient, model: TaskModel, *, speed: float, timeout: float,
                 give_up: float) -> None:
        self.client = client
        self.entities = list(model.entities)
        self.humans = list(model.human_names)
        self.agents = list(model.robot_names)
        self.rows = [model.index[a] for a in self.agents]
        self.speed = speed
        self.timeout = timeout
        self.give_up = give_up
        self.seq = 0
        self.timeouts = 0
        self._start: float | None = None
        self._silent_since: float | None = None
        self._grip = {a: False for a in self.agents}

    def __bool__(self) -> bool:  # run_episode's ``engine or Engine(spec)``
        return True

    def step(self, obs: Any) -> Tick:
        now = time.monotonic()
        if self._start is None:
            self._start = now - (obs.time / self.speed if self.speed > 0 else 0.0)
        if self.speed > 0:
            delay = self._start + obs.time / self.speed - now
            if delay > 0:
                time.sleep(delay)
        seq = self.seq
        self.seq += 1
        self.client.publish(obs, self.entities, self.humans, seq=seq)
        try:
            ds = self.client.wait_decisions(seq, self.timeout)
            switches = self.client.wait_switches(seq, self.timeout)
        except TimeoutError:
            self.timeouts += 1
            t = time.monotonic()
            self._silent_since = self._silent_since or t
            if t - self._silent_since > self.give_up:
                raise RuntimeError(f"the node has not answered for {self.give_up:g} s") from None
            # No answer in time: every robot holds where it is (what the node's watchdog would
            # say too); the tick is not the local run's any more.
            pos = obs.positions
            return Tick(tuple(stop_decision(a, pos[r].tolist(), self._grip[a], "no-decision")
                              for a, r in zip(self.agents, self.rows)), ())
        self._silent_since = None
        decisions = tuple(ds[a] for a in self.agents)
        for d in decisions:
            self._grip[d.agent] = d.grip
        return Tick(decisions, tuple(switches))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--task", default="stacking", help="A shipped task or a spec file "
                    "(the node must serve the same task).")
    ap.add_argument("--scenario", default=None, help="A shipped scenario or a scenario file.")
    ap.add_argument("--cell", default="demo", help="The cell's name (reactask/<cell>/...).")
    ap.add_argument("--port", type=int, default=7447, help="The node's loopback port.")
    ap.add_argument("--config", default=None, help="A Zenoh JSON5 configuration instead of "
                    "the loopback default.")
    ap.add_argument("--dt", type=float, default=0.01, help="Control period, simulated s.")
    ap.add_argument("--speed", type=float, default=1.0, help="Times real time (0: as fast as "
                    "the node answers).")
    ap.add_argument("--max-time", type=float, default=240.0, help="Simulated s before giving "
                    "up.")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--timeout", type=float, default=2.0, help="Seconds to wait for a tick's "
                    "decisions.")
    ap.add_argument("--give-up", type=float, default=10.0, help="Seconds without an answer "
                    "before the run stops.")
    ap.add_argument("--wait", type=float, default=15.0, help="Seconds to wait for the node.")
    ap.add_argument("--decisions", default=None, help="Write every tick's decisions here "
                    "(JSON lines).")
    ap.add_argument("--json", action="store_true", help="Print the outcome as JSON.")
    args = ap.parse_args(argv)
    if args.speed < 0 or args.dt <= 0:
        ap.error("--speed must be 0 or more and --dt positive")

    spec = find_task(args.task)
    scenario = find_scenario(args.scenario) if args.scenario else None
    model = TaskModel(spec)
    world = KinematicWorld(spec, scenario, dt=args.dt, seed=args.seed)
    client = RobotClient(args.cell, config=args.config, port=args.port,
                         agents=list(model.robot_names), monitor=True)
    log = open(args.decisions, "w", encoding="utf-8") if args.decisions else None
    try:
        try:
            status = client.wait_for_node(args.wait)
        except TimeoutError as e:
            print(f"error: {e} (is `reactask serve {args.task} --cell {args.cell}` running?)",
                  file=sys.stderr)
            return 2
        if status.get("task") != spec.name or status.get("robots") != list(model.robot_names):
            print(f"error: cell {args.cell!r} serves task {status.get('task')!r} with robots "
                  f"{status.get('robots')}, not {spec.name!r} with {list(model.robot_names)}",
                  file=sys.stderr)
            return 2
        remote = RemoteEngine(client, model, speed=args.speed, timeout=args.timeout,
                              give_up=args.give_up)

        def on_tick(t: float, tick: Tick) -> None:
            if log is not None:
                log.write(json.dumps({"time": t, "decisions": [decision_dict(d, t)
                                                                for d in tick.decisions]})
                          + "\n")

        t0 = time.monotonic()
        try:
            result = run_episode(spec, scenario, dt=args.dt, max_time=args.max_time,
                                 world=world, engine=remote, on_tick=on_tick)
        except RuntimeError as e:
            print(f"error: {e}", file=sys.stderr)
            return 1
        wall = time.monotonic() - t0
    finally:
        if log is not None:
            log.close()
        client.close()
    out = result.to_json()
    out.update({"cell": args.cell, "wall_s": round(wall, 3), "timeouts": remote.timeouts})
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        what = f"{spec.name}" + (f" {scenario.name}" if scenario else "")
        verdict = (f"complete in {result.sim_time:.2f} s simulated" if result.completed
                   else f"NOT complete: {result.failure}")
        if result.completed and not result.success:
            verdict += f" ({result.failure})"
        print(f"{what} over Zenoh (cell {args.cell}): {verdict}; {result.ticks} ticks in "
              f"{wall:.1f} s wall, {len(result.mode_switches)} mode switches, "
              f"{remote.timeouts} ticks without an answer")
    return 0 if result.completed else 1


if __name__ == "__main__":
    sys.exit(main())
