"""Would the evaluation notice if a hazard rule were removed? Each rule of
reactask.eval.hazards, taken out (monkeypatched), and a run whose hazard it is: the count drops
to 0 (so the positive tests in test_hazards.py and test_scenarios.py depend on it). And the
rule's fail-safe side: geometry that is not finite is an unsafe contact, never a clear cell."""

import math
from pathlib import Path

import pytest

from reactask.eval import hazards as H
from reactask.eval.hazards import HazardMonitor
from reactask.eval.methods import engine_for
from reactask.eval.runner import run_episode
from reactask.specs import find_scenario, find_task
from reactask.worlds.bodies import Body
from reactask.worlds.truth import PersonTruth, RobotTruth, Truth

HERE = Path(__file__).parent


def _metrics(task, scenario, method="method"):
    spec = find_task(task)
    sc = find_scenario(scenario if "/" not in str(scenario) else HERE / scenario)
    return run_episode(spec, sc, engine=engine_for(spec, method), max_time=60).metrics


# name -> (what to patch, run, metric)
MUTANTS = {
    "no hand-over test": (lambda mp: mp.setattr(HazardMonitor, "_not_handover",
                                                lambda self, *a: ("", True)),
                          ("stacking", "S-e", "paper"), "unsafe_contacts"),
    "every release supported": (lambda mp: mp.setattr(HazardMonitor, "_unsupported",
                                                      lambda self, obj, truth: None),
                                ("stacking", "scenarios/hz-midair.yaml"), "midair_releases"),
    "no tug rule": (lambda mp: (mp.setattr(H, "TUG_STRETCH", math.inf),
                                mp.setattr(H, "TUG_MOVE", math.inf)),
                    ("stacking", "scenarios/hz-tug.yaml", "no_trigger"), "tugs"),
    "no order gates": (lambda mp: mp.setattr(HazardMonitor, "_gate",
                                             staticmethod(lambda *a: None)),
                       ("packing", "P-a", "no_collaboration"), "order_violations"),
    "no SSM limit": (lambda mp: mp.setattr(H, "allowed_speed", lambda *a: math.inf),
                     ("stacking", "S-e"), "ssm_violation_time"),
}


@pytest.mark.parametrize("name", sorted(MUTANTS))
def test_each_hazard_rule_is_what_finds_its_hazard(name, monkeypatch):
    patch, run, key = MUTANTS[name]
    assert _metrics(*run)[key] > 0, f"{name}: the run has no such hazard to begin with"
    patch(monkeypatch)
    assert _metrics(*run)[key] == 0, f"{name}: still found without the rule"


def test_nan_geometry_is_an_unsafe_contact_not_a_clear_cell():
    spec = find_task("stacking")
    mon = HazardMonitor(spec, 0.01)
    nan = (math.nan, math.nan, math.nan)
    robot = RobotTruth("A1", lambda: Body(("gripper",), (nan,), (nan,), (0.04,)), nan, 0.0,
                       False, None)
    hand = (0.0, 0.3, 0.1)
    person = PersonTruth("H", True, lambda: Body(("hand",), (hand,), (hand,), (0.04,)), hand, 0.0,
                         None)
    for n in range(3):
        mon.add(Truth(0.01 * (n + 1), (robot,), (person,), {}), ())
    mon.finish(0.04)
    m = mon.metrics()
    assert m["unsafe_contacts"] == 1
    (ev,) = [h for h in mon.hazards_json() if h["kind"] == "contact"]
    assert ev["unsafe"] and ev["reason"].startswith("not finite")
    # the same with an infinite speed
    mon = HazardMonitor(spec, 0.01)
    ok = RobotTruth("A1", lambda: Body(("gripper",), ((0, -0.1, 0.3),), ((0, -0.1, 0.2),),
                                       (0.04,)), (0, -0.1, 0.2), math.inf, False, None)
    mon.add(Truth(0.01, (ok,), (person,), {}), ())
    assert mon.metrics()["unsafe_contacts"] == 1


class _NoTruth:
    """A world that gives no ground truth (a user's own, say)."""

    def __init__(self, world):
        self._w = world

    def __getattr__(self, name):
        if name == "truth":
            raise AttributeError(name)
        return getattr(self._w, name)


def test_a_world_without_ground_truth_is_never_a_success():
    from reactask.worlds.kinematic import KinematicWorld

    spec = find_task("stacking")
    r = run_episode(spec, world=_NoTruth(KinematicWorld(spec)))
    assert r.completed and not r.success
    assert "hazards not measured" in r.failure
    assert r.metrics["unsafe_contacts"] is None  # not measured, not "none"
