"""reactask.analysis.verify: the static verifier of a task spec (deadlocks, zone overlaps,
phases that never run) on hand-made specs, the shipped tasks, and against the engine itself.

Each test asserts something a weakened verifier gets wrong; where that is not plain, the test
says which weakening it catches (and ``test_*_mutant`` tests run the weakened verifier)."""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from reactask.analysis import verify as V
from reactask.analysis.verify import replay, verify
from reactask.core import CollabTerm, Engine, ObjectSpec, RobotSpec, SubtaskSpec, TaskSpec
from reactask.specs import find_task, load_task, task_names

TASKS = Path(__file__).parent / "tasks"


def _spec(name: str) -> TaskSpec:
    return load_task(TASKS / f"{name}.yaml")


def _deadlocks(report):
    return report.by_kind("deadlock")


def _waits(finding) -> set[str]:
    """Each wait of a deadlock as "ROBOT WHERE" (the part before the condition)."""
    return {c.split(":")[0] for c in finding.conditions}


# N26: a person moves YR where A2's push cannot bring it back while A1 holds the bar for that
# push. A2 places YR again first, and that placement's gate, the start condition as the paper
# prints it ("A1's block on the bar and A1 home"), never opens while A1 holds the bar: a cycle
# of the spec's own conditions, which the engine names (`blocked`; the Monte-Carlo's assembly
# episode 4, seed 0). Before N26 the engine asked the push again, which chattered at the block.
# The shipped gate also opens while A1 holds the bar (N30); the cycle is the printed gate's.
PUSH_BEYOND = {"A1 S3 manipulate", "A2 before S4 (the gate of S1)"}
PRINTED_GATE = "at_target(A1.2) and at_home(A1.2)"  # r̄_2^0 of Sec. V.A.2


def _assembly_as_printed() -> TaskSpec:
    """The shipped assembly with A2's start gate as the paper prints it (before N30)."""
    spec = find_task("assembly")
    a1, a2 = spec.robots
    return dataclasses.replace(spec, robots=(
        a1, dataclasses.replace(a2, start=CollabTerm(PRINTED_GATE, until=True))))


def _other_deadlocks(report):
    return [d for d in _deadlocks(report) if _waits(d) != PUSH_BEYOND]


# -- hand-made specs ---------------------------------------------------------------------------


def test_two_start_gates_waiting_on_each_other_are_a_deadlock_at_the_initial_state():
    spec = _spec("gate-cycle")
    report = verify(spec)
    dead = _deadlocks(report)
    assert len(dead) == 1
    d = dead[0]
    assert d.trace == ()  # the initial state itself: nobody ever moves
    assert d.robots == ("A1", "A2")
    assert d.conditions == (
        "A1 before S1 (the start gate): until at_target(A2.1) (refers to A2.1)",
        "A2 before S1 (the start gate): until at_target(A1.1) (refers to A1.1)")
    assert "blocked" in d.message
    assert not report.ok()
    # and so nothing of either robot ever runs
    unreachable = {(f.robots, f.message.split(" never")[0]) for f in
                   report.by_kind("unreachable-phase")}
    assert (("A1",), "A1 S1 (place B) approach") in unreachable
    assert (("A2",), "A2 S1 (place C) approach") in unreachable


def test_the_same_spec_with_one_gate_removed_has_no_deadlock():
    """The pair with the test above pins the check in both directions: a verifier without the
    deadlock check passes this one and fails the other; one that calls every state in which a
    robot waits a deadlock (A1 waits at its gate while A2 places C) fails this one."""
    spec = _spec("gate-cycle")
    a1, a2 = spec.robots
    one = dataclasses.replace(spec, robots=(a1, dataclasses.replace(a2, start=None)))
    for n in (0, 1):
        report = verify(one, interventions=n)
        assert report.ok(), [f.message for f in report.findings]
        assert report.states > 3


def test_the_cycle_test_fails_without_the_deadlock_check_mutant(monkeypatch):
    """The weakened verifier (the deadlock check removed: a blocked state is taken for one that
    goes on) reports nothing on the cycle: the first test above would fail with it."""
    real = V._Verifier.expand

    def no_check(self, key):
        D, status, succ = real(self, key)
        return D, ("moving" if status in ("blocked", "stuck") else status), succ

    monkeypatch.setattr(V._Verifier, "expand", no_check)
    assert not _deadlocks(verify(_spec("gate-cycle")))


@pytest.mark.parametrize("name", ["gate-cycle", "zone-overlap", "silent-fix"])
def test_the_verifier_and_the_engine_agree_on_the_hand_made_specs(name):
    """The verifier's deadlock is the engine's ``blocked`` on the same spec (kinematic world),
    wait for wait; a spec it finds none in completes."""
    from reactask.eval.runner import run_episode

    spec = _spec(name)
    dead = _deadlocks(verify(spec, interventions=0))
    eng = Engine(spec)
    run = run_episode(spec, engine=eng, max_time=20)
    assert run.completed == (not dead)
    if dead:
        assert eng.state.blocked is not None
        assert {b[0] for b in eng.state.blocked} == set(dead[0].robots)
        for robot, where, _ in eng.state.blocked:
            assert any(w.startswith(f"{robot} {where}") for w in _waits(dead[0])), where


def test_overlapping_zones_with_both_robots_working_inside_are_reported():
    report = verify(_spec("zone-overlap"), interventions=0)
    zo = report.by_kind("zone-overlap")
    assert len(zo) == 1
    assert zo[0].robots == ("A1", "A2") and zo[0].trace == ()
    assert "both robots work inside the overlap" in zo[0].message
    assert "[-0.05, -1.0, -0.1], [0.05, 1.0, 1.5]" in zo[0].message
    # each waits outside the other's zone (Engine._zoned), which the stall cannot end
    (d,) = _deadlocks(report)
    assert _waits(d) == {"A1 S1 approach", "A2 S1 approach"}
    assert "A1 S1 approach: waits outside A2's zone" in d.conditions


def test_zones_that_do_not_overlap_are_no_finding_and_overlap_is_geometric():
    spec = _spec("zone-overlap")
    a1, a2 = spec.robots
    apart = dataclasses.replace(spec, robots=(
        dataclasses.replace(a1, zone=((-1.0, -1.0, -0.1), (-0.25, 1.0, 1.5))),
        dataclasses.replace(a2, zone=((0.25, -1.0, -0.1), (1.0, 1.0, 1.5)))))
    report = verify(apart, interventions=0)
    assert report.ok(), [f.message for f in report.findings]
    # overlapping, but with every point of both arms outside the overlap: still reported (the
    # spec gives one strip to two arms), without a state
    far = dataclasses.replace(spec, objects=tuple(
        dataclasses.replace(o, position=(-0.3 if o.name == "B" else 0.3, 0.2, 0.02))
        for o in spec.objects))
    zo = verify(far, interventions=0).by_kind("zone-overlap")
    assert len(zo) == 1 and zo[0].trace == () and "no explored state" in zo[0].message


def test_a_fix_nothing_keeps_pending_is_an_unreachable_phase():
    """N3: a fix whose object is already at its target and which has no r̄^{i2} is never
    activated (Eq. 8): all three of its phases are reported, nothing else."""
    report = verify(_spec("silent-fix"), interventions=0)
    un = report.by_kind("unreachable-phase")
    assert [f.message.split(" never")[0] for f in un] == [
        "A1 S2 (fix P) approach", "A1 S2 (fix P) manipulate", "A1 S2 (fix P) leave"]
    assert not _deadlocks(report)
    # with an r̄^{22} that holds until the finger is on the part (pending until pressed once),
    # the fix runs
    spec = _spec("silent-fix")
    a1 = spec.robots[0]
    fix = dataclasses.replace(a1.subtasks[1], manipulate=CollabTerm("near(A1, A1.2)", until=True))
    kept = dataclasses.replace(spec, robots=(dataclasses.replace(
        a1, subtasks=(a1.subtasks[0], fix)),))
    assert verify(kept, interventions=0).ok()


# -- the shipped tasks -------------------------------------------------------------------------


@pytest.mark.parametrize("task", task_names())
def test_each_shipped_task_without_interventions_completes_and_runs_every_phase(task):
    report = verify(find_task(task), interventions=0)
    assert report.ok(), [f.message for f in report.findings]
    assert not report.truncated and report.states > 10


def test_assembly_with_one_intervention_has_no_deadlock_since_a_given_up_leave_waits_on_nobody():
    """N23: a person moves the bar off its place while A1 goes for YL; A1's cut-point (f4 = 1:
    the bar's subtask re-opened) gives S2 up with a leave. Held by its r̄ ("until A2 has
    finished S1") while A2's start gate waits for A1's YL, that leave was the deadlock this
    verifier found first (Monte-Carlo seed 0, episodes 32 and 35). A leave that gives its
    subtask up waits on nobody: none is left at one intervention (with the start gate as the
    paper prints it, N26's cycle is, N30)."""
    assert not _deadlocks(verify(find_task("assembly"), interventions=1))
    dead = _deadlocks(verify(_assembly_as_printed(), interventions=1))
    assert [_waits(d) for d in dead] == [PUSH_BEYOND]


def test_a_given_up_leave_held_by_its_rbar_deadlocks_assembly_mutant(monkeypatch):
    """The rule removed (every leave waits on its r̄, as before N23): the verifier finds the
    deadlock again, with its shortest trace, and the engine blocks on the same waits."""
    monkeypatch.setattr(V._Verifier, "leave_waits", staticmethod(lambda rs: True))
    spec = find_task("assembly")
    dead = _other_deadlocks(verify(spec, interventions=1))
    assert len(dead) == 1
    d = dead[0]
    assert d.robots == ("A1", "A2")
    assert d.conditions == (
        "A1 S2 leave: until at_target(A2.1) and at_home(A2.1) (refers to A2.1)",
        "A2 before S1 (the start gate): until (at_target(A1.2) and at_home(A1.2)) "
        "or near(A1, bar.hold) (refers to A1.2)")
    assert len(d.trace) == 5 and d.trace[-1].startswith("H moves bar away")
    assert d.trace[-1].endswith("A1: S2 approach -> S2 leave")
    # every trace is the shortest: no other deadlock state is nearer the start
    again = replay(spec, d.trace, interventions=1)
    assert again.deadlock and again.state == d.state
    monkeypatch.setattr(Engine, "_leave_waits", staticmethod(lambda rs: True))
    kind, completed, blocked = _engine_blocked("assembly", 32)
    assert kind == "move_away" and not completed
    assert blocked == (("A1", "S2 leave", ("A2.1",)), ("A2", "before S1", ("A1.2",)))


def test_assembly_with_two_interventions_has_no_deadlock_since_an_undone_redo_is_asked_again():
    """N23: a person undoes A2's push of YR while A1 holds the bar, and again after A2 has
    redone it for A1. The redo is asked again (its object is off its target again); asked once
    per wait, as before, the second undo left A1 holding the bar for ever."""
    spec = find_task("assembly")
    assert not _deadlocks(verify(spec, interventions=2))


def test_a_redo_asked_once_per_wait_deadlocks_a_second_undo_mutant(monkeypatch):
    # (with N26 a push whose block a person moved away is redone from its placement, which the
    # start gate holds; the verifier's person moves a block "away", always beyond the push, so
    # the second undo is reached only with N26's redo_from taken out too)
    monkeypatch.setattr(V._Verifier, "redo_from", lambda self, D, x, n: n)
    monkeypatch.setattr(V._Verifier, "undone", lambda self, D, x, n: False)
    dead = _other_deadlocks(verify(find_task("assembly"), interventions=2))
    assert [_waits(d) for d in dead] == [{"A1 S3 manipulate", "A2 S3 approach"}]
    assert sum(e.startswith("H moves YR away") for e in dead[0].trace) == 2


PACKING_BLOCKED = [
    {"A1 S1 manipulate", "A2 S4 manipulate"},  # c1 moved (Monte-Carlo seed 0: 62, 69, 81)
    {"A1 S2 manipulate", "A2 S4 manipulate"},  # c2 moved (episode 3)
]


def _he_watches_homes(monkeypatch):
    """N25 removed, in the verifier and the engine: h_e reads a robot's way home as well."""
    from reactask.core import model as M

    monkeypatch.setattr(V, "_watched", lambda e: True)
    real = M._literals
    monkeypatch.setattr(M, "_literals", lambda t, negated, out, skip=frozenset():
                        real(t, negated, out))


def test_packing_with_one_intervention_has_no_deadlock_since_h_e_ignores_a_way_home():
    """N25: h_e no longer reads A1's way home as the person contributing to A2's "hold c3
    until A1 is home", so A2 sees A1 pass its home; the two blocked redos are gone."""
    assert not _deadlocks(verify(find_task("packing"), interventions=1))


def test_h_e_reading_a_way_home_blocks_the_moved_parts_redo_mutant(monkeypatch):
    """The rule removed: a part is moved out of the box while A2 holds c3 until A1 is home;
    with the person still in the cell, h_e stops A2 (A1's way home changes A2's r̄^{42}), A2
    misses A1 passing home, and A1, redoing the moved part, waits for a fix of A2, which holds
    c3 for ever (the Monte-Carlo's blocked episodes 3, 62, 69, 81 before N25)."""
    _he_watches_homes(monkeypatch)
    spec = find_task("packing")
    dead = _deadlocks(verify(spec, interventions=1))
    assert [_waits(d) for d in dead] == PACKING_BLOCKED
    for d in dead:
        assert d.robots == ("A1", "A2")
        assert "A2 S4 manipulate: until at_home(A1.4) (refers to A1.4)" in d.conditions
        assert any(e.startswith("H moves c") and e.endswith("and stays") for e in d.trace)
        assert any(e.startswith("A2 stops: the person seems to contribute (h_e)")
                   for e in d.trace)
        assert replay(spec, d.trace).deadlock


def test_packing_deadlocks_need_the_person_to_linger():
    """Without a person who stays (every act ends with leaving at once) packing has no
    deadlock at one intervention: the redo rule walks every chain again. That is why the first
    model of this verifier missed the Monte-Carlo's blocked episodes (docs: the report)."""
    spec = find_task("packing")
    assert not _deadlocks(verify(spec, interventions=1, linger=False))


def test_the_redo_rules_are_what_end_the_out_of_order_waits_mutant(monkeypatch):
    """With the engine's two redo rules removed (_unblock at a stall, N22; _awaited_again as a
    robot chooses its next subtask, N29), the out-of-order redo after a moved part deadlocks
    (N16's measurement before them); either rule alone ends it: the verifier models both."""
    spec = find_task("packing")
    assert not _deadlocks(verify(spec, interventions=1, linger=False))
    monkeypatch.setattr(V._Verifier, "unblock", lambda self, D: [])
    assert not _deadlocks(verify(spec, interventions=1, linger=False))
    monkeypatch.setattr(V._Verifier, "awaited_again", lambda self, D, k, nxt: None)
    without = _deadlocks(verify(spec, interventions=1, linger=False))
    assert len(without) >= 1
    assert any("H moves c1 away" in e for d in without for e in d.trace)


def test_a_finished_step_a_partner_holds_for_is_done_again_first_mutant(monkeypatch):
    """N29 in the verifier: at two interventions packing has fewer deadlocks with the rule (3,
    2026-12-20) than without it (5); those it ends are a robot that, after a redo, went on to a
    later subtask while its partner held a manipulation for one it had done."""
    spec = find_task("packing")
    with_rule = _deadlocks(verify(spec, interventions=2))
    monkeypatch.setattr(V._Verifier, "awaited_again", lambda self, D, k, nxt: None)
    without = _deadlocks(verify(spec, interventions=2))
    assert len(with_rule) < len(without)
    went_on = [d for d in without if any("leave -> S4 approach" in e for e in d.trace[-3:])]
    assert went_on and not [d for d in with_rule
                            if any("leave -> S4 approach" in e for e in d.trace[-3:])]


def _engine_blocked(task: str, episode: int):
    from reactask.eval.interventions import draw_intervention
    from reactask.eval.montecarlo import episode_seed
    from reactask.eval.runner import run_episode
    from reactask.specs import scenario_from_data

    spec = find_task(task)
    rng, world_seed = episode_seed(0, episode)
    kind, data = draw_intervention(spec, rng)
    eng = Engine(spec)
    run = run_episode(spec, scenario_from_data(data), engine=eng, max_time=120, seed=world_seed)
    return kind, run.completed, eng.state.blocked


@pytest.mark.parametrize("task,episode", [("packing", 3)])
def test_the_verifier_finds_what_the_monte_carlo_ran_into(task, episode, monkeypatch):
    """The engine, run on a Monte-Carlo draw (seed 0) that ended ``blocked`` before N25, and
    the verifier name the same waits with the rule removed from both; with it, the engine
    completes the draw. (If the draws change, the episode is no longer the one meant.)"""
    kind, completed, blocked = _engine_blocked(task, episode)
    assert completed and blocked is None
    _he_watches_homes(monkeypatch)
    kind, completed, blocked = _engine_blocked(task, episode)
    if kind != "move_away" or completed or blocked is None:
        pytest.skip(f"episode {episode} of {task} is no longer a blocked move-away ({kind})")
    dead = _deadlocks(verify(find_task(task), interventions=1))
    ok = []
    for d in dead:
        ok.append(all(any(w.startswith(f"{robot} {where}") for w in _waits(d))
                      and any(c.startswith(f"{robot} {where}")
                              and (c.endswith(f"(refers to {', '.join(on)})") or not on)
                              for c in d.conditions)
                      for robot, where, on in blocked))
    assert any(ok), (blocked, [d.conditions for d in dead])


@pytest.mark.parametrize("task", task_names())
def test_one_intervention_explores_each_shipped_task_in_seconds(task):
    spec = find_task(task)
    t = time.perf_counter()
    report = verify(spec, interventions=1)
    assert time.perf_counter() - t < 20.0
    assert not report.truncated
    assert not report.by_kind("unreachable-phase")
    # one more person's act explores more, never less
    assert verify(spec, interventions=0).states < report.states


def test_stacking_has_no_wait_to_deadlock_on_even_with_two_interventions():
    report = verify(find_task("stacking"), interventions=2)
    assert report.ok(), [f.message for f in report.findings]


# -- the report --------------------------------------------------------------------------------


def test_the_state_cap_is_reported_and_proves_nothing():
    report = verify(find_task("packing"), interventions=1, max_states=50)
    assert report.truncated and report.states == 50 and not report.ok()
    assert not report.by_kind("unreachable-phase")  # not reached yet is not unreachable
    assert report.to_dict()["truncated"] is True


def test_the_report_is_json_and_names_what_was_explored():
    report = verify(find_task("packing"), interventions=2)
    data = json.loads(json.dumps(report.to_dict()))
    assert data["task"] == "packing" and data["ok"] is False
    assert data["interventions"] == 2 and data["states"] == report.states
    assert data["kinds"] == ["take_over", "hand_over", "move_away", "hold", "pass_by"]
    f = data["findings"][0]
    assert set(f) == {"kind", "message", "trace", "robots", "conditions", "state"}
    assert f["kind"] == "deadlock" and f["trace"] and f["state"]


def test_bad_arguments_are_refused():
    spec = _spec("gate-cycle")
    with pytest.raises(ValueError):
        verify(spec, interventions=-1)
    with pytest.raises(ValueError):
        verify(spec, max_states=0)
    with pytest.raises(ValueError, match="unknown intervention kinds"):
        verify(spec, kinds=("juggle",))
    with pytest.raises(ValueError, match="not a successor"):
        replay(spec, ("A1 reaches B",))


# -- properties --------------------------------------------------------------------------------

_CONDITIONS = ["at_target(A2.1)", "at_target(A1.1)", "at_home(A1.1)", "at_home(A2.1)",
               "c(A2, 1)", "c(A1, 1)", "far(A1, A1.1)", "near(A2, A2.1)", "touched(B)",
               "not at_target(A2.1)", "untouched(C)", "at_target(A1.1) and far(A1, A1.1)"]
_term = st.one_of(st.none(), st.builds(CollabTerm, st.sampled_from(_CONDITIONS), st.booleans()))


@st.composite
def _two_arm_specs(draw) -> TaskSpec:
    def sub(obj: str, x: float) -> SubtaskSpec:
        return SubtaskSpec(obj, target=(x, 0.0, 0.02), approach=draw(_term),
                           manipulate=draw(_term), leave=draw(_term))

    return TaskSpec(
        name="random", objects=(ObjectSpec("B", (-0.2, 0.2, 0.02)),
                                ObjectSpec("C", (0.2, 0.2, 0.02))),
        robots=(RobotSpec("A1", home=(-0.3, -0.1, 0.3), start=draw(_term),
                          subtasks=(sub("B", -0.1),)),
                RobotSpec("A2", home=(0.3, -0.1, 0.3), start=draw(_term),
                          subtasks=(sub("C", 0.1),))))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_two_arm_specs())
def test_the_verifier_is_deterministic_monotone_and_every_trace_replays_to_its_state(spec):
    """Over random two-arm specs: the same spec gives the same report; every deadlock's trace
    replays event by event to the state it names, and that state is a deadlock; and a person's
    act only adds behaviours (every deadlock without one is found with one too)."""
    kinds = ("move_away", "take_over", "pass_by")
    reports = []
    for n in (0, 1):
        a = verify(spec, interventions=n, kinds=kinds)
        assert a.to_dict() == verify(spec, interventions=n, kinds=kinds).to_dict()
        for d in _deadlocks(a):
            r = replay(spec, d.trace, interventions=n, kinds=kinds)
            assert r.deadlock and r.state == d.state
            assert set(d.robots) <= {"A1", "A2"} and d.conditions
        reports.append(a)
    none, one = ({(d.robots, d.conditions) for d in _deadlocks(r)} for r in reports)
    assert none <= one
    assert reports[0].states <= reports[1].states


def test_a_push_that_cannot_bring_its_block_back_is_redone_from_its_placement():
    """N26: the Monte-Carlo's assembly draw 4 (seed 0): a person moves YR 19 cm off the bar
    while A1 holds the bar for A2's push. The stall's redo starts from A2's placement of YR, not
    the push (which cannot bring it back, N17). With the start gate as the paper prints it the
    engine ends ``blocked`` on the cycle the verifier names (PUSH_BEYOND), instead of pushing
    at the block until the time runs out."""
    r, blocked, starts = _push_starts(_assembly_as_printed())
    assert not r.completed and blocked is not None
    assert {f"{a} {w}" for a, w, _ in blocked} == {"A1 S3 manipulate", "A2 before S4"}
    assert len(starts) == 1  # the push, and none against the moved block


def test_a_placement_redone_while_the_partner_holds_the_bar_completes_with_the_shipped_gate():
    """N30: the same draw with the shipped start gate ("... or A1 holds the bar"): A2 places
    YR again while A1 holds the bar, pushes it once more, and the task completes, every phase
    within the spec (no order violation)."""
    r, blocked, starts = _push_starts(find_task("assembly"))
    assert r.completed and blocked is None and r.success, r.failure
    # the push, and again after the placement (which re-engages the block a time or two as
    # the finger slides along it: measured 3 starts within 0.4 s), never at it for long
    assert 2 <= len(starts) <= 5 and starts[-1] - starts[1] < 1.0, starts


def test_the_printed_gate_has_a_cycle_the_shipped_one_has_not_up_to_two_interventions():
    """N30: `reactask verify assembly` with the paper's r̄_2^0 finds N26's cycle at one
    intervention; the shipped gate has no deadlock at one or two."""
    assert _deadlocks(verify(_assembly_as_printed(), interventions=1))
    assert not _deadlocks(verify(find_task("assembly"), interventions=2))


def _push_starts(spec):
    """Monte-Carlo draw 4 of assembly: the run, the engine's blocked, and when A2's push (S2
    manipulate) began, each time."""
    from reactask.eval.interventions import draw_intervention
    from reactask.eval.montecarlo import episode_seed
    from reactask.eval.runner import run_episode
    from reactask.specs import scenario_from_data

    rng, seed = episode_seed(0, 4)
    kind, data = draw_intervention(spec, rng)
    assert kind == "move_away"
    starts: list[float] = []
    last: list = [None]

    def watch(obs, tick, eng):
        d = tick.decisions[1]
        ph = (d.subtask, d.phase.label if d.phase is not None else None)
        if ph == (2, "manipulate") and last[0] != ph:
            starts.append(obs.time)
        last[0] = ph
    eng = Engine(spec)
    r = run_episode(spec, scenario_from_data(data), engine=eng, max_time=60, seed=seed,
                    on_step=watch)
    return r, eng.state.blocked, starts


def test_a_push_asked_again_for_a_block_beyond_it_chatters_mutant(monkeypatch):
    monkeypatch.setattr(Engine, "_redo_from", lambda self, x, n, ctx: n)
    spec = _assembly_as_printed()
    _, blocked, starts = _push_starts(spec)
    assert len(starts) > 20 and blocked is None  # approach <-> manipulate, nothing named
    # ... and the verifier, without the rule, no longer sees the cycle
    monkeypatch.setattr(V._Verifier, "redo_from", lambda self, D, x, n: n)
    assert not _deadlocks(verify(spec, interventions=1))


def test_a_redo_chain_runs_down_the_sequence_in_the_engine():
    """Kinematic Monte-Carlo, packing draw 70 (seed 0): a person moves the packed c1 out. A1
    places it again and touches c2 again for A2's fix; A2, leaving that fix, does S2 again
    (A1 holds c2 "until A2 touches c2") instead of going on to S4, whose press waits for A1 at
    home, and the holds run down the sequence: the task completes (N29)."""
    kind, completed, blocked = _engine_blocked("packing", 70)
    assert kind == "move_away" and completed and blocked is None


def test_a_redo_chain_blocks_without_the_rule_mutant(monkeypatch):
    """Engine._awaited_again removed: the same draw ends blocked, each arm holding a
    manipulation for the other (A1 at S2's, A2 at S4's), as on 2026-12-20 before the rule."""
    monkeypatch.setattr(Engine, "_awaited_again", lambda self, k, rs, nxt, ctx: None)
    kind, completed, blocked = _engine_blocked("packing", 70)
    assert not completed and blocked is not None
    assert {w[1] for w in blocked} == {"S2 manipulate", "S4 manipulate"}
