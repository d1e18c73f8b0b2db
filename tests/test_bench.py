"""Tests for reactask.eval.bench and the py_trees baseline. Nothing here is timed: the
benchmark's figures depend on the machine and are for a person to read, never to assert."""

from __future__ import annotations

import math

import pytest

pytest.importorskip("py_trees")

from reactask.baselines import build_tree  # noqa: E402
from reactask.baselines.pytrees_tree import PyTreesPlanner  # noqa: E402
from reactask.core import Engine, Mode  # noqa: E402
from reactask.eval.bench import (format_bench, record_episode, run_bench,  # noqa: E402
                                 scaling_spec)
from reactask.eval.runner import run_episode  # noqa: E402
from reactask.specs import find_task  # noqa: E402


def _positive_finite(x: object) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) and x > 0


def _compress(seq: list) -> list:
    out: list = []
    for x in seq:
        if not out or out[-1] != x:
            out.append(x)
    return out


@pytest.fixture(scope="module")
def small_bench() -> dict:
    return run_bench(repeats=1, scaling=((2, 3),), physics=False)


def test_run_bench_returns_the_documented_shape(small_bench: dict) -> None:
    r = small_bench
    assert set(r) == {"machine", "tasks", "scaling"}
    m = r["machine"]
    for key in ("platform", "python", "cpu", "cores", "numpy", "date"):
        assert key in m and m[key], key
    assert set(r["tasks"]) == {"stacking", "assembly", "packing"}
    for name, t in r["tasks"].items():
        assert set(t) == {"step_us", "py_trees_us", "ticks"}, name
        assert _positive_finite(t["step_us"]) and _positive_finite(t["py_trees_us"]), name
        assert isinstance(t["ticks"], int) and t["ticks"] > 0, name
    assert len(r["scaling"]) == 1
    row = r["scaling"][0]
    assert set(row) == {"robots", "subtasks", "step_us"}
    assert (row["robots"], row["subtasks"]) == (2, 3)
    assert _positive_finite(row["step_us"])


def test_format_bench_is_a_table_with_verdicts(small_bench: dict) -> None:
    text = format_bench(small_bench)
    for name in ("stacking", "assembly", "packing"):
        assert name in text
    assert ("PASS" in text) or ("MISS" in text)
    assert "2 × 3" in text


def test_build_tree_has_the_documented_structure() -> None:
    import py_trees

    planner = build_tree(find_task("stacking"))
    assert isinstance(planner, PyTreesPlanner)
    root = planner.root
    assert isinstance(root, py_trees.composites.Parallel)
    assert isinstance(root.policy, py_trees.common.ParallelPolicy.SuccessOnAll)
    assert not root.policy.synchronise
    (robot,) = root.children
    assert isinstance(robot, py_trees.composites.Selector) and not robot.memory
    hm, subtasks = robot.children
    assert isinstance(hm, py_trees.composites.Sequence) and not hm.memory
    assert [type(c).__name__ for c in hm.children] == ["HumanMoving", "Stop"]
    assert isinstance(subtasks, py_trees.composites.Sequence) and subtasks.memory
    assert len(subtasks.children) == 5
    for s in subtasks.children:
        assert isinstance(s, py_trees.composites.Sequence) and s.memory
        assert [type(c).__name__ for c in s.children] == ["Approach", "Manipulate", "Leave"]


def test_pytrees_tree_follows_the_engine_on_stacking() -> None:
    """Fed the observations of an automatic-mode episode, the tree goes through the same
    (subtask, phase) sequence as the engine's decisions (consecutive duplicates compressed,
    the engine's 'waiting' flag ignored). O4 and O5 are never added without a scenario: the
    engine skips them and goes idle, the tree skips them too (its Approach guard)."""
    spec = find_task("stacking")
    observations, result = record_episode(spec)
    assert result.completed
    engine = Engine(spec)
    engine_seq = []
    hold = spec.trigger.absent_hold
    for obs in observations:
        (d,) = engine.step(obs).decisions
        # Automatic mode throughout, once the cell has been clear for absent_hold: no person
        # in this episode.
        assert (d.mode is Mode.AM) == (obs.time >= hold - 1e-9), (obs.time, d)
        if d.mode is Mode.AM:
            engine_seq.append((d.subtask, int(d.phase) if d.phase is not None else None))
    planner = build_tree(spec)
    tree_seq = []
    for obs in observations:
        ((agent, i, j),) = planner.step(obs)
        assert agent == "A1"
        assert (planner.outputs[0].mode == "AM") == (obs.time >= hold - 1e-9)
        if planner.outputs[0].mode == "AM":
            tree_seq.append((i, j))
    expected = [(i, j) for i in (1, 2, 3) for j in (1, 2, 3)] + [(None, None)]
    assert _compress(engine_seq) == expected
    assert _compress(tree_seq) == _compress(engine_seq)


def test_scaling_spec_completes_in_a_kinematic_episode() -> None:
    spec = scaling_spec(3, 4)
    assert len(spec.robots) == 3
    assert all(len(r.subtasks) == 4 for r in spec.robots)
    assert len(spec.objects) == 12
    result = run_episode(spec)
    assert result.completed, result.failure


def test_pytrees_tree_stops_while_a_human_moves_and_resumes() -> None:
    spec = find_task("stacking")
    planner = build_tree(spec)
    engine = Engine(spec)  # only to build observations by name
    still = {"A1": (0.0, -0.12, 0.30), "O1": (-0.22, 0.14, 0.02), "O2": (-0.12, 0.22, 0.02),
             "O3": (0.18, 0.16, 0.02)}
    t = 0.0

    def tick(hand=None):
        nonlocal t
        t += 0.01
        pos = dict(still)
        if hand is not None:
            pos["H"] = hand
        return planner.step(engine.observation(
            t, pos, humans={"H": "tracked" if hand is not None else "absent"}))

    held = 0
    while tick() is not None and planner.outputs[0].mode == "HM":  # the start: not clear yet
        held += 1
    assert held == pytest.approx(spec.trigger.absent_hold / 0.01, abs=1.01)
    assert tick() == [("A1", 1, 1)] and planner.outputs[0].mode == "AM"
    for n in range(10):  # 0.1 m/s > speed_on
        assert tick((0.001 * n, 0.5, 0.3)) == [("A1", 1, 1)]
        assert planner.outputs[0].mode == "HM"
    # Still: back to AM once the engine's estimator reads the hand as still (trigger.py). This
    # hand moved 9 mm in 0.1 s, all of it within the window of paper-notes N27, whose line and
    # parabola see that move; it is still once the speed estimate has stayed below speed_off for
    # settle, 0.71 s after it appeared (measured): no sooner than settle, and within 0.75 s.
    still_for = 0
    while planner.outputs[0].mode == "HM" and still_for < 150:
        tick((0.009, 0.5, 0.3))
        still_for += 1
    assert spec.trigger.settle / 0.01 <= 10 + still_for <= 75
    assert tick((0.009, 0.5, 0.3)) == [("A1", 1, 1)]


def test_physics_speed_reports_a_factor_per_task():
    pytest.importorskip("mujoco")
    from reactask.eval import bench

    old = bench.PHYSICS_SECONDS
    bench.PHYSICS_SECONDS = 0.5
    try:
        out = bench.physics_speed()
    finally:
        bench.PHYSICS_SECONDS = old
    assert set(out) == {"stacking", "assembly", "packing"}
    for r in out.values():
        assert r["sim_s"] > 0.4 and r["wall_s"] > 0 and r["realtime_factor"] > 0


def test_format_bench_reports_the_physics_cases_against_three_minutes():
    from reactask.eval.bench import format_bench

    base = {"machine": {}, "tasks": {}, "scaling": []}
    ok = dict(base, physics_cases={"cases": 13, "wall_s": 80.0, "sim_s": 500.0,
                                   "all_success": True, "per_case": {}})
    assert "(≤180 s: PASS)" in format_bench(ok)
    slow = dict(base, physics_cases={"cases": 13, "wall_s": 200.0, "sim_s": 500.0,
                                     "all_success": True, "per_case": {}})
    assert "(≤180 s: MISS)" in format_bench(slow)
    failed = dict(base, physics_cases={"cases": 13, "wall_s": 80.0, "sim_s": 500.0,
                                       "all_success": False, "per_case": {}})
    assert "NOT all complete" in format_bench(failed) and "MISS" in format_bench(failed)
