"""Monte-Carlo runs: randomized human interventions against the baselines (issue 4).

Each episode draws one intervention (:func:`reactask.eval.interventions.draw_intervention`)
from a generator seeded by (seed, episode index) only, and runs that same scenario with each
method. Episodes run in parallel over processes; the result does not depend on how many.

Methods: :mod:`reactask.eval.methods` (by default the paper's method and three baselines,
:data:`~reactask.eval.methods.DEFAULT_METHODS`).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .methods import DEFAULT_METHODS, METHODS, engine_for, method_spec

WORLDS = ("kinematic", "mujoco")

Z95 = 1.959963984540054  # the 97.5 % quantile of the standard normal


def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval for ``k`` successes in ``n`` trials (95 % by default)."""
    if n <= 0:
        return (0.0, 1.0)
    if not 0 <= k <= n:
        raise ValueError(f"need 0 <= k <= n, got k={k}, n={n}")
    p = k / n
    z2 = z * z
    den = 1.0 + z2 / n
    mid = (p + z2 / (2 * n)) / den
    half = z * math.sqrt(p * (1.0 - p) / n + z2 / (4 * n * n)) / den
    return (max(0.0, mid - half), min(1.0, mid + half))


def episode_seed(seed: int, episode: int) -> tuple[np.random.Generator, int]:
    """The intervention generator and the world's seed of one episode: from (seed, episode)."""
    ss = np.random.SeedSequence([seed, episode])
    world_seed = int(ss.spawn(1)[0].generate_state(1)[0])
    return np.random.default_rng(ss), world_seed


_SPECS: dict[str, Any] = {}


def _spec(task: str):
    if task not in _SPECS:
        from ..specs import find_task

        _SPECS[task] = find_task(task)
    return _SPECS[task]


def run_one(task: str, episode: int, seed: int, world: str = "kinematic",
            methods: Sequence[str] = DEFAULT_METHODS, max_time: float = 120.0) -> dict:
    """One episode: the drawn intervention and, per method, the outcome."""
    from ..specs.scenario import scenario_from_data
    from .interventions import draw_intervention
    from .runner import run_episode

    spec = _spec(task)
    rng, world_seed = episode_seed(seed, episode)
    kind, data = draw_intervention(spec, rng)
    data = dict(data, name=f"mc-{seed}-{episode}-{kind}")
    sc = scenario_from_data(data)
    out: dict[str, Any] = {"episode": episode, "kind": kind, "scenario": data, "methods": {}}
    for name in methods:
        s = method_spec(spec, name)
        w = None
        if world == "mujoco":
            from ..worlds.mujoco.world import MujocoWorld

            w = MujocoWorld(s, sc, seed=world_seed)
        r = run_episode(s, sc, world=w, engine=engine_for(spec, name), max_time=max_time,
                        seed=world_seed)
        out["methods"][name] = {"success": bool(r.success), "failure": r.failure,
                                "metrics": r.metrics}
    return out


def _run_job(args: tuple) -> dict:
    return run_one(*args)


def summarize(records: list[dict], methods: Sequence[str]) -> dict[str, dict]:
    """Per method, the aggregate of the episodes (in episode order)."""
    out = {}
    kinds = sorted({r["kind"] for r in records})
    n = len(records)
    for name in methods:
        res = [r["methods"][name] for r in records]
        k = sum(1 for x in res if x["success"])
        lo, hi = wilson(k, n)
        moving = [x["metrics"]["contacts_while_human_moving"] for x in res]
        idle = [sum(x["metrics"]["idle_time"].values()) for x in res]
        cycle = [x["metrics"]["cycle_time"] for x in res if x["success"]]
        idle_ok = [v for v, x in zip(idle, res) if x["success"]]
        by_kind = {}
        for kind in kinds:
            ks = [r["methods"][name]["success"] for r in records if r["kind"] == kind]
            by_kind[kind] = round(sum(ks) / len(ks), 4)
        out[name] = {
            "success_rate": round(k / n, 4) if n else 0.0,
            "success_ci95": [round(lo, 4), round(hi, 4)],
            "successes": k,
            "contacts_while_human_moving": int(sum(moving)),
            "episodes_with_contact_while_moving": sum(1 for v in moving if v > 0),
            "contacts": int(sum(x["metrics"]["human_robot_contacts"] for x in res)),
            "mean_idle_s": round(sum(idle) / n, 3) if n else None,
            "mean_idle_success_s": round(sum(idle_ok) / len(idle_ok), 3) if idle_ok else None,
            "mean_cycle_s": round(sum(cycle) / len(cycle), 3) if cycle else None,
            "stuck": sum(1 for x in res if x["metrics"]["stuck"]),
            "toppled": sum(1 for x in res if x["metrics"]["toppled_objects"]),
            "dropped": sum(1 for x in res if x["metrics"]["dropped_objects"]),
            "by_kind": by_kind,
        }
    return out


def montecarlo(task: str, episodes: int, seed: int, world: str = "kinematic",
               workers: int | None = None, progress: Callable[[int, int], None] | None = None,
               methods: Sequence[str] | None = None, max_time: float = 120.0) -> dict:
    """Run ``episodes`` randomized interventions on ``task`` with each method.

    Returns, at the top level, one entry per method (success_rate, success_ci95 (Wilson),
    successes, contacts_while_human_moving (total), episodes_with_contact_while_moving,
    contacts (every hand-robot contact, total), mean_idle_s (the robots' summed idle time, mean
    over episodes; a stuck episode idles until ``max_time``), mean_idle_success_s (the same over
    the method's successful episodes), mean_cycle_s (successful episodes; None if none),
    stuck / toppled / dropped (episodes in which it happened), by_kind (success rate per
    intervention kind)), and "task", "episodes", "seed", "world", "interventions" (kind ->
    count) and "failures" (each episode of "method" that did not complete or touched a moving
    hand: episode, kind, scenario, failure, completed, metrics). ``progress(done, total)`` is called as episodes finish.
    """
    methods = tuple(methods) if methods is not None else DEFAULT_METHODS
    for m in methods:
        if m not in METHODS:
            raise ValueError(f"unknown method {m!r}; methods are {', '.join(METHODS)}")
    if world not in WORLDS:
        raise ValueError(f"unknown world {world!r}; worlds are {', '.join(WORLDS)}")
    if episodes < 1:
        raise ValueError(f"episodes must be at least 1, got {episodes}")
    if seed < 0:
        raise ValueError(f"seed must be >= 0, got {seed}")
    spec = _spec(task)
    name = spec.name
    if workers is None:
        workers = os.cpu_count() or 1
    workers = max(1, min(int(workers), episodes))
    jobs = [(task, e, seed, world, methods, max_time) for e in range(episodes)]
    records: list[dict] = []
    if progress is not None:
        progress(0, episodes)
    if workers == 1:
        for job in jobs:
            records.append(_run_job(job))
            if progress is not None:
                progress(len(records), episodes)
    else:
        import multiprocessing

        # spawn: no fork of a process that may run threads (a progress bar, MuJoCo's GL)
        ctx = multiprocessing.get_context("spawn")
        with ctx.Pool(workers) as pool:
            for rec in pool.imap_unordered(_run_job, jobs):
                records.append(rec)
                if progress is not None:
                    progress(len(records), episodes)
    records.sort(key=lambda r: r["episode"])
    result: dict[str, Any] = {"task": name, "episodes": episodes, "seed": seed, "world": world}
    result.update(summarize(records, methods))
    counts: dict[str, int] = {}
    for r in records:
        counts[r["kind"]] = counts.get(r["kind"], 0) + 1
    result["interventions"] = dict(sorted(counts.items()))
    # What defeats the method: an episode it did not complete, or one in which it touched a
    # moving hand (issue 4 asks for both: complete, and no such contact).
    failures = []
    for r in records:
        m = r["methods"].get("method")
        if m is None:
            continue
        hits = m["metrics"]["contacts_while_human_moving"]
        if m["success"] and not hits:
            continue
        why = m["failure"] if not m["success"] else ""
        if hits:
            why = (why + "; " if why else "") + f"{hits} contact(s) with a moving hand"
        failures.append({"episode": r["episode"], "kind": r["kind"], "scenario": r["scenario"],
                         "failure": why, "completed": bool(m["success"]),
                         "metrics": m["metrics"]})
    result["failures"] = failures
    return result
