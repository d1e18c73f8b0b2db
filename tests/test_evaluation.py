"""Issue 4: Tables II-IV from simulation, the ablations of Sec. V.F, and the engine options
behind them (the ablations and baselines are options of the pure core)."""

import subprocess
import sys

import pytest

from reactask.core import Engine, EngineOptions, Mode
from reactask.eval.ablate import ablations, load_ablations
from reactask.eval.runner import run_episode
from reactask.eval.tables import paper_tables, pick
from reactask.specs import find_scenario, find_task
from reactask.specs.paper_tables import ROWS
from reactask.specs.registry import scenario_names
from reactask.specs.scenario import PaperRowRef


@pytest.fixture(scope="module")
def kin_tables():
    return paper_tables("kinematic")


def test_tables_have_every_row_of_the_paper_in_its_order(kin_tables):
    assert [r["case"] for r in kin_tables["rows"]] == [p.case for p in ROWS]
    for r in kin_tables["rows"]:
        assert set(r["omega_h"]) == {"1", "2", "3"} and len(r["phases"]) == 3
        assert len(r["features"]) == 4 and all(v in (0, 1) for v in r["features"])


def test_tables_compute_the_cut_points_from_what_was_observed(kin_tables):
    # S-(c) is the case where the matrices disagree: Ω_H^1 and Ω_H^2 continue (j = 2), only
    # Ω_H^3, which sees f4, takes O3 back (j = 1)
    sc = next(r for r in kin_tables["rows"] if r["case"] == "S-(c)")
    assert sc["features"] == [1, 0, 1, 1]
    assert sc["omega_h"] == {"1": [0, 1, 0], "2": [0, 1, 0], "3": [1, 0, 0]}
    assert sc["phases"] == [2, 2, 1] and sc["matches_paper"]


def test_a_row_is_the_switch_its_scenario_expects():
    """Where a scenario asserts a cut (expect.cut) on the switch a table row refers to, the
    row reports exactly that cut: rows and expectations cannot drift apart."""
    checked = 0
    for name in scenario_names():
        sc = find_scenario(name)
        spec = find_task(sc.task)
        r = run_episode(spec, sc, max_time=120)
        cuts = [s for s in r.mode_switches if s.to is Mode.AM and s.features is not None]
        for ref in sc.rows:
            sw = pick(cuts, ref)
            assert sw is not None, (name, ref)
            for want in sc.expect.cut:
                if (want["agent"] == ref.agent and want.get("subtask") == sw.cut_subtask
                        and tuple(want["features"]) == sw.features):
                    assert sw.cut_phase == want["cut_phase"]
                    checked += 1
    assert checked >= 18


def test_tables_list_the_other_switches_of_a_row():
    """A row is one switch; the others of the same robot are listed beside it (N20)."""
    from reactask.eval.tables import format_tables, paper_tables

    data = paper_tables(cases=["P-c"])
    row = next(r for r in data["rows"] if r["case"] == "P-(c)-1-A2")
    assert row["nth"] == 1 and row["features"] == [1, 1, 0, 0]  # the first, not the last
    assert [o["features"] for o in row["other_switches"]] == [[1, 1, 1, 0]]
    assert "(also: [1 1 1 0]/1" in format_tables(data)


def test_pick_counts_from_either_end():
    class S:
        def __init__(self, agent, sub, t):
            self.agent, self.cut_subtask, self.time = agent, sub, t

    sw = [S("A1", 1, 0.0), S("A2", 1, 1.0), S("A1", 1, 2.0), S("A1", 2, 3.0)]
    assert pick(sw, PaperRowRef("x", "A1", 1, 1)).time == 0.0
    assert pick(sw, PaperRowRef("x", "A1", 1, -1)).time == 2.0
    assert pick(sw, PaperRowRef("x", "A1", None, -1)).time == 3.0
    assert pick(sw, PaperRowRef("x", "A1", 1, 3)) is None


def test_tables_cli_text_and_json():
    p = subprocess.run([sys.executable, "-m", "reactask.cli.main", "tables"],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    for title in ("Table II", "Table III", "Table IV", "S-(e)-1", "A-(c)-A2", "P-(c)-2-A2"):
        assert title in p.stdout
    p = subprocess.run([sys.executable, "-m", "reactask.cli.main", "tables", "--world", "moon"],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "'kinematic'" in p.stderr and "'mujoco'" in p.stderr


# -- ablations ---------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def kin_ablations():
    return ablations("kinematic")["ablations"]


def test_ablation_setups_are_data_with_a_method_side():
    setups = load_ablations()
    assert set(setups) == {"collaboration", "environmental-features", "mode-trigger"}
    for s in setups.values():
        assert "with" in s["variants"] and any(v.startswith("without") for v in s["variants"])


def test_the_method_side_of_every_ablation_completes(kin_ablations):
    """Completes; its hazards are measured, not asserted away (the README quotes them)."""
    for name, ab in kin_ablations.items():
        for v, side in ab.items():
            if isinstance(side, dict) and v.startswith("with") and not v.startswith("without"):
                assert side["completed"], (name, v)
                assert side["success"] == (side["completed"] and side["safe"]), (name, v)


def test_without_collaboration_vectors_the_packing_case_cuts_elsewhere(kin_ablations):
    """Without r̄, A2's cut-points in P-(c) differ from the method's. Until N22 the case then
    stalled (A2 let c1 go before A1 had placed c2); with speed and separation monitoring A2
    stops short of the person's hand at c1 and is there to press it when they leave, so in the
    kinematic world it completes (measured; the README's ablation table)."""
    side = kin_ablations["collaboration"]["without"]
    assert side["cuts"] != kin_ablations["collaboration"]["with"]["cuts"]


def test_a_safety_only_trigger_stalls_while_the_person_helps(kin_ablations):
    side = kin_ablations["mode-trigger"]["without"]
    assert not side["completed"] and side["stuck"]
    assert sum(side["idle_time"].values()) > 3 * sum(
        kin_ablations["mode-trigger"]["with"]["idle_time"].values())


def test_no_trigger_hits_the_moving_person(kin_ablations):
    without = kin_ablations["mode-trigger"]["without-trigger"]
    assert without["unsafe_contacts"] >= 1 and not without["success"]
    assert kin_ablations["mode-trigger"]["with-fig13"]["unsafe_contacts"] == 0


@pytest.mark.slow
def test_too_few_features_fail_s_c_in_physics():
    """Fig. 12 in MuJoCo: with Ω_H^1 (or Ω_H^2) A1 carries O3 on to O1 and the moved O2, and
    objects topple. (Until N22 the task then did not complete; since, the robots finish it with
    two objects toppled at their targets, measured 2026-12-17: the README says so.) The
    kinematic world cannot show it (nothing balances there)."""
    pytest.importorskip("mujoco")
    ab = ablations("mujoco", only=["environmental-features"])["ablations"]
    ef = ab["environmental-features"]
    assert ef["with"]["completed"] and ef["with"]["toppled_objects"] == 0
    assert ef["without"]["toppled_objects"] >= 1 and ef["without-f4"]["toppled_objects"] >= 1


# -- the engine options themselves -------------------------------------------------------------

def test_engine_options_are_validated():
    with pytest.raises(ValueError, match="trigger must be one of"):
        EngineOptions(trigger="sometimes")


def _modes(spec, sc, options):
    r = run_episode(spec, sc, engine=Engine(spec, options), max_time=90)
    return r, [(s.agent, s.to, s.reason) for s in r.mode_switches]


def test_no_trigger_never_stops_and_presence_stops_for_a_still_person():
    sc = find_scenario("S-g")  # the person holds O5 still while A1 works
    spec = find_task(sc.task)
    _, none = _modes(spec, sc, EngineOptions(trigger="none"))
    assert none == []
    r, pres = _modes(spec, sc, EngineOptions(trigger="presence", cut_points=False))
    assert pres and all(reason in ("human-moving", "human-unknown", "resume", "start")
                        for _, _, reason in pres)
    # stop-on-human resumes the interrupted phase: no cut-point is ever computed
    assert all(s.features is None for s in r.mode_switches)


def test_the_deadlock_redo_never_fires_in_the_cases_but_a_c():
    """In the nominal flow of every task and case some robot is always moving: the deadlock
    detection (N16, N22) must never be what finishes a shipped case — except A-(c) as the paper
    tells it (N19): YR moved off the bar after A1 let go of it is an out-of-order redo; A2's
    start gate waits on A1's hold of the bar, which A1 does again (the paper's "A1 comes back
    to hold the bar"), within the spec: no order violation. The out-of-order redos of the
    Monte-Carlo: tests/test_physical_safety.py."""
    import dataclasses

    sc = find_scenario("A-c")
    spec = find_task(sc.task)
    never = dataclasses.replace(spec, trigger=dataclasses.replace(spec.trigger,
                                                                  stall_release=1000.0))
    a = run_episode(spec, sc, max_time=120)
    assert a.completed and a.metrics["order_violations"] == 0
    assert not run_episode(never, sc, max_time=60).completed
    for name in scenario_names():
        if name == "A-c":
            continue
        sc = find_scenario(name)
        spec = find_task(sc.task)
        never = dataclasses.replace(spec, trigger=dataclasses.replace(spec.trigger,
                                                                      stall_release=1000.0))
        a = run_episode(spec, sc, max_time=120)
        b = run_episode(never, sc, max_time=120)
        assert a.to_json()["timeline"] == b.to_json()["timeline"], name


def test_an_arch_taken_far_off_the_bar_is_placed_again_before_it_is_pushed():
    """N17: YR taken off the bar after A2 pushed it, and put down far away: a push only corrects
    what the placement before it left, so A2 places YR on the bar again (S1), then pushes it
    (S2). (The kinematic world would drag it back from anywhere by the push alone.)"""
    from reactask.specs.scenario import scenario_from_data

    sc = scenario_from_data({"name": "yr-far", "task": "assembly", "steps": [
        {"when": {"agent": "A1", "subtask": 4, "phase": "approach"},
         "actions": ["enter", {"move": "YR"}, {"grasp": "YR"}, {"move": [0.03, 0.0, 0.08]},
                     {"move": [0.18, 0.15, 0.08]}, {"move": [0.18, 0.15, 0.0165]}, "release",
                     "exit"]}]})
    spec = find_task("assembly")
    r = run_episode(spec, sc, max_time=120)
    assert r.completed, r.failure
    back = max(s.time for s in r.mode_switches if s.to is Mode.AM)
    after = [(s.subtask, s.phase) for s in r.segments("A2") if s.start >= back
             and s.phase == "manipulate"]
    assert after[:2] == [(1, "manipulate"), (2, "manipulate")], after
