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
            methods: Sequence[str] = DEFAULT_METHODS, max_time: float = 120.0,
            spec: Any = None) -> dict:
    """One episode: the drawn intervention and, per method, the outcome. ``spec``: the task
    already loaded (a campaign's worker runs the spec its driver hashed); by default ``task``
    is loaded here, once a process."""
    from ..specs.scenario import scenario_from_data
    from .interventions import draw_intervention
    from .runner import run_episode

    if spec is None:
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
        out["methods"][name] = {"success": bool(r.success), "completed": bool(r.completed),
                                "failure": r.failure, "metrics": r.metrics,
                                "hazards": [h for h in r.hazards
                                            if h["unsafe"] and h["kind"] != "ssm"]}
    return out


def _run_job(args: tuple) -> dict:
    return run_one(*args)


def mean_ci(values: Sequence[float], z: float = Z95) -> tuple[float | None, list | None]:
    """Mean and its normal-approximation 95 % interval (None without values; the interval is
    the mean itself for one value)."""
    n = len(values)
    if n == 0:
        return None, None
    m = sum(values) / n
    if n == 1:
        return round(m, 3), [round(m, 3), round(m, 3)]
    sd = math.sqrt(sum((v - m) ** 2 for v in values) / (n - 1))
    half = z * sd / math.sqrt(n)
    return round(m, 3), [round(m - half, 3), round(m + half, 3)]


def _quantile(values: Sequence[float], q: float) -> float | None:
    return round(float(np.quantile(np.asarray(values, dtype=float), q)), 4) if values else None


def summarize(records: list[dict], methods: Sequence[str]) -> dict[str, dict]:
    """Per method, the aggregate of the episodes (in episode order); see :func:`montecarlo`."""
    out = {}
    kinds = sorted({r["kind"] for r in records})
    n = len(records)
    for name in methods:
        res = [r["methods"][name] for r in records]
        k = sum(1 for x in res if x["success"])
        kc = sum(1 for x in res if x["completed"])
        mets = [x["metrics"] for x in res]
        idle = [sum(m["idle_time"].values()) for m in mets]
        cycle = [m["cycle_time"] for m in mets if m["cycle_time"] is not None]
        seps = [m["min_separation"] for m in mets if m["min_separation"] is not None]
        by_kind, by_kind_completed = {}, {}
        for kind in kinds:
            rs = [r["methods"][name] for r in records if r["kind"] == kind]
            by_kind[kind] = round(sum(x["success"] for x in rs) / len(rs), 4)
            by_kind_completed[kind] = round(sum(x["completed"] for x in rs) / len(rs), 4)
        idle_mean, idle_ci = mean_ci(idle)
        cycle_mean, cycle_ci = mean_ci(cycle)

        def total(key: str) -> int:
            return int(sum(m[key] for m in mets))

        out[name] = {
            "success_rate": round(k / n, 4) if n else 0.0,
            "success_ci95": [round(v, 4) for v in wilson(k, n)],
            "successes": k,
            "completed_rate": round(kc / n, 4) if n else 0.0,
            "completed_ci95": [round(v, 4) for v in wilson(kc, n)],
            "unsafe_contacts": total("unsafe_contacts"),
            "episodes_with_unsafe_contact": sum(1 for m in mets if m["unsafe_contacts"]),
            "midair_releases": total("midair_releases"),
            "tugs": total("tugs"),
            "order_violations": total("order_violations"),
            "contacts": total("human_robot_contacts"),
            "min_separation_p05": _quantile(seps, 0.05),
            "ssm_violation_s": round(sum(m["ssm_violation_time"] for m in mets) / n, 3)
            if n else None,
            "mean_idle_s": idle_mean,
            "mean_idle_ci95": idle_ci,
            "mean_cycle_s": cycle_mean,
            "mean_cycle_ci95": cycle_ci,
            "stuck": sum(1 for m in mets if m["stuck"]),
            "toppled": sum(1 for m in mets if m["toppled_objects"]),
            "dropped": sum(1 for m in mets if m["dropped_objects"]),
            "by_kind": by_kind,
            "by_kind_completed": by_kind_completed,
        }
    return out


def montecarlo(task: str, episodes: int, seed: int, world: str = "kinematic",
               workers: int | None = None, progress: Callable[[int, int], None] | None = None,
               methods: Sequence[str] | None = None, max_time: float = 120.0) -> dict:
    """Run ``episodes`` randomized interventions on ``task`` with each method.

    Returns, at the top level, one entry per method: success_rate (strict: completed with no
    unsafe contact, release in mid-air, tug or order violation; reactask.eval.hazards) with
    success_ci95 (Wilson) and successes; completed_rate and completed_ci95; the totals
    unsafe_contacts (and episodes_with_unsafe_contact), midair_releases, tugs,
    order_violations, contacts (every robot-person contact, hand-overs included);
    min_separation_p05 (the 5th percentile over episodes of the smallest robot-person distance
    while a robot moved, m); ssm_violation_s (mean seconds faster than ISO/TS 15066 SSM
    allows); mean_idle_s (the robots' summed idle time, mean over episodes; a stuck episode
    idles until ``max_time``) and mean_cycle_s (completed episodes; None if none), each with a
    95 % interval; stuck / toppled / dropped (episodes in which it happened); by_kind and
    by_kind_completed (rates per intervention kind). Also "task", "episodes", "seed",
    "world", "interventions" (kind -> count) and "failures" (each episode of "method" that was
    not a strict success: episode, kind, scenario, failure, completed, metrics, hazards).
    ``progress(done, total)`` is called as episodes finish.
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
    return result_of(name, seed, world, records, methods)


def result_of(task_name: str, seed: int, world: str, records: list[dict],
              methods: Sequence[str]) -> dict[str, Any]:
    """The Monte-Carlo result of ``records`` (:func:`run_one`'s, in episode order): the
    summary per method, the interventions drawn by kind, and the method's failures."""
    result: dict[str, Any] = {"task": task_name, "episodes": len(records), "seed": seed,
                              "world": world}
    result.update(summarize(records, methods))
    counts: dict[str, int] = {}
    for r in records:
        counts[r["kind"]] = counts.get(r["kind"], 0) + 1
    result["interventions"] = dict(sorted(counts.items()))
    # What defeats the method: every episode that is not a strict success.
    result["failures"] = [
        {"episode": r["episode"], "kind": r["kind"], "scenario": r["scenario"],
         "failure": m["failure"], "completed": m["completed"], "metrics": m["metrics"],
         "hazards": m["hazards"]}
        for r in records if (m := r["methods"].get("method")) is not None and not m["success"]]
    return result
