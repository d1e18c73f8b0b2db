"""Tier 3: run the kinematic world with the engine in the loop and assert the timeline."""

import json
import math
from dataclasses import replace

import pytest

from reactask.core import Mode
from reactask.eval.expect import cut_points, unmet_cuts
from reactask.eval.runner import run_episode
from reactask.specs import find_scenario, find_task, scenario_names, task_names

PHASE_ORDER = {"approach": 1, "manipulate": 2, "leave": 3}


def compress(result, agent):
    """(subtask, phase) in order, AM segments only, waits dropped, repeats merged."""
    out = []
    for s in result.segments(agent):
        if s.mode != "AM" or s.phase == "wait":
            continue
        key = (s.subtask, s.phase)
        if not out or out[-1] != key:
            out.append(key)
    return out


def _assembly_printed_gate():
    """The shipped assembly with A2's start gate as the paper prints it (r̄_2^0 of Sec. V.A.2:
    A1's block on the bar and A1 home), before paper-notes N30."""
    from reactask.core import CollabTerm

    spec = find_task("assembly")
    a1, a2 = spec.robots
    return replace(spec, robots=(a1, replace(a2, start=CollabTerm(
        "at_target(A1.2) and at_home(A1.2)", until=True))))


def _test_scenario(name: str):
    """A scenario of tests/scenarios/ by file name."""
    from pathlib import Path

    return find_scenario(Path(__file__).parent / "scenarios" / f"{name}.yaml")


def _completes_with_a_redo(name: str, robot: str, after: tuple, redo: int) -> list:
    """Run the assembly scenario ``name``: it succeeds, ``robot`` does subtask ``redo`` again
    right after its phase ``after`` (approach, manipulate, leave), and its sequence ends in its
    order. Returns the run."""
    r = run_episode(find_task("assembly"), _test_scenario(name), max_time=90)
    assert r.success, r.failure
    line = compress(r, robot)
    k = line.index(after)
    assert line[k + 1:k + 4] == [(redo, "approach"), (redo, "manipulate"), (redo, "leave")], line
    n = len(next(rb for rb in find_task("assembly").robots if rb.name == robot).subtasks)
    assert line[-3:] == full(n)[-3:]
    return r


def full(n):
    return [(i, p) for i in range(1, n + 1) for p in ("approach", "manipulate", "leave")]


# -- automatic mode ----------------------------------------------------------------------------

def test_stacking_automatic_mode_runs_every_phase_in_order():
    r = run_episode(find_task("stacking"))
    assert r.completed, r.failure
    # O4 and O5 are never added: three subtasks, each approach -> manipulate -> leave
    assert compress(r, "A1") == full(3)
    # the only switch: out of the start's stop once the cell has been clear for absent_hold
    hold = find_task("stacking").trigger.absent_hold
    assert [(s.to, s.reason) for s in r.mode_switches] == [(Mode.AM, "start")]
    assert r.mode_switches[0].time == pytest.approx(hold, abs=0.011)


def test_assembly_automatic_mode_with_the_waits_of_fig4():
    r = run_episode(find_task("assembly"))
    assert r.completed, r.failure
    assert compress(r, "A1") == full(5)
    assert compress(r, "A2") == full(3)
    seg = {a: r.segments(a) for a in ("A1", "A2")}
    # A2 waits at the start (r̄_2^0) until A1 has threaded the bar and is home
    first = [s for s in seg["A2"] if s.mode == "AM"][0]  # after the start's stop
    a1_s2_leave_end = max(s.end for s in seg["A1"] if s.subtask == 2)
    assert (first.subtask, first.phase) == (0, "wait") and first.end >= a1_s2_leave_end - 5
    # A1 waits after S2 (r̄_1^2) until A2 has finished S1
    a2_s1_end = max(s.end for s in seg["A2"] if s.subtask == 1 and s.phase == "leave")
    a1_wait = [s for s in seg["A1"] if s.subtask == 2 and s.phase == "wait"]
    assert a1_wait and a1_wait[0].end == pytest.approx(a2_s1_end, abs=0.02)
    # A1 holds the bar (S3) while A2 pushes YR (S2)
    hold = [s for s in seg["A1"] if s.subtask == 3 and s.phase in ("wait", "manipulate")]
    push = [s for s in seg["A2"] if s.subtask == 2 and s.phase == "manipulate"][0]
    assert min(s.start for s in hold) <= push.start and max(s.end for s in hold) >= push.end
    # both arms carry the bar together (S_1^5 and S_2^3 manipulate overlap)
    c1 = [s for s in seg["A1"] if s.subtask == 5 and s.phase == "manipulate"][0]
    c2 = [s for s in seg["A2"] if s.subtask == 3 and s.phase == "manipulate"][-1]
    assert abs(c1.start - c2.start) < 0.05 and abs(c1.end - c2.end) < 0.05
    # the blocks rode on the bar to the frame: at their targets in the bar's frame
    bar = r.final_objects["bar"]
    assert math.dist(bar, (0.0, 0.30, 0.16)) <= 0.01
    assert math.dist(r.final_objects["YL"], (bar[0] - 0.03, bar[1], bar[2] + 0.01)) <= 0.011


def test_packing_automatic_mode_alternates_placing_and_fixing():
    r = run_episode(find_task("packing"))
    assert r.completed, r.failure
    assert compress(r, "A1") == full(4)
    assert compress(r, "A2") == full(4)
    seg = {a: r.segments(a) for a in ("A1", "A2")}

    def span(agent, i, phases=("manipulate", "wait")):
        ss = [s for s in seg[agent] if s.subtask == i and s.phase in phases]
        return min(s.start for s in ss), max(s.end for s in ss)

    # A1 holds c1 in the box until A2 presses it; A2 presses until A1 holds c2: the segment
    # is never free (the manipulate/wait spans overlap pairwise in the paper's order)
    pairs = [(("A1", 1), ("A2", 1)), (("A2", 1), ("A1", 2)), (("A1", 2), ("A2", 2)),
             (("A2", 2), ("A1", 3)), (("A1", 3), ("A2", 3)), (("A2", 3), ("A1", 4)),
             (("A1", 4), ("A2", 4))]
    for (a, i), (b, j) in pairs:
        s_a, s_b = span(a, i), span(b, j)
        # (the hand-over happens within one tick: the first arm lets go as the second presses)
        assert s_b[0] <= s_a[1], f"{b}.{j} starts pressing only after {a}.{i} let go"


# -- the interaction cases of Sec. V.B ---------------------------------------------------------

def cuts(result):
    return cut_points(result.mode_switches)


def assert_expected_cuts(result, scenario):
    """The scenario's expected cut-points appear, in order, among the switches back to AM
    (the check ``reactask run`` makes: reactask.eval.expect). (An entry's ``paper`` is what the
    paper prints where we measure otherwise: documentation.)"""
    unmet = unmet_cuts(result.mode_switches, scenario.expect.cut)
    assert not unmet, f"{scenario.name}: {unmet}"


@pytest.mark.parametrize("name", scenario_names())
def test_case_reaches_the_expected_cut_points_and_completes(name):
    sc = find_scenario(name)
    r = run_episode(find_task(sc.task), sc)
    assert r.completed, r.failure
    assert_expected_cuts(r, sc)


def test_rows_that_differ_from_the_paper_say_so():
    """A-(c) as the paper tells it (only YR moved): A1's row differs, and the scenario file
    records the paper's beside ours (paper-notes N19)."""
    sc = find_scenario("A-c")
    differs = [c for c in sc.expect.cut if "paper" in c]
    assert [c["agent"] for c in differs] == ["A1"]
    assert [c["agent"] for c in find_scenario("P-c").expect.cut if "paper" in c] == ["A2"]
    for c in differs:
        assert (c["paper"]["features"], c["paper"]["cut_phase"]) != (c["features"],
                                                                      c["cut_phase"])
    # the person moves YR only: the bar stays where A1 left it
    acts = [(a.kind, a.arg) for st in sc.steps for a in st.actions]
    assert ("grasp", "bar") not in acts and ("grasp", "YR") in acts


def test_s_c_returns_o3_where_it_was_grasped_then_redoes_s2_and_s3():
    r = run_episode(find_task("stacking"), find_scenario("S-c"))
    seq = compress(r, "A1")
    k = seq.index((3, "manipulate"))
    # after the cut: approach (carrying O3 back), leave, then S2 and S3 again from the start
    assert seq[k + 1:k + 9] == [(3, "approach"), (3, "leave")] + full(3)[3:9]
    cut = cuts(r)[0]
    assert (cut.features, cut.omega_h, cut.cut_phase, cut.next_subtask) == \
        ((1, 0, 1, 1), (1, 0, 0), 1, 2)


def test_s_b_and_s_d_added_objects_extend_the_sequence():
    for name, added in (("S-b", 4), ("S-d", 5)):
        r = run_episode(find_task("stacking"), find_scenario(name))
        seq = compress(r, "A1")
        assert (added, "manipulate") in seq and seq[-1] == (added, "leave"), name


def test_s_f_take_over_the_robot_lets_go_and_the_person_finishes():
    r = run_episode(find_task("stacking"), find_scenario("S-f"))
    seq = compress(r, "A1")
    k = seq.index((4, "manipulate"))
    # S-(f)-1: leave (open the gripper); S-(f)-2: the person placed O4, A1 keeps leaving
    assert seq[k + 1] == (4, "leave")
    assert (4, "approach") not in seq[k + 1:]  # never goes back for O4
    o4 = r.final_objects["O4"]
    assert math.dist(o4, (0.08, 0.02, 0.02)) <= 0.01


def test_a_b_the_person_does_s4_so_a1_skips_it():
    r = run_episode(find_task("assembly"), find_scenario("A-b"))
    seq = compress(r, "A1")
    k = seq.index((3, "leave"))
    assert seq[k + 1] == (5, "approach") and (4, "approach") not in seq


def test_a_c_a2_redoes_its_push_and_a1_comes_back():
    """A-(c) as the paper tells it (only YR moved): A2 carries the bar back, releases it and
    redoes its push (S2), and A1 comes back to hold the bar (Fig. 11), as the paper says: A2's
    wait refers to A1's hold, which A1 does again (N22; until N22 it did not, N19)."""
    r = run_episode(find_task("assembly"), find_scenario("A-c"))
    a1_cut, a2_cut = [c for c in cuts(r)][:2]
    assert (a1_cut.agent, a1_cut.cut_phase, a1_cut.next_subtask) == ("A1", 3, 4)
    assert (a2_cut.agent, a2_cut.cut_phase, a2_cut.next_subtask) == ("A2", 1, 2)
    t = a2_cut.time
    a1 = [(s.subtask, s.phase) for s in r.segments("A1") if s.start >= t]
    assert a1[0] == (3, "leave") and (3, "approach") in a1
    a2 = [(s.subtask, s.phase) for s in r.segments("A2") if s.start >= t]
    assert (2, "manipulate") in a2  # the push, redone
    assert compress(r, "A2")[-3:] == full(3)[-3:]


def test_a_bar_moved_while_a1_goes_for_yl_completes():
    """N23 (Monte-Carlo draw 32 of assembly, found by `reactask verify`): the bar moved while
    A1 goes for YL. A1 gives S2 up with a leave that waits on nobody, lays the bar again,
    places YL, and the task completes in its order (before N23: blocked, stuck for 90 s)."""
    from pathlib import Path

    sc = find_scenario(Path(__file__).parent / "scenarios" / "bar-moved.yaml")
    r = run_episode(find_task("assembly"), sc, max_time=90)
    assert r.success, r.failure
    a1 = compress(r, "A1")
    k = a1.index((2, "approach"))
    # S1 again (the bar laid where it belongs), then S2 and the rest in order
    assert (1, "manipulate") in a1[k:] and a1[-3:] == full(5)[-3:]


def test_yr_undone_twice_is_pushed_twice_again():
    """N23 (found by `reactask verify assembly --interventions 2`): A2's push undone twice
    while A1 holds the bar; the stall asks A2 to push again both times (the second ask was
    refused before: blocked, stuck for 120 s), and the task completes in its order."""
    from pathlib import Path

    sc = find_scenario(Path(__file__).parent / "scenarios" / "yr-twice.yaml")
    r = run_episode(find_task("assembly"), sc, max_time=120)
    assert r.success, r.failure
    pushes = [s for s in r.segments("A2") if s.subtask == 2 and s.phase == "manipulate"]
    assert len(pushes) >= 3  # the push, and twice again


def test_a_redo_asked_once_per_wait_leaves_the_second_undo_blocked_mutant(monkeypatch):
    """Engine._undone removed (a redo asked once per wait, as before): the same scenario ends
    blocked, A1 holding the bar for A2's push."""
    from pathlib import Path

    from reactask.core import Engine

    monkeypatch.setattr(Engine, "_undone", lambda self, x, n, ctx: False)
    sc = find_scenario(Path(__file__).parent / "scenarios" / "yr-twice.yaml")
    eng = Engine(find_task("assembly"))
    r = run_episode(find_task("assembly"), sc, engine=eng, max_time=60)
    assert not r.completed
    assert eng.state.blocked is not None and "A1" in {b[0] for b in eng.state.blocked}


def test_a_start_gate_that_opened_once_stays_open():
    """N24 (MuJoCo Monte-Carlo draw 10 of assembly): a person puts YR on the bar while A2
    still waits at its start gate; the gate opens for the tick A1 passes its home, A2 chooses
    S2 (S1 is done) and waits at S1's leave gate for A1's hold — and the task completes."""
    from pathlib import Path

    sc = find_scenario(Path(__file__).parent / "scenarios" / "yr-before-start.yaml")
    r = run_episode(find_task("assembly"), sc, max_time=90)
    assert r.success, r.failure
    a2 = compress(r, "A2")
    assert (1, "manipulate") not in a2 and (2, "manipulate") in a2


def test_a_start_gate_that_closes_again_blocks_the_robot_mutant():
    """The latch removed (RobotState.gate_passed cleared after every tick, as before N24): the
    same scenario ends blocked, A2 at its start gate."""
    from pathlib import Path

    from reactask.core import Engine

    def forget(obs, tick, engine):
        for rs in engine.state.robots:
            rs.gate_passed = False

    # (with the shipped gate the latch is not needed here: it opens again once A1 holds the
    # bar, N30; the gate as the paper prints it shows what the latch is for)
    sc = find_scenario(Path(__file__).parent / "scenarios" / "yr-before-start.yaml")
    spec = _assembly_printed_gate()
    eng = Engine(spec)
    r = run_episode(spec, sc, engine=eng, max_time=60, on_step=forget)
    assert not r.completed
    assert eng.state.blocked is not None and "A2" in {b[0] for b in eng.state.blocked}


def test_yr_lifted_off_the_bar_while_a1_holds_it_is_placed_again_and_the_task_completes():
    """N30 (kinematic Monte-Carlo, assembly draw 4): a person sets YR down beside the bar while
    A1 holds the bar for A2's push. A2 places YR again (a push cannot bring it back, N26) while
    A1 keeps holding, pushes it, and the task completes in its order; A1 never lets go of the
    bar for it."""
    r = _completes_with_a_redo("yr-off-held", "A2", (3, "approach"), 1)
    assert [p for p in compress(r, "A1") if p[0] == 3] == [(3, "approach"), (3, "manipulate"),
                                                          (3, "leave")]


def test_yr_lifted_off_the_bar_blocks_with_the_printed_start_gate_mutant():
    """The start gate as the paper prints it (r̄_2^0 = A1's block on the bar and A1 home): the
    placement waits for A1 at home, A1 holds the bar for the push: blocked on both waits."""
    from reactask.core import Engine

    spec = _assembly_printed_gate()
    sc = _test_scenario("yr-off-held")
    eng = Engine(spec)
    r = run_episode(spec, sc, engine=eng, max_time=60)
    assert not r.completed and eng.state.blocked is not None
    assert {(b[0], b[1]) for b in eng.state.blocked} == {("A1", "S3 manipulate"),
                                                       ("A2", "before S4")}


def test_yl_set_down_beside_the_bar_is_placed_again_before_its_push():
    """N30 (kinematic Monte-Carlo, assembly draw 75): a person sets YL down 12 cm beside the
    bar, near the push's target along the bar. A push presses only along the bar: A1 places YL
    again first, then pushes it, and the task completes in its order."""
    _completes_with_a_redo("yl-off-sideways", "A1", (5, "leave"), 2)


def test_yl_set_down_beside_the_bar_chatters_at_its_push_without_the_axis_mutant(monkeypatch):
    """push_reaches taken out of Engine._beyond (the distance alone, as before N30): A1 goes
    for the push and goes between approach and manipulate at the block until the time runs
    out."""
    from reactask.core import engine as engine_mod

    monkeypatch.setattr(engine_mod, "push_reaches", lambda *a: True)
    sc = _test_scenario("yl-off-sideways")
    r = run_episode(find_task("assembly"), sc, max_time=60)
    assert not r.completed
    pushes = [s for s in r.segments("A1") if s.subtask == 4 and s.phase == "manipulate"]
    assert len(pushes) > 20


def test_p_c_a2_waits_in_hm_while_a1_works_for_it():
    r = run_episode(find_task("packing"), find_scenario("P-c"))
    # A2 stops short of the person's hand at c1 (N22's protective stop; before N22, h_e held it
    # there once it had come to the hand)
    contributing = [s for s in r.mode_switches
                    if s.agent == "A2" and s.to is Mode.HM and s.reason == "separation"]
    assert contributing
    # A2 is held in HM before A1 has placed c2 (A1's progress is A2's r̄ features)
    a1_places_c2 = [s for s in r.segments("A1") if s.subtask == 2 and s.phase == "manipulate"]
    assert contributing[0].time < a1_places_c2[0].end


def test_hm_segments_are_stops():
    r = run_episode(find_task("stacking"), find_scenario("S-a"))
    hm = [s for s in r.timeline if s.mode == "HM"]
    assert hm and all(s.phase == "wait" for s in hm)


# -- determinism sweep over every task and scenario ----------------------------------------------

SWEEP = [(t, None) for t in task_names()] + [
    (find_scenario(n).task, n) for n in scenario_names()]


@pytest.mark.parametrize("task,scenario", SWEEP, ids=[f"{t}-{s or 'AM'}" for t, s in SWEEP])
def test_every_task_and_scenario_is_deterministic_and_completes(task, scenario):
    spec = find_task(task)
    sc = find_scenario(scenario) if scenario else None
    a = run_episode(spec, sc).to_json()
    b = run_episode(spec, sc).to_json()
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)
    assert a["completed"], a["failure"]
    # invariants of every timeline: contiguous, non-overlapping segments per robot
    for agent in {s["agent"] for s in a["timeline"]}:
        segs = [s for s in a["timeline"] if s["agent"] == agent]
        for x, y in zip(segs, segs[1:]):
            assert x["end"] <= y["start"] + 1e-9
        # a robot never runs a phase of a subtask before the earlier phases of it (AM)
        last = {}
        for s in segs:
            if s["mode"] != "AM" or s["phase"] not in PHASE_ORDER or not s["subtask"]:
                continue
            j = PHASE_ORDER[s["phase"]]
            if j == 2:
                assert last.get(s["subtask"]) in (1, 2), (agent, s)
            last[s["subtask"]] = j


@pytest.mark.parametrize("name", scenario_names())
def test_case_with_a_noisy_tracked_hand(name):
    """5 mm of noise on the hand (a depth camera's): the first reaction is the paper's and
    the task completes. (Later cut-points may come at other moments: a noisy hand is seen to
    be still a little later, so the rest of the script meets the robots elsewhere.)"""
    sc = find_scenario(name)
    r = run_episode(find_task(sc.task), sc, hand_noise=0.005, seed=3)
    assert r.completed, r.failure
    assert_expected_cuts(r, replace(sc, expect=replace(sc.expect, cut=sc.expect.cut[:1])))


HAZARD_KINDS = {"unsafe_contacts": "contact", "midair_releases": "midair_release",
                "tugs": "tug", "order_violations": "order_violation"}


@pytest.mark.parametrize("name", scenario_names())
def test_every_hazard_of_a_case_is_reported_and_decides_success(name):
    """The shipped cases complete; whatever hazards they have (issue 11: measured, not
    arranged) are each an event with a time, a robot and a reason, the counts are the events,
    and success is completion without any."""
    sc = find_scenario(name)
    r = run_episode(find_task(sc.task), sc)
    m = r.metrics
    assert r.completed, r.failure
    for key, kind in HAZARD_KINDS.items():
        events = [h for h in r.hazards if h["kind"] == kind and h["unsafe"]]
        assert m[key] == len(events), (key, events)
        for h in events:
            assert h["time"] >= 0 and h["robot"] and h["reason"], h
    assert r.success == (r.completed and not any(m[k] for k in HAZARD_KINDS))
    assert m["human_robot_contacts"] >= m["unsafe_contacts"]
    assert m["dropped_objects"] == 0 and m["toppled_objects"] == 0 and not m["stuck"]
    assert m["cycle_time"] > 0 and all(v >= 0 for v in m["idle_time"].values())


def test_a_robot_that_can_never_start_is_reported_stuck():
    from reactask.core import CollabTerm, ObjectSpec, RobotSpec, SubtaskSpec, TaskSpec

    spec = TaskSpec(name="never", robots=(RobotSpec(
        "A1", home=(0.0, -0.2, 0.3), subtasks=(SubtaskSpec("B", target=(0.2, 0.0, 0.02)),),
        start=CollabTerm("false", until=True)),), objects=(ObjectSpec("B", (0.0, 0.2, 0.02)),))
    r = run_episode(spec, max_time=30)
    assert not r.completed and r.metrics["stuck"] and r.metrics["cycle_time"] is None
