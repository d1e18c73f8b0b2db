"""Tier 3 in physics: the engine drives MuJoCo arms (issue 3, in progress: stacking so far)."""

import math

import pytest

pytest.importorskip("mujoco")
pytest.importorskip("mink")

from reactask.core import Mode  # noqa: E402
from reactask.eval.runner import run_episode  # noqa: E402
from reactask.specs import find_scenario, find_task  # noqa: E402
from reactask.worlds.mujoco.world import MujocoWorld  # noqa: E402

pytestmark = pytest.mark.slow


def test_stacking_completes_in_physics_with_every_phase_in_order():
    spec = find_task("stacking")
    r = run_episode(spec, world=MujocoWorld(spec), max_time=60)
    assert r.success, r.failure
    phases = [(s.subtask, s.phase) for s in r.segments("A1") if s.phase != "wait"]
    assert phases == [(i, p) for i in (1, 2, 3) for p in ("approach", "manipulate", "leave")]
    # the yellow brick rests on the two blue blocks, where the physics put it
    o3 = r.final_objects["O3"]
    assert math.dist(o3, (-0.04, 0.02, 0.06)) <= 0.01


@pytest.mark.parametrize("name", ["S-a", "S-c", "S-e", "S-f"])
def test_stacking_case_in_physics(name):
    sc = find_scenario(name)
    spec = find_task(sc.task)
    r = run_episode(spec, sc, world=MujocoWorld(spec, sc), max_time=90)
    assert r.success, r.failure
    back = [s for s in r.mode_switches if s.to is Mode.AM and s.features is not None]
    want = sc.expect.cut[-1]
    assert any(s.features == tuple(want["features"]) and s.cut_phase == want["cut_phase"]
               for s in back), [(s.features, s.cut_phase) for s in back]


def test_a_users_spec_without_arm_bases_runs_in_physics(tmp_path):
    from reactask.specs import load_task

    p = tmp_path / "handover.yaml"
    p.write_text("""
name: handover
objects:
  part: {position: [-0.3, 0.2, 0.02]}
robots:
  A1:
    home: [-0.25, -0.12, 0.3]
    subtasks:
      - {object: part, target: [0.0, 0.1, 0.02]}
  A2:
    home: [0.25, -0.12, 0.3]
    start: {until: "at_target(A1.1) and at_home(A1.1)"}
    subtasks:
      - {object: part, target: [0.3, 0.2, 0.02]}
""")
    spec = load_task(p)
    r = run_episode(spec, world=MujocoWorld(spec), max_time=40)
    assert r.success, r.failure
    assert math.dist(r.final_objects["part"], (0.3, 0.2, 0.02)) <= 0.01
