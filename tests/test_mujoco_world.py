"""Tier 3 in physics: the engine drives MuJoCo arms through the three tasks and all 13 cases."""

import math

import pytest

pytest.importorskip("mujoco")
pytest.importorskip("mink")

from reactask.core import Mode  # noqa: E402
from reactask.eval.runner import run_episode  # noqa: E402
from reactask.specs import find_scenario, find_task  # noqa: E402
from reactask.specs.registry import scenario_names  # noqa: E402
from reactask.worlds.mujoco.world import MujocoWorld  # noqa: E402

pytestmark = pytest.mark.slow


def test_stacking_completes_in_physics_with_every_phase_in_order():
    spec = find_task("stacking")
    r = run_episode(spec, world=MujocoWorld(spec), max_time=60)
    assert r.completed, r.failure
    phases = [(s.subtask, s.phase) for s in r.segments("A1") if s.phase != "wait"]
    assert phases == [(i, p) for i in (1, 2, 3) for p in ("approach", "manipulate", "leave")]
    # the yellow brick rests on the two blue blocks, where the physics put it
    o3 = r.final_objects["O3"]
    assert math.dist(o3, (-0.04, 0.02, 0.06)) <= 0.01


# Expected cut-points the physics does not reproduce feature for feature, with the cut it takes
# instead, which must still be the reaction the paper's text describes (docs/paper-notes.md N14).
PHYSICS_DIFFERS: dict = {
    # (Until N22, P-(c)'s second A2 cut differed here: h_e stopped A2 2 cm before c1's fix point
    # and it left to reset, [0 0 1 0] -> 3. With speed and separation monitoring A2 stops short
    # of the hand in both worlds and takes the same cut, [1 1 1 0] -> 1.)
    # (Until 2026-12-18 S-(g)'s first cut differed: the person pictured the arm from its base
    # to the gripper and waited for A1's gripper to rise from O5's side, [0 1 0 0] -> 3. Seeing
    # the MuJoCo arm's own capsules, the hand reaches O5 with A1 still there, as in the paper:
    # [0 0 0 0] -> 3.)
    # A-(c)'s A2: the paper redoes the push (next subtask 2). In physics the person, going
    # round the arms with YR in hand, stops 9 cm beside the bar (the robots resume: a still
    # hand) and sets YR down where the bar, moved since by A2, lies 4 cm away; a press along
    # the bar cannot bring it there (N30), so A2 places YR again first, then pushes it.
    ("A-c", 1): {"agent": "A2", "subtask": 3, "features": [1, 0, 1, 1], "cut_phase": 1,
                 "next_subtask": 1},
}


def _takes(back, want) -> bool:
    return any(a == want["agent"] and i == want.get("subtask", i)
               and f == tuple(want["features"]) and j == want["cut_phase"]
               and ("next_subtask" not in want or n == want["next_subtask"])
               for a, i, f, j, n in back)


# Cases not reached in physics, each strict: the day one completes, its marker must go. (A-(c)
# was one until the blocks were placed in the bar's frame, N22 item 10: its redo of the push
# had knocked YR off a bar 1 cm off its spot.)
NOT_IN_PHYSICS: dict[str, str] = {}


@pytest.mark.parametrize("name", [
    pytest.param(n, marks=pytest.mark.xfail(reason=NOT_IN_PHYSICS[n], strict=True))
    if n in NOT_IN_PHYSICS else n for n in scenario_names()])
def test_every_case_in_physics(name):
    """Each case of Sec. V.B in MuJoCo: the task completes with every object at rest at its
    target, nothing topples or drops, every hazard is an event that decides success (issue 11:
    measured, whatever it is), and every cut-point the paper gives for the case (its scenario
    file's ``expect.cut``) is taken."""
    sc = find_scenario(name)
    spec = find_task(sc.task)
    r = run_episode(spec, sc, world=MujocoWorld(spec, sc), max_time=120)
    assert r.completed, r.failure
    m = r.metrics
    keys = ("unsafe_contacts", "midair_releases", "tugs", "order_violations")
    assert r.success == (r.completed and not any(m[k] for k in keys)), m
    assert m["unsafe_contacts"] == sum(1 for h in r.hazards
                                       if h["kind"] == "contact" and h["unsafe"]), r.hazards
    assert m["toppled_objects"] == 0 and m["dropped_objects"] == 0, m
    back = [(s.agent, s.cut_subtask, s.features, s.cut_phase, s.next_subtask)
            for s in r.mode_switches if s.to is Mode.AM and s.features is not None]
    for k, want in enumerate(sc.expect.cut):
        if (name, k) in PHYSICS_DIFFERS:
            assert not _takes(back, want), f"{name} cut {k} now matches: drop PHYSICS_DIFFERS"
            want = PHYSICS_DIFFERS[name, k]
        assert _takes(back, want), (want, back)


def test_no_trigger_into_a_still_hand_is_an_unsafe_contact_in_physics():
    """Issue 11's done-when in MuJoCo: the robot without the trigger drives its block into a
    still hand; the run reports the contact (time, parts, reason) and is no success."""
    from pathlib import Path

    from reactask.eval.methods import engine_for

    spec = find_task("stacking")
    sc = find_scenario(Path(__file__).parent / "scenarios" / "still-hand.yaml")
    r = run_episode(spec, sc, world=MujocoWorld(spec, sc), engine=engine_for(spec, "no_trigger"),
                    max_time=40)
    assert r.metrics["unsafe_contacts"] >= 1 and not r.success
    hit = next(h for h in r.hazards if h["kind"] == "contact" and h["unsafe"])
    assert hit["robot"] == "A1" and hit["robot_part"] == "gripper" and hit["tcp_speed"] > 0.1
    assert hit["force_n"] > 0 and hit["limit_n"] >= 280


def test_the_method_stops_short_of_a_still_hand_in_physics():
    """Issue 12 in MuJoCo: the still hand where A1 puts O1 down. The method (speed and
    separation monitoring, N22) completes without touching it; the paper's method as printed
    drives into it."""
    from pathlib import Path

    from reactask.eval.methods import engine_for

    spec = find_task("stacking")
    sc = find_scenario(Path(__file__).parent / "scenarios" / "still-hand.yaml")
    r = run_episode(spec, sc, world=MujocoWorld(spec, sc), engine=engine_for(spec, "method"),
                    max_time=90)
    assert r.success, r.failure
    assert r.metrics["human_robot_contacts"] == 0
    bare = run_episode(spec, sc, world=MujocoWorld(spec, sc), engine=engine_for(spec, "paper"),
                       max_time=90)
    assert bare.metrics["unsafe_contacts"] >= 1


def test_a_still_hand_beside_a_carried_block_and_a_hand_on_the_bar_in_physics(monkeypatch):
    """Issue 12 in MuJoCo: the paper's method as printed lets O3 go 8 cm above the table when a
    still hand is beside it (Ω_H^3's leave); the method holds it. A hand on the bar away from
    its centre: the method completes without a hazard (the paper's tugs the bar). These people
    do not keep clear of the grippers (the drawn ones do): the rules under test are the
    robot's, with a hand where it should not be."""
    from pathlib import Path

    from reactask.worlds.human import ScriptedHuman

    monkeypatch.setattr(ScriptedHuman, "_robot_bodies", lambda self, skip: [])

    from reactask.eval.methods import engine_for

    here = Path(__file__).parent / "scenarios"
    spec = find_task("stacking")
    sc = find_scenario(here / "still-beside.yaml")
    r = run_episode(spec, sc, world=MujocoWorld(spec, sc), engine=engine_for(spec, "method"),
                    max_time=90)
    assert r.completed and r.metrics["midair_releases"] == 0, r.hazards
    bare = run_episode(spec, sc, world=MujocoWorld(spec, sc), engine=engine_for(spec, "paper"),
                       max_time=90)
    assert bare.metrics["midair_releases"] >= 1
    spec = find_task("assembly")
    sc = find_scenario(here / "bar-hand.yaml")
    r = run_episode(spec, sc, world=MujocoWorld(spec, sc), engine=engine_for(spec, "method"),
                    max_time=90)
    assert r.success, r.failure


@pytest.mark.parametrize("name", ["yr-off-held", "yl-off-sideways"])
def test_a_block_set_down_off_the_bar_is_placed_again_in_physics(name):
    """N30 in physics: YR set down beside the bar while A1 holds it (A2 places it again under
    A1's hold), YL set down beside the bar (A1 places it again before its push): both complete
    strictly."""
    from pathlib import Path

    spec = find_task("assembly")
    sc = find_scenario(Path(__file__).parent / "scenarios" / f"{name}.yaml")
    r = run_episode(spec, sc, world=MujocoWorld(spec, sc), max_time=120)
    assert r.success, (r.failure, r.hazards)
    who = "A2" if name == "yr-off-held" else "A1"
    again = [s for s in r.segments(who) if s.subtask == (1 if who == "A2" else 2)
             and s.phase == "manipulate" and s.mode == "AM"]
    assert len(again) >= 2  # the placement, and once more


def test_assembly_and_packing_complete_in_physics():
    for task in ("assembly", "packing"):
        spec = find_task(task)
        r = run_episode(spec, world=MujocoWorld(spec), max_time=90)
        assert r.completed, (task, r.failure)
        assert r.metrics["toppled_objects"] == 0, (task, r.metrics)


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
    assert r.completed, r.failure
    assert math.dist(r.final_objects["part"], (0.3, 0.2, 0.02)) <= 0.01


def test_the_specs_arm_reach_is_within_the_mujoco_arms():
    """check's reach limit (core.task.ARM_REACH, from the shoulder) is one the MuJoCo UR5e can
    meet: below its links' length, and from the same shoulder height."""
    from reactask.core.task import ARM_REACH, SHOULDER_HEIGHT
    from reactask.worlds.mujoco import arm as A

    assert SHOULDER_HEIGHT == A.D1
    assert ARM_REACH < abs(A.A2) + abs(A.A3) + A.D5 + A.D6


def _drift_after_done(spec, extra: float = 2.0) -> dict[str, float]:
    """Run ``spec`` alone in MuJoCo until every arm is done, then ``extra`` seconds more; for
    each arm, how far its TCP strays from where it was when it was first done."""
    from reactask.core import Engine

    world = MujocoWorld(spec, None, dt=0.01, seed=0)
    engine = Engine(spec)
    first: dict[str, tuple] = {}
    worst: dict[str, float] = {}
    end = None
    for _ in range(int(120 / world.dt)):
        obs = world.observe()
        tick = engine.step(obs)
        for k, d in enumerate(tick.decisions):
            if d.reason == "done":
                x = tuple(obs.positions[k])
                first.setdefault(d.agent, x)
                worst[d.agent] = max(worst.get(d.agent, 0.0), math.dist(x, first[d.agent]))
        if end is None and len(first) == len(spec.robots):
            end = obs.time + extra
        if end is not None and obs.time >= end:
            break
        world.step(tick.decisions)
    assert end is not None, "the task did not finish"
    return worst


@pytest.mark.parametrize("task", ["stacking", "assembly", "packing", pytest.param(
    "three-arm", marks=pytest.mark.xfail(strict=True, reason="tests/tasks/three-arm.yaml does "
                                         "not finish in MuJoCo (A1 never places O1: issue 14)"))])
def test_an_arm_that_is_done_holds_still(task):
    """Issue 14: an arm done at home stays there (<= 1 cm after its last leave). It swung 3-8 cm
    for half a second when its wrist turned back to yaw 0 with no subtask, which flipped a
    partner's "at home"."""
    from pathlib import Path

    from reactask.specs import load_task

    spec = (load_task(Path(__file__).parent / "tasks" / "three-arm.yaml") if task == "three-arm"
            else find_task(task))
    worst = _drift_after_done(spec)
    assert set(worst) == {r.name for r in spec.robots}
    assert all(v <= 0.01 for v in worst.values()), worst


# Monte-Carlo draws (seed 0) that failed in physics on 2026-12-19 before that day's changes, each
# with what went wrong then: stacking 8, a hand-over whose pads jolted the arm as they closed on
# the held-out block (a "tug" by the one-tick measure, N21 amended); assembly 16, a take-over
# from pads that hold firm (the arm was dragged, and the person let go just as it yielded: YR
# fell 5 cm); assembly 10, a person who put YR on the bar from the side (bar and block shoved
# 12 cm), and once put down from above, the start gate of N24 (blocked); assembly 17, pads that
# had centred YR by 5 mm, read as a pull the tick a hand came near (the gripper opened against
# the hand: an unsafe contact). Each now succeeds strictly.
MC_DRAWS = [("stacking", 8), ("assembly", 16), ("assembly", 10), ("assembly", 17)]


@pytest.mark.parametrize("task,episode", MC_DRAWS)
def test_monte_carlo_draws_that_failed_in_physics_now_succeed(task, episode):
    from reactask.eval.montecarlo import run_one

    out = run_one(task, episode, 0, world="mujoco", methods=("method",))
    m = out["methods"]["method"]
    assert m["success"], (out["kind"], m["failure"],
                          [h for h in m["hazards"] if h.get("unsafe") and h["kind"] != "ssm"])
