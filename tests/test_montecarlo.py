"""Randomized interventions and the Monte-Carlo comparison (issue 4, item 3)."""

import json
import math
import subprocess
import sys
from collections import Counter

import numpy as np
import pytest

from reactask.eval.interventions import KINDS, draw_intervention, kinds_for, nominal
from reactask.eval.methods import DEFAULT_METHODS as METHODS
from reactask.eval.montecarlo import montecarlo, wilson
from reactask.specs import find_task
from reactask.specs.scenario import check_scenario, scenario_from_data

TASKS = ("stacking", "assembly", "packing")
METHOD_KEYS = {"success_rate", "success_ci95", "completed_rate", "completed_ci95",
               "unsafe_contacts", "episodes_with_unsafe_contact", "midair_releases", "tugs",
               "order_violations", "min_separation_p05", "ssm_violation_s", "mean_idle_s",
               "mean_idle_ci95", "mean_cycle_s", "mean_cycle_ci95", "stuck", "toppled",
               "dropped", "by_kind", "by_kind_completed"}


# -- Wilson score interval ------------------------------------------------------------------


@pytest.mark.parametrize("k, n, lo, hi", [
    # p = k/n, z = 1.96: centre (p + z²/2n) / (1 + z²/n), half-width
    # z sqrt(p(1-p)/n + z²/4n²) / (1 + z²/n)
    (0, 10, 0.0, 0.2775),      # centre 0.13875, half 0.13875
    (5, 10, 0.2366, 0.7634),   # centre 0.5, half 0.2634
    (10, 10, 0.7225, 1.0),
    (1, 2, 0.0945, 0.9055),    # centre 0.5, half 0.4055
    (95, 100, 0.8883, 0.9785),
])
def test_wilson_interval_hand_worked(k, n, lo, hi):
    got = wilson(k, n)
    assert got[0] == pytest.approx(lo, abs=1e-4)
    assert got[1] == pytest.approx(hi, abs=1e-4)


def test_wilson_by_the_formula_and_edge_cases():
    z = 1.959963984540054
    k, n = 7, 20
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    assert wilson(k, n) == pytest.approx((centre - half, centre + half))
    assert wilson(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError):
        wilson(3, 2)


# -- the drawn interventions ----------------------------------------------------------------


@pytest.mark.parametrize("task", TASKS)
def test_drawn_scenarios_are_valid_for_the_task_and_cover_every_kind(task):
    spec = find_task(task)
    kinds = Counter()
    for s in range(300):
        kind, data = draw_intervention(spec, np.random.default_rng([11, s]))
        sc = scenario_from_data(data)
        check_scenario(sc, spec)  # raises on a name, trigger or point the task does not have
        assert sc.task == spec.name and sc.steps
        assert kind in kinds_for(spec)
        kinds[kind] += 1
        # every point is on the table, above its top
        table = spec.workspace["table"]
        cx, cy = table["center"][:2]
        sx, sy = table["size"][:2]
        for st in sc.steps:
            w = st.when
            if w.agent is not None:
                assert w.phase in ("approach", "manipulate", "leave") and w.subtask >= 1
            for a in st.actions:
                if a.kind == "wait":
                    assert 0 <= a.arg <= 3.0
                if a.kind == "move" and isinstance(a.arg, list):
                    x, y, z = a.arg
                    assert abs(x - cx) <= sx / 2 and abs(y - cy) <= sy / 2 and 0 < z <= 0.35
    assert set(kinds) == set(kinds_for(spec)), kinds
    assert ("add" in kinds) == (task == "stacking")  # only stacking declares present: false


@pytest.mark.parametrize("task", TASKS)
def test_every_kind_the_task_allows_can_be_drawn_on_demand(task):
    spec = find_task(task)
    for kind in kinds_for(spec):
        got, data = draw_intervention(spec, np.random.default_rng(5), kind=kind)
        assert got == kind
        check_scenario(scenario_from_data(data), spec)
    if task != "stacking":
        with pytest.raises(ValueError):
            draw_intervention(spec, np.random.default_rng(5), kind="add")
    assert set(KINDS) >= set(kinds_for(spec))


def test_draws_are_reproducible_from_the_generator_state():
    spec = find_task("packing")
    a = [draw_intervention(spec, np.random.default_rng([3, s])) for s in range(30)]
    b = [draw_intervention(spec, np.random.default_rng([3, s])) for s in range(30)]
    assert a == b
    assert len({json.dumps(d, sort_keys=True) for _, d in a}) == 30


def test_drawn_interventions_are_what_they_claim():
    """Checked against the nominal run, which every episode follows until the person comes
    in: a hand-over is triggered while the robot approaches, a take-over while it carries."""
    spec = find_task("stacking")
    nom = nominal(spec)
    assert nom.success
    seen = set()
    for s in range(200):
        kind, data = draw_intervention(spec, np.random.default_rng([1, s]))
        # issue 11: people who react to what they can see, with bell-shaped reaches
        assert data["motion"] == "minimum_jerk" and 0.5 <= data["speed"] <= 2.0
        for step in data["steps"]:
            when = step.get("when") or {}
            assert not {"agent", "subtask", "phase", "mode"} & set(when), (kind, when)
        first = data["steps"][0]
        acts = first["actions"]
        if kind == "take_over":  # in when they see the robot carry it, after a reaction time
            obj = next(a["grasp"] for a in acts if isinstance(a, dict) and "grasp" in a)
            assert first["when"]["sees"] == {"carrying": obj}
            assert 0.2 <= first["when"]["reaction"] <= 0.6
            assert acts[0] == {"wait": acts[0]["wait"]} and 0 <= acts[0]["wait"] <= 1.5
            assert acts[1] == "enter"
            assert data["steps"][1]["actions"][0]["move"].endswith(".target")
        else:  # in at a time: when the drawn phase begins in the nominal run, plus a delay
            assert first["when"]["time"] >= 0 and acts[0] == "enter"
        if kind == "hand_over":  # let go once the gripper is seen closed on it; else put it down
            second = data["steps"][1]
            obj = next(a["grasp"] for a in acts if isinstance(a, dict) and "grasp" in a)
            assert second["when"]["sees"] == {"gripper_on": obj}
            assert 0.2 <= second["when"]["reaction"] <= 0.6
            assert second["actions"] == ["release", "exit"]
            assert 6.0 <= second["patience"] <= 15.0
            assert second["otherwise"][0]["move"].endswith(".target")
        if kind == "add":
            assert any(isinstance(a, dict) and "add" in a for a in acts)
        if kind == "pass_by":
            assert not any(isinstance(a, dict) and ("grasp" in a or "add" in a) for a in acts)
        seen.add(kind)
    assert seen == set(KINDS)


# -- the Monte-Carlo comparison -------------------------------------------------------------


def test_small_run_has_the_json_shape():
    calls = []
    r = montecarlo("stacking", 6, 0, workers=1, progress=lambda d, n: calls.append((d, n)))
    assert calls[0] == (0, 6) and calls[-1] == (6, 6)
    assert {"task", "episodes", "seed", "world", "interventions", "failures"} <= set(r)
    assert (r["task"], r["episodes"], r["seed"], r["world"]) == ("stacking", 6, 0, "kinematic")
    assert sum(r["interventions"].values()) == 6
    for name in METHODS:
        m = r[name]
        assert METHOD_KEYS <= set(m)
        assert 0.0 <= m["success_rate"] <= 1.0
        lo, hi = m["success_ci95"]
        assert 0.0 <= lo <= m["success_rate"] <= hi <= 1.0
        assert set(m["by_kind"]) == set(r["interventions"])
        assert m["mean_idle_s"] >= 0
        assert m["mean_cycle_s"] is None or m["mean_cycle_s"] > 0
        assert m["completed_rate"] >= m["success_rate"]
        assert m["episodes_with_unsafe_contact"] <= m["unsafe_contacts"]
    # what defeats the method: every episode that is not a strict success
    assert len(r["failures"]) == 6 - r["method"]["successes"]
    for f in r["failures"]:
        assert {"episode", "kind", "scenario", "failure", "completed", "metrics",
                "hazards"} <= set(f)
        assert f["metrics"]["success"] is False
        assert f["completed"] == f["metrics"]["completed"]
        if f["completed"]:  # then a hazard made it fail, and it is listed
            assert f["hazards"] and "completed, but" in f["failure"]
    json.dumps(r)


def test_same_seed_same_result_whatever_the_number_of_workers():
    a = montecarlo("packing", 4, 7, workers=1)
    b = montecarlo("packing", 4, 7, workers=2)
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)
    c = montecarlo("packing", 4, 8, workers=1)
    assert c["interventions"] != a["interventions"] or c != a


def test_a_subset_of_methods_and_bad_arguments():
    r = montecarlo("stacking", 2, 0, workers=1, methods=["method", "stop_on_human"])
    assert "method" in r and "stop_on_human" in r and "omega1" not in r
    with pytest.raises(ValueError):
        montecarlo("stacking", 2, 0, methods=["nope"])
    with pytest.raises(ValueError):
        montecarlo("stacking", 0, 0)
    with pytest.raises(ValueError):
        montecarlo("stacking", 2, -1)


def test_cli_montecarlo_json():
    p = subprocess.run([sys.executable, "-m", "reactask.cli.main", "montecarlo", "stacking",
                        "--episodes", "4", "--seed", "1", "--json"],
                       capture_output=True, text=True, check=False, timeout=120)
    assert p.returncode == 0, p.stderr
    r = json.loads(p.stdout)
    assert r["episodes"] == 4 and r["seed"] == 1 and r["task"] == "stacking"
    assert set(METHODS) <= set(r)
    assert r == montecarlo("stacking", 4, 1, workers=1)


def test_cli_montecarlo_text_and_errors():
    p = subprocess.run([sys.executable, "-m", "reactask.cli.main", "montecarlo", "stacking",
                        "--episodes", "2", "--workers", "1"],
                       capture_output=True, text=True, check=False, timeout=120)
    assert p.returncode == 0, p.stderr
    for name in METHODS:
        assert name in p.stdout
    p = subprocess.run([sys.executable, "-m", "reactask.cli.main", "montecarlo", "stacking",
                        "--episodes", "0"], capture_output=True, text=True, check=False, timeout=60)
    assert p.returncode == 1 and "episodes" in p.stderr and "Traceback" not in p.stderr


def test_a_users_task_where_some_kinds_cannot_be_drawn(tmp_path):
    """A two-arm hand-on with one object: nothing is ever at a finished target that nobody
    works on, so "move away" finds no draw; the episode takes another kind instead of failing,
    and asking for that kind alone is a clear error."""
    import numpy as np

    from reactask.eval.interventions import draw_intervention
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
    r = montecarlo(str(p), 10, 2, workers=1)
    assert r["episodes"] == 10 and "move_away" not in r["interventions"]
    assert r["method"]["completed_rate"] == 1.0
    with pytest.raises(ValueError, match="move_away"):
        draw_intervention(load_task(p), np.random.default_rng(0), kind="move_away")
