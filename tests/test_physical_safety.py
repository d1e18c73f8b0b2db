"""Issue 12: physical safety by construction (paper-notes N22).

1. Speed and separation monitoring in the core (reactask.core.ssm.speed_limit), with
   hand-worked numbers: the limit toward a still hand, away from it, inside S_p, the hand-over
   exception, not finite geometry.
2. The engine: every decision carries the limit (speed_scale), a protective stop below it, HM
   without a target when the robot's own pose is invalid, f3 to an object's box.
3. Scenarios in the kinematic world (MuJoCo: tests/test_mujoco_world.py): a still hand at a
   target, a still hand beside a carried block, a person who keeps holding a handed-over
   object, a hand on the bar away from its centre, the out-of-order redos of N16 without a
   stall release.
4. Properties over random still hands: no unsafe contact, no mid-air release, no TCP faster
   than its limit; and the same check fails with the rules removed (separation=False).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from reactask.core.engine import Engine, EngineOptions
from reactask.core.geometry import box_distance
from reactask.core.model import TaskModel
from reactask.core.ssm import allowed_speed, person_segments, robot_parts, speed_limit
from reactask.core.task import SafetyParams
from reactask.core.types import Mode
from reactask.eval.methods import engine_for
from reactask.eval.runner import run_episode
from reactask.specs import find_scenario, find_task
from reactask.specs.scenario import scenario_from_data
from reactask.worlds.human import ScriptedHuman
from reactask.worlds.kinematic import KinematicWorld

P = SafetyParams()
DOWN, UP = (0.0, 0.0, -1.0), (0.0, 0.0, 1.0)


def _one(hand, tcp=(0.0, 0.0, 0.2), direction=DOWN, exempt=None, v_h=0.1):
    return speed_limit(robot_parts(None, tcp), [(v_h, person_segments(hand))], P, exempt,
                       direction)


# -- 1. speed_limit, by hand --------------------------------------------------------------------

def test_limit_toward_a_still_hand_below_the_fingers():
    # The hand 15 cm below the TCP: fingers (r 0.03) to palm (r 0.045), 7.5 cm of separation.
    # S_p(0.1, v) = 0.1 (0.1 + v/3) + 0.1 v + v^2/6 + 0.03 = 0.075 gives v = 0.2083 m/s.
    limit, sep = _one((0.0, 0.0, 0.05))
    assert sep == pytest.approx(0.075)
    assert limit == pytest.approx(0.2083, abs=5e-4)
    assert limit == pytest.approx(allowed_speed(0.075, 0.1, P))


def test_limit_ignores_a_hand_the_robot_moves_away_from():
    limit, _ = _one((0.0, 0.0, 0.05), direction=UP)
    assert limit == math.inf


def test_inside_the_stopped_distance_only_a_slow_retreat_is_allowed():
    # 2 cm of separation: even a stopped robot is within S_p(0.1, 0) = 0.04 m.
    hand = (0.0, 0.0, 0.2 - 0.03 - 0.045 - 0.02)
    assert _one(hand)[0] == 0.0
    assert _one(hand, direction=UP)[0] == pytest.approx(0.8 * P.contact_speed)


def test_hand_over_exception_lets_the_gripper_close_slowly():
    hand = (0.0, 0.0, 0.2 - 0.03 - 0.045 - 0.01)
    assert _one(hand)[0] == 0.0
    assert (_one(hand, exempt=lambda n, q, is_hand: True)[0]
            == pytest.approx(0.8 * P.contact_speed))


def test_hand_over_caps_the_whole_speed_of_a_slanted_approach():
    # The gripper comes in at 45° to the line to the palm, 1 cm from it: toward the hand that is
    # 0.707 of its speed. The cap is on the whole speed (a contact's relative speed), 0.08 m/s,
    # not 0.08 / 0.707 = 0.113 m/s.
    hand = (0.0, 0.0, 0.2 - 0.03 - 0.045 - 0.01)
    slant = (math.sqrt(0.5), 0.0, -math.sqrt(0.5))
    limit = speed_limit(robot_parts(None, (0.0, 0.0, 0.2)), [(0.1, person_segments(hand))], P,
                        lambda n, q, is_hand: True, slant)[0]
    assert limit == pytest.approx(0.8 * P.contact_speed)


def test_a_tracked_arm_is_measured_and_not_finite_geometry_stops():
    # The hand far, its forearm passing under the TCP.
    far = (0.6, 0.0, 0.05)
    arm = [(0.3, 0.0, 0.05), (-0.3, 0.0, 0.05)]
    alone = speed_limit(robot_parts(None, (0.0, 0.0, 0.2)), [(0.1, person_segments(far))], P,
                        None, DOWN)[0]
    with_arm = speed_limit(robot_parts(None, (0.0, 0.0, 0.2)),
                           [(0.1, person_segments(far, arm))], P, None, DOWN)[0]
    assert alone > 1.0 and with_arm < 0.25
    nan = (math.nan, 0.0, 0.0)
    assert _one(nan)[0] == 0.0


def test_box_distance_is_to_the_surface_of_the_turned_box():
    bar = (0.44, 0.02, 0.02)
    assert box_distance((0.15, 0.03, 0.0), (0.0, 0.0, 0.0), None, bar) == pytest.approx(0.02)
    assert box_distance((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), None, bar) == 0.0
    q = (math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4))  # 90 degrees about z
    assert box_distance((0.03, 0.15, 0.0), (0.0, 0.0, 0.0), q, bar) == pytest.approx(0.02)


# -- 2. the engine ------------------------------------------------------------------------------

def _settled_engine(task: str, hand, options=None, at=None):
    """An engine ticked with a still hand at ``hand`` until it has resumed work beside it (the
    robots at ``at``, by name, else at home)."""
    spec = find_task(task)
    eng = Engine(spec, options)
    home = {r.name: list(r.home) for r in spec.robots}
    home.update(at or {})
    objs = {o.name: o.position for o in spec.objects if o.present}
    last = None
    for n in range(200):
        obs = eng.observation(n * 0.01, {**home, **objs, "H": hand})
        last = eng.step(obs)
    return spec, eng, last


def test_every_decision_beside_a_still_hand_carries_its_limit():
    # A still hand 14 cm under A1, on its way down to O1: the decision is slower than the robot.
    x = (-0.22, 0.14, 0.30)
    spec, eng, tick = _settled_engine("stacking", [-0.22, 0.14, 0.16], at={"A1": x})
    (d,) = tick.decisions
    assert d.mode is Mode.AM and 0.0 < d.speed_scale < 1.0
    n = math.dist(d.target, x)
    u = tuple((d.target[i] - x[i]) / n for i in range(3))
    limit = speed_limit(robot_parts(spec.robots[0].base, x),
                        [(P.human_speed_floor, person_segments([-0.22, 0.14, 0.16]))],
                        spec.safety, None, u)[0]
    assert d.speed_scale * spec.robots[0].speed == pytest.approx(limit, rel=1e-6)
    _, _, tick = _settled_engine("stacking", [-0.22, 0.14, 0.16], EngineOptions(separation=False),
                                 at={"A1": x})
    assert tick.decisions[0].speed_scale == 1.0


def test_a_robot_whose_own_pose_is_invalid_stops_with_no_target():
    spec = find_task("stacking")
    eng = Engine(spec)
    objs = {o.name: o.position for o in spec.objects if o.present}
    t = 0.0
    for _ in range(60):
        t += 0.01
        eng.step(eng.observation(t, {"A1": spec.robots[0].home, **objs},
                                 humans={"H": "absent"}))
    eng.step(eng.observation(t + 0.01, {"A1": [-0.1, 0.1, 0.2], **objs}, humans={"H": "absent"}))
    d = eng.step(eng.observation(t + 0.02, objs, humans={"H": "absent"})).decisions[0]
    assert d.mode is Mode.HM and d.reason == "pose-invalid" and d.target is None


def test_separation_stop_and_its_mutant():
    """The still hand where A1 puts O1 down (tests/scenarios/still-hand.yaml): no contact with
    the method; the paper's method as printed (no separation rules) drives into it."""
    spec = find_task("stacking")
    sc = find_scenario("tests/scenarios/still-hand.yaml")
    r = run_episode(spec, sc, engine=engine_for(spec, "method"), max_time=90)
    assert r.success, r.failure
    assert r.metrics["min_separation"] > 0.0
    bare = run_episode(spec, sc, engine=engine_for(spec, "paper"), max_time=90)
    assert bare.metrics["unsafe_contacts"] >= 1


# -- 3. scenarios -------------------------------------------------------------------------------

def _run(name: str, method: str = "method", max_time: float = 120.0, on_step=None):
    sc = find_scenario(f"tests/scenarios/{name}.yaml")
    spec = find_task(sc.task)
    return run_episode(spec, sc, engine=engine_for(spec, method), max_time=max_time,
                       on_step=on_step)


def test_a_person_who_keeps_holding_a_handed_over_object_is_not_pulled():
    reasons = []
    r = _run("keep-holding", on_step=lambda o, t, e: reasons.append(t.decisions[0].reason))
    assert r.success, r.failure
    assert r.metrics["tugs"] == 0 and "hand-on-object" in reasons
    # A few mode switches for the intervention, not a tug of war (documented: N22)
    assert len(r.mode_switches) <= 8
    paper = _run("keep-holding", "paper")
    assert paper.metrics["tugs"] >= 1


def test_a_still_hand_beside_a_carried_block_is_not_given_it(monkeypatch):
    # This person does not keep clear of the gripper (the drawn people do: they would wait until
    # O3 is down): the rule under test is the robot's, with a hand where it should not be.
    monkeypatch.setattr(ScriptedHuman, "_robot_bodies", lambda self, skip: [])
    seen = []

    def watch(obs, tick, eng):
        d = tick.decisions[0]
        o3 = obs.positions[eng.model.index["O3"]]
        seen.append((d.reason, d.grip, float(o3[2])))

    r = _run("still-beside", on_step=watch)
    assert r.completed and r.metrics["midair_releases"] == 0
    assert any(why == "unsupported" and grip for why, grip, _ in seen)
    # the paper's method, as printed, opens the gripper with O3 carried above the table
    opened = []

    def watch_paper(obs, tick, eng):
        rs = eng.state.robots[0]
        if not tick.decisions[0].grip and rs.i == 3 and tick.decisions[0].subtask == 3:
            opened.append(float(obs.positions[eng.model.index["O3"]][2]))

    _run("still-beside", "paper", on_step=watch_paper)
    assert opened and max(opened) > 0.04  # O3's bottom 2 cm above the table


def test_a_hand_on_the_bar_away_from_its_centre_is_at_the_bar():
    r = _run("bar-hand")
    cuts = [s for s in r.mode_switches if s.reason == "cut-point" and s.agent == "A1"
            and s.cut_subtask == 3]
    assert cuts and cuts[0].features[2] == 0  # f3: a human at the object
    # The old measure (the centre and the handles) would have missed it: 7.8 cm from the centre
    # and 9.7 cm from the nearest handle, more than tolerances.contact (6 cm).
    spec = find_task("assembly")
    hand = (-0.07, 0.035, 0.02)
    bar = next(o for o in spec.objects if o.name == "bar")
    centre = (0.0, 0.0, 0.01)
    points = [centre] + [tuple(c + h for c, h in zip(centre, v)) for v in bar.handles.values()]
    assert min(math.dist(hand, p) for p in points) > spec.tolerances.contact
    assert box_distance(hand, centre, None, bar.size) <= spec.tolerances.contact


_MOVE_AWAY = {
    "assembly": {"when": {"agent": "A1", "subtask": 5, "phase": "approach"},
                 "actions": ["enter", {"move": "YR"}, {"grasp": "YR"}, {"move": [0.1, 0.0, 0.07]},
                             {"move": [0.3, 0.18, 0.07]}, {"move": [0.3, 0.18, 0.0165]},
                             "release", "exit"]},
    "packing": {"when": {"agent": "A2", "subtask": 2, "phase": "approach"},
                "actions": ["enter", {"move": "c1"}, {"grasp": "c1"}, {"move": [0.0, 0.02, 0.07]},
                            {"move": [-0.34, 0.24, 0.07]}, {"move": [-0.34, 0.24, 0.01]},
                            "release", "exit"]},
}


@pytest.mark.parametrize("task", sorted(_MOVE_AWAY))
def test_an_out_of_order_redo_completes_within_the_spec(task, monkeypatch):
    """N16 -> N22, N29: no wait is given up; the robot a waiting partner's condition refers to
    does its finished subtask again, so the partner can go on. Without both redo rules (the
    stall's never firing, and none asked for as a robot chooses its next subtask) the robots
    wait on each other for ever."""
    sc = scenario_from_data({"name": f"move-away-{task}", "task": task,
                             "steps": [_MOVE_AWAY[task]]})
    spec = find_task(task)
    r = run_episode(spec, sc, max_time=150)
    assert r.completed, r.failure
    assert r.metrics["order_violations"] == 0
    slow = dataclasses.replace(spec, trigger=dataclasses.replace(spec.trigger,
                                                                 stall_release=1000.0))
    monkeypatch.setattr(Engine, "_awaited_again", lambda self, k, rs, nxt, ctx: None)
    r2 = run_episode(slow, sc, max_time=60)
    assert not r2.completed and r2.metrics["order_violations"] == 0


def test_a_deadlock_no_redo_ends_is_reported_blocked():
    """Two robots each waiting in its approach for the other's object to be placed: neither
    can begin, no finished subtask done again would help: blocked, with the cycle named."""
    from reactask.core import CollabTerm, ObjectSpec, RobotSpec, SubtaskSpec, TaskSpec

    spec = TaskSpec(name="cycle", robots=(
        RobotSpec("A1", home=(-0.3, -0.2, 0.3), base=(-0.4, -0.3, 0.0), subtasks=(
            SubtaskSpec("B", target=(-0.1, 0.0, 0.02), approach=CollabTerm("at_target(A2.1)",
                                                                         until=True)),)),
        RobotSpec("A2", home=(0.3, -0.2, 0.3), base=(0.4, -0.3, 0.0), subtasks=(
            SubtaskSpec("C", target=(0.1, 0.0, 0.02), approach=CollabTerm("at_target(A1.1)",
                                                                        until=True)),)),
    ), objects=(ObjectSpec("B", (-0.2, 0.2, 0.02)), ObjectSpec("C", (0.2, 0.2, 0.02))))
    eng = Engine(spec)
    r = run_episode(spec, engine=eng, max_time=30)
    assert not r.completed
    # each waits on the other's current subtask: there is no finished one to do again
    assert eng.state.blocked is not None
    assert {b[0] for b in eng.state.blocked} == {"A1", "A2"}
    assert {b[2] for b in eng.state.blocked} == {("A2.1",), ("A1.1",)}


def _heavy(spec, name: str, mass: float):
    return dataclasses.replace(spec, objects=tuple(
        dataclasses.replace(o, mass=mass) if o.name == name else o for o in spec.objects))


def test_an_object_too_heavy_to_hand_over_is_never_let_go_to_a_hand():
    """Sec. V.D: S-(f)'s person takes O4 from A1's gripper and pulls it to its target. Light
    (the default mass of a 4 cm block, 0.17 kg), A1 yields; at 5 kg (> safety.release_mass, 2
    kg) it keeps its grip, still, whatever the hand does, and places O4 itself once the hand has
    gone; the person, feeling the grip hold, lets go."""
    spec = find_task("stacking")
    sc = find_scenario("S-f")
    o4 = next(o for o in spec.objects if o.name == "O4")
    assert o4.weight == pytest.approx(0.1728) and spec.safety.release_mass == 2.0
    for mass, gives in ((None, True), (5.0, False)):
        s = _heavy(spec, "O4", mass)
        seen = []

        def watch(obs, tick, eng):
            d = tick.decisions[0]
            o = obs.positions[eng.model.index["O4"]]
            hand = obs.positions[eng.model.index["H"]]
            on = box_distance(hand, o, None, o4.size) <= spec.tolerances.contact
            seen.append((d.reason, d.grip, on, d.subtask))

        world = KinematicWorld(s, sc)
        r = run_episode(s, sc, world=world, engine=Engine(s), on_step=watch, max_time=90)
        assert r.completed and r.metrics["midair_releases"] == 0
        opened_on_hand = any(on and not grip and sub == 4 for _, grip, on, sub in seen)
        assert opened_on_hand is gives
        assert ("too-heavy" in {why for why, *_ in seen}) is not gives
        tugs = [h for h in r.hazards if h["kind"] == "tug"]
        if gives:
            assert not tugs
        else:
            # the person's pull meets a grip that does not give: they let go ("handed back"),
            # or, pulling on, tug it themselves (measured as theirs)
            assert all(h["reason"].startswith("H pulled O4") for h in tugs)
            assert tugs or any(a == "handed back" for _, _, a in world.humans[0].log)


def _three_arm(chronological: bool):
    """tests/scenarios/unrelated-arm.yaml on tests/tasks/three-arm.yaml; with
    ``chronological`` every robot's cut-point waits for every earlier one (N11 before issue 12:
    the rule removed)."""
    sc = find_scenario("tests/scenarios/unrelated-arm.yaml")
    spec = find_task("tests/tasks/three-arm.yaml")
    eng = Engine(spec)
    if chronological:
        eng.model.related = (frozenset(range(3)),) * 3
    waited = {"A1": 0.0, "A2": 0.0, "A3": 0.0}

    def watch(obs, tick, eng):
        for d in tick.decisions:
            if d.reason == "cut-point-order":
                waited[d.agent] += 0.01

    return run_episode(spec, sc, engine=eng, on_step=watch), waited


def test_cut_points_wait_only_for_robots_the_conditions_relate():
    """Item 7: A1 and A2 build a stack together, A3 sorts its own blocks; a person passes while
    A1 and A3 carry. A2 still waits for A1's earlier cut-point (its approach reads A1.1), A3
    does not; the chronological order of every robot would keep A3 idle for A1's carry."""
    assert TaskModel(find_task("tests/tasks/three-arm.yaml")).related == (
        frozenset({0, 1}), frozenset({0, 1}), frozenset({2}))
    r, waited = _three_arm(chronological=False)
    assert r.success, r.failure
    cuts = {s.agent: s.cut_phase for s in r.mode_switches if s.reason == "cut-point"}
    assert cuts == {"A1": 2, "A2": 2, "A3": 2}
    assert waited["A3"] == 0.0 and waited["A2"] > 0.5
    old, old_waited = _three_arm(chronological=True)
    assert old.success and old_waited["A3"] > 0.5
    # the idle time it saves: A3's wait, and the cell's cycle
    assert old.metrics["idle_time"]["A3"] - r.metrics["idle_time"]["A3"] == pytest.approx(
        old_waited["A3"], abs=0.05)
    assert old.sim_time - r.sim_time > 0.5


# -- 4. properties over random still hands ------------------------------------------------------

def _still_hand(task: str, x: float, y: float, z: float, t0: float) -> dict:
    return {"name": "still", "task": task, "steps": [
        {"when": {"time": t0}, "actions": ["enter", {"move": [x, y, z]}, {"wait": 8.0}, "exit"]}]}


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow],
          derandomize=True)
@example(x=0.0, y=0.0, z=0.125, t0=2.5)  # the hand comes to the gripper as it retreats
@given(x=st.floats(-0.3, 0.3), y=st.floats(-0.05, 0.3), z=st.floats(0.02, 0.2),
       t0=st.floats(0.0, 8.0))
def test_no_robot_moves_into_a_still_hand_anywhere_or_outruns_its_limit(x, y, z, t0):
    """Wherever a hand comes to rest, the robot never touches it faster than
    ``safety.contact_speed`` (at rest, or retreating at 0.8 of it: a contact the person makes
    with a stopped or retreating robot is still counted as unsafe by the evaluation, since the
    hand may rest where the gripper is), never moves faster than its decision allows, and never
    lets go of an object in mid-air. (Derandomized: the same draws in every CI run.)"""
    spec = find_task("stacking")
    sc = scenario_from_data(_still_hand("stacking", x, y, z, t0))
    world = KinematicWorld(spec, sc)
    prev = {}

    def watch(obs, tick, eng):
        for d, r in zip(tick.decisions, spec.robots):
            assert 0.0 <= d.speed_scale <= 1.0
            ee = tuple(world.ee[r.name])
            if r.name in prev:
                p_ee, p_cap = prev[r.name]
                assert math.dist(ee, p_ee) <= p_cap * world.dt + 1e-9
            prev[r.name] = (ee, d.speed_scale * r.speed if d.mode is Mode.AM else 0.0)

    r = run_episode(spec, sc, world=world, engine=engine_for(spec, "method"), max_time=45,
                    on_step=watch)
    for h in r.hazards:
        if h["kind"] == "contact" and h["unsafe"]:
            # the person came to the stopped (or slowly retreating) robot
            assert h["tcp_speed"] <= spec.safety.contact_speed, h
    assert r.metrics["midair_releases"] == 0 and r.metrics["tugs"] == 0


def test_the_kinematic_world_obeys_speed_scale():
    spec = find_task("stacking")
    world = KinematicWorld(spec)
    start = list(world.ee["A1"])
    from reactask.core.types import Decision, Phase

    d = Decision("A1", Mode.AM, 1, Phase.APPROACH, False, (start[0] + 1.0, start[1], start[2]),
                 False, speed_scale=0.25)
    world.step([d])
    moved = math.dist(world.ee["A1"], start)
    assert moved == pytest.approx(0.25 * spec.robots[0].speed * world.dt)


def test_release_only_when_supported_or_pulled_over_random_hand_streams():
    """Over random take-overs and hand-overs (the Monte-Carlo's people), the method never lets
    go of an object in mid-air and never pulls against a hand; the paper's method as printed
    does, on the same draws."""
    from reactask.eval.interventions import draw_intervention

    spec = find_task("stacking")
    rng = np.random.default_rng(7)
    bad_paper = 0
    for kind in ("take_over", "hand_over", "take_over", "hand_over", "take_over", "hand_over"):
        _, data = draw_intervention(spec, rng, kind)
        sc = scenario_from_data(data)
        r = run_episode(spec, sc, engine=engine_for(spec, "method"), max_time=90)
        assert r.metrics["midair_releases"] == 0 and r.metrics["tugs"] == 0, (kind, r.hazards)
        p = run_episode(spec, sc, engine=engine_for(spec, "paper"), max_time=90)
        bad_paper += p.metrics["midair_releases"] + p.metrics["tugs"]
    assert bad_paper >= 1


def test_an_arm_point_that_is_not_finite_makes_the_person_unknown():
    """Fail safe on the new input: a tracked hand with a NaN elbow is a doubtful person, present
    and moving: every robot in HM. Without the check the engine would measure to a NaN segment
    and stop by the limit (0) only while it is near; the rule stops every robot at once."""
    spec = find_task("assembly")
    eng = Engine(spec)
    home = {r.name: list(r.home) for r in spec.robots}
    objs = {o.name: o.position for o in spec.objects if o.present}
    hand = [0.0, 0.6, 0.2]  # far from every arm
    arm = [[0.0, 0.68, 0.25], [0.0, 0.8, 0.4], [0.1, 0.9, 0.55]]
    t = 0.0
    for _ in range(200):
        t += 0.01
        tick = eng.step(eng.observation(t, {**home, **objs, "H": hand}, body={"H": arm}))
    assert all(d.mode is Mode.AM for d in tick.decisions)
    bad = [arm[0], [math.nan, 0.8, 0.4], arm[2]]
    tick = eng.step(eng.observation(t + 0.01, {**home, **objs, "H": hand}, body={"H": bad}))
    assert all(d.mode is Mode.HM and d.reason == "human-unknown" for d in tick.decisions)


# -- 6. zones: "never reach across" ------------------------------------------------------------

def test_segment_and_box_by_hand():
    from reactask.core.geometry import in_aabb, segment_hits_aabb

    lo, hi = (0.2, -1.0, 0.0), (1.0, 1.0, 1.0)
    assert in_aabb((0.2, 0.0, 0.5), lo, hi) and not in_aabb((0.19, 0.0, 0.5), lo, hi)
    # from x = 0 to x = 0.3 at z = 0.5: enters at x = 0.2
    assert segment_hits_aabb((0.0, 0.0, 0.5), (0.3, 0.0, 0.5), lo, hi)
    # the same way 1 m too high passes over it, and one along x = 0.1 never reaches it
    assert not segment_hits_aabb((0.0, 0.0, 1.5), (0.3, 0.0, 1.5), lo, hi)
    assert not segment_hits_aabb((0.1, -0.5, 0.5), (0.1, 0.5, 0.5), lo, hi)
    # diagonal that clips the corner (0.2, 1.0): at x = 0.2, y = 1.0 exactly
    assert segment_hits_aabb((0.0, 0.8, 0.5), (0.4, 1.2, 0.5), lo, hi)
    assert not segment_hits_aabb((0.0, 0.9, 0.5), (0.4, 1.3, 0.5), lo, hi)


def test_push_reaches_by_hand():
    """N30: YL's push presses along +x (handle at -x), tolerance 1 cm."""
    from reactask.core.geometry import push_reaches

    axis, tol = (0.038, 0.0, 0.0), 0.01
    at = (-0.10, 0.0, 0.0165)
    assert push_reaches(at, (-0.03, 0.0, 0.0165), axis, tol)  # ahead on the line
    assert push_reaches(at, (-0.03, 0.009, 0.0165), axis, tol)  # 9 mm to the side
    assert not push_reaches(at, (-0.03, 0.011, 0.0165), axis, tol)  # 11 mm: no press does it
    assert push_reaches(at, (-0.109, 0.0, 0.0165), axis, tol)  # 9 mm behind: already there
    assert not push_reaches(at, (-0.111, 0.0, 0.0165), axis, tol)  # 11 mm behind: a pull
    # 8 mm behind and 8 mm aside: 11.3 mm from the nearest point ahead (the block itself)
    assert not push_reaches(at, (-0.108, 0.008, 0.0165), axis, tol)
    # draw 75: YL set down at y = 0.118, the push's target on the bar (y = 0)
    assert not push_reaches((-0.043, 0.118, 0.0165), (-0.03, 0.0, 0.0165), axis, tol)
    # a turned block (axis along y) and a handle at the centre (no axis: says nothing)
    assert push_reaches((0.0, 0.0, 0.0), (0.0, 0.2, 0.0), (0.0, 0.5, 0.0), tol)
    assert push_reaches((0.0, 0.0, 0.0), (0.3, 0.3, 0.0), (0.0, 0.0, 0.0), tol)


@settings(max_examples=300, deadline=None)
@given(ox=st.floats(-0.5, 0.5), oy=st.floats(-0.5, 0.5), gx=st.floats(-0.5, 0.5),
       gy=st.floats(-0.5, 0.5), angle=st.floats(0.0, 2 * math.pi), tol=st.floats(0.001, 0.05))
def test_push_reaches_is_the_closest_point_ahead_on_the_line(ox, oy, gx, gy, angle, tol):
    """Against a search along the ray: reachable iff some obj + s·axis (s ≥ 0) is within tol
    of the goal (away from the boundary, where the search's step decides)."""
    from reactask.core.geometry import push_reaches

    axis = (math.cos(angle), math.sin(angle), 0.0)
    best = min(math.hypot(ox + s * axis[0] - gx, oy + s * axis[1] - gy)
               for s in np.linspace(0.0, 1.5, 3001))
    if abs(best - tol) < 1e-3:
        return
    assert push_reaches((ox, oy, 0.0), (gx, gy, 0.3), axis, tol) == (best <= tol)


def _zoned_spec(zone=((0.18, -1.0, -0.1), (1.0, 1.0, 1.5))):
    from reactask.core import ObjectSpec, RobotSpec, SubtaskSpec, TaskSpec

    return TaskSpec(name="zones", robots=(
        RobotSpec("A1", home=(-0.3, -0.1, 0.3), base=(-0.3, -0.3, 0.0), subtasks=(
            SubtaskSpec("B", target=(-0.1, 0.1, 0.02)),)),
        RobotSpec("A2", home=(0.3, -0.1, 0.3), base=(0.4, -0.3, 0.0), zone=zone, subtasks=(
            SubtaskSpec("C", target=(0.1, 0.1, 0.02)),)),
    ), objects=(ObjectSpec("B", (0.3, 0.2, 0.02)), ObjectSpec("C", (0.5, 0.2, 0.02))))


def test_a_robot_is_never_sent_into_another_arms_zone():
    """B lies on A2's side (a person put it there): A1 waits where it is ("zone") instead of
    reaching across; without the rule it goes for B."""
    for zone, why in ((((0.18, -1.0, -0.1), (1.0, 1.0, 1.5)), "zone"), (None, "")):
        spec = _zoned_spec(zone)
        eng = Engine(spec)
        objs = {"B": (0.3, 0.2, 0.02), "C": (0.5, 0.2, 0.02)}
        for n in range(60):
            tick = eng.step(eng.observation(n * 0.01, {"A1": (-0.3, -0.1, 0.3),
                                                       "A2": (0.3, -0.1, 0.3), **objs},
                                            humans={"H": "absent"}))
        a1 = tick.decisions[0]
        assert a1.mode is Mode.AM and a1.reason == why
        if zone is not None:
            assert a1.waiting and a1.target == (-0.3, -0.1, 0.3)
        else:
            assert a1.target == pytest.approx((0.3, 0.2, 0.02))
        assert tick.decisions[1].reason == ""  # A2 works in its own zone


def test_packing_zones_keep_each_arm_on_its_side_over_random_people():
    """The packing task's zones: over the Monte-Carlo's interventions no TCP of A1 is ever in
    A2's zone or the reverse (N16's old stall release had A1 press c3 on A2's side), and no
    zone wait is what stops one: each episode completes, or ends ``blocked`` on an r̄ cycle
    the engine names (the first move-away draw: c1 taken out of the box while both arms fix
    c3; A1's redone "place c2" then waits for A2's "fix c2", which A2 has done, while A2 holds
    c3 until A1 is home: N22's open deadlock class, left to the verifier of issue 13). (Without
    the stall release the conditions alone keep these draws on their sides; the rule itself is
    pinned above.)"""
    from reactask.core.geometry import in_aabb
    from reactask.eval.interventions import draw_intervention

    spec = find_task("packing")
    zones = {r.name: r.zone for r in spec.robots}
    assert all(z is not None for z in zones.values())
    rng = np.random.default_rng(3)
    outcomes = []
    for kind in ("move_away", "take_over", "hand_over", "move_away"):
        _, data = draw_intervention(spec, rng, kind)
        world = KinematicWorld(spec, scenario_from_data(data))
        inside = []

        def watch(obs, tick, eng, world=world):
            for r in spec.robots:
                for other, (lo, hi) in zones.items():
                    if other != r.name and in_aabb(world.ee[r.name], lo, hi):
                        inside.append((round(obs.time, 2), r.name, other))

        blocked = []
        r = run_episode(spec, scenario_from_data(data), world=world, max_time=120,
                        on_step=lambda obs, tick, eng: (watch(obs, tick, eng),
                                                        blocked.append(eng.state.blocked)))
        assert not inside, (kind, inside[:3])
        if not r.completed:
            cycle = blocked[-1]
            assert cycle is not None, (kind, r.failure)
            assert all(not any(x.endswith(".zone") for x in on) for _, _, on in cycle)
        outcomes.append(r.completed)
    assert outcomes.count(True) >= 3, outcomes


def test_a_zone_wait_that_no_arm_can_end_is_reported_blocked():
    """B lies in A2's zone and A2 finishes and goes home: A1's zone wait can never end. It is
    read as a wait in the stall's wait-for graph, so the task is ``blocked`` on A2's zone after
    ``trigger.stall_release`` (without that, A1 would wait for ever with no finding)."""
    spec = _zoned_spec()
    seen = []
    scenario = scenario_from_data({"name": "nobody", "task": "zones", "steps": []})
    r = run_episode(spec, scenario, max_time=30,
                    on_step=lambda obs, tick, eng: seen.append(eng.state.blocked))
    assert not r.completed
    blocked = next(b for b in seen if b is not None)
    assert blocked == (("A1", "S1 approach", ("A2.zone",)),)


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_a_target_that_is_not_a_finite_point_counts_as_in_a_zone(bad):
    """Fail safe: NaN compares false, so a box test alone would let a NaN target through."""
    from reactask.core.types import Decision

    from reactask.core.model import Ctx

    eng = Engine(_zoned_spec())
    ctx = Ctx([(-0.3, -0.1, 0.3), (0.3, -0.1, 0.3)], None)
    for target, why in (((-0.1, bad, 0.02), "zone"), ((-0.1, 0.1, 0.02), "")):
        d = Decision("A1", Mode.AM, 1, None, False, target, False, "")
        out = eng._zoned(0, eng.state.robots[0], ctx, d)
        assert out.reason == why and out.waiting == bool(why)


# -- hand-over: the arm behind the hand, and the stop thresholds ------------------------------

def test_a_person_gives_back_what_the_robot_comes_for_and_nobody_is_touched(monkeypatch):
    """tests/scenarios/take-back.yaml: A1 closes on O2 in the still hand (the exception covers
    the forearm within HANDOVER_ARM of O2), the person lets go, the task completes with no
    unsafe contact. With the exception the hand alone, A1 stops 2 cm short of O2 for the
    forearm behind it, and the person waits: nothing completes."""
    import reactask.core.engine as E

    spec = find_task("stacking")
    sc = find_scenario("tests/scenarios/take-back.yaml")
    world = KinematicWorld(spec, sc)
    r = run_episode(spec, sc, world=world, max_time=60)
    assert r.success and r.metrics["unsafe_contacts"] == 0, r.failure
    assert "handed back" in [a for _, _, a in world.humans[0].log]
    monkeypatch.setattr(E, "HANDOVER_ARM", -1.0)
    r = run_episode(spec, sc, max_time=60)
    assert not r.completed


def test_a_press_its_partner_needs_is_not_left_for_a_hand_passing_by(monkeypatch):
    """tests/scenarios/pass-by-press.yaml: a hand carrying c1 past A1's finger on c3; no order
    violation, no unsafe contact. Packing draws 41 (a move-away) and 51 (a hold): a cut-point
    sees a hand by c3 and Ω_H^3 chooses leave; r̄^{42} holds and no palm is at the finger, so
    A1 stays in manipulate. Without the rule (every palm read as at the finger) each has one
    order violation. (The scenario was tuned so that its own cut-point came at the finger;
    since N27's faster settle the cut-points come at other moments of its way.)"""
    spec = find_task("packing")
    sc = find_scenario("tests/scenarios/pass-by-press.yaml")
    r = run_episode(spec, sc, max_time=45)
    assert r.metrics["order_violations"] == 0 and r.metrics["unsafe_contacts"] == 0
    for draw in (41, 51):
        spec, sc, ws = _draw("packing", draw)
        r = run_episode(spec, sc, max_time=120, seed=ws)
        assert r.success and r.metrics["order_violations"] == 0, (draw, r.failure)
    monkeypatch.setattr(Engine, "_palm_at", lambda self, point, ctx: True)
    for draw in (41, 51):
        spec, sc, ws = _draw("packing", draw)
        r = run_episode(spec, sc, max_time=120, seed=ws)
        assert r.metrics["order_violations"] == 1, draw


@given(st.floats(0.0, 0.25, exclude_min=True))
def test_no_protective_stop_or_its_end_is_above_the_hand_over_speed(contact_speed):
    """A robot stopped beside an object held out can always go on at the hand-over speed: the
    resume threshold is never above HANDOVER_SHARE × contact_speed, nor the stop threshold
    above half of it (with contact_speed 0.02 the old fixed 0.02 m/s stop forbade every
    hand-over)."""
    from reactask.core.ssm import HANDOVER_SHARE

    spec = find_task("stacking")
    spec = dataclasses.replace(spec, safety=dataclasses.replace(spec.safety,
                                                                contact_speed=contact_speed))
    eng = Engine(spec)
    floor = HANDOVER_SHARE * contact_speed
    assert eng._resume <= floor and eng._stop_below <= 0.5 * floor + 1e-12
    assert eng._resume <= 0.10 and eng._stop_below <= 0.02


# -- 7. a pull the pads do not let slip: the arm is dragged (Engine._dragged) -------------------

def _grip_spec():
    from reactask.core import ObjectSpec, RobotSpec, SubtaskSpec, TaskSpec

    return TaskSpec(name="grip", robots=(
        RobotSpec("A1", home=(0.0, -0.1, 0.3), base=(0.0, -0.3, 0.0), subtasks=(
            SubtaskSpec("B", target=(0.2, 0.2, 0.02)),)),
    ), objects=(ObjectSpec("B", (-0.2, 0.2, 0.02)),))


def _grip_cell():
    """The one-arm cell of :func:`_grip_spec` fed by name, A1 at home and B on the table for
    0.6 s: (engine, step(tcp, b, hand=None) -> Tick, home, B's place)."""
    eng = Engine(_grip_spec())
    t = [0.0]

    def step(tcp, b, hand=None):
        t[0] += 0.01
        pos = {"A1": tcp, "B": b}
        if hand is not None:
            pos["H"] = hand
        return eng.step(eng.observation(t[0], pos, humans=None if hand else {"H": "absent"}))

    home, b0 = (0.0, -0.1, 0.3), (-0.2, 0.2, 0.02)
    for _ in range(60):
        step(home, b0)
    return eng, step, home, b0


def _hand_on_held_block(drift: float = 0.0, drag: float = 0.001, ticks: int = 12):
    """A1 grasps B and lifts it; B sits ``drift`` (m, along x) further out in the pads than
    where they closed (pads centring it) while no hand is near; a still hand takes hold of B
    beside it; after 0.2 s hand, B and the TCP move together ``drag`` m a tick (the arm gives
    way). Returns the decisions of the drag ticks and the engine."""
    eng, step, home, b0 = _grip_cell()
    for _ in range(30):  # at the grasp point: manipulate, the gripper closes
        tick = step(b0, b0)
    assert tick.decisions[0].grip and eng.state.robots[0].holding is not None
    up = (b0[0], b0[1], 0.1)
    for n in range(1, 21):  # lifted, B settling ``drift`` off in the pads
        step(up, (up[0] + drift * n / 20, up[1], up[2]))
    b = (up[0] + drift, up[1], up[2])
    hand = (b[0], b[1] + 0.05, b[2])  # the palm beside B, within tolerances.contact
    for _ in range(20):
        tick = step(up, b, hand)
    before = tick.decisions[0]
    out = []
    for n in range(1, ticks + 1):
        d = (drag * n, 0.0, 0.0)
        out.append(step(*(tuple(p[i] + d[i] for i in range(3)) for p in (up, b, hand))
                        ).decisions[0])
    return before, out, eng


def test_a_hand_that_drags_the_arm_by_a_held_block_makes_it_let_go():
    """The pads hold, so the block does not slip: the TCP itself has been moved YIELD_SLIP
    (4 mm) from where it stood still, and the gripper yields (opens, reason "yield" or the
    person's HM), once the hand holds the block."""
    before, out, eng = _hand_on_held_block()
    assert before.grip  # (in HM: the hand has only just come)
    opened = [n for n, d in enumerate(out, 1) if not d.grip]
    assert opened and 4 <= opened[0] <= 6  # 4-6 mm of drag
    assert eng.state.robots[0].yielded is not None


def test_a_dragged_arm_is_not_seen_without_the_rule_mutant(monkeypatch):
    monkeypatch.setattr(Engine, "_dragged", lambda self, rs, ctx, x, t: False)
    _, out, _ = _hand_on_held_block()
    assert all(d.grip for d in out)  # dragged 12 mm, still gripping: a tug


def test_a_block_the_pads_centred_before_a_hand_came_is_not_a_pull():
    """B sits 5 mm off where the pads closed (more than YIELD_SLIP) before any hand came: the
    slip is measured from how it sat when the hand came, so a still hand on it is no pull."""
    before, out, _ = _hand_on_held_block(drift=0.005, drag=0.0)
    assert before.grip and all(d.grip for d in out)


def test_a_centred_block_reads_as_a_pull_without_the_re_anchoring_mutant(monkeypatch):
    def forget_only(rs, ctx, x):
        rs.rest_at = rs.rest_track = None

    monkeypatch.setattr(Engine, "_unhanded", staticmethod(forget_only))
    before, out, _ = _hand_on_held_block(drift=0.005, drag=0.0)
    assert not before.grip or not all(d.grip for d in out)


def test_an_arm_that_drifts_under_a_still_hand_is_not_pulled():
    """Fail safe: the TCP and B drift 1 mm a tick (a servo, a late pose) while the hand beside B
    stays still: no pull, the gripper keeps B (opening would drop it, 8 cm up, from a hand that
    only touches it). Without the hand's part of the rule it opened at 4 mm."""
    eng, step, home, b0 = _grip_cell()
    for _ in range(30):
        step(b0, b0)
    up = (b0[0], b0[1], 0.1)
    for _ in range(20):
        step(up, up)
    hand = (up[0], up[1] + 0.05, up[2])
    for _ in range(20):
        step(up, up, hand)
    for n in range(1, 13):
        p = (up[0] + 0.001 * n, up[1], up[2])
        assert step(p, p, hand).decisions[0].grip, n



# -- what the faster settle showed (paper-notes N28) ------------------------------------------

def _draw(task: str, episode: int, seed: int = 0):
    """(spec, scenario, world seed) of a kinematic Monte-Carlo draw."""
    from reactask.eval.interventions import draw_intervention
    from reactask.eval.montecarlo import episode_seed

    spec = find_task(task)
    rng, world_seed = episode_seed(seed, episode)
    kind, data = draw_intervention(spec, rng)
    return spec, scenario_from_data(dict(data, name=f"mc-{seed}-{episode}-{kind}")), world_seed


def _carry_cuts(a2_subtask: int):
    """An assembly engine with both arms resumed at cut-points: A1 at S5's manipulate (the bar to
    the frame), ranked after A2's at ``a2_subtask``'s manipulate; and the context of the bar
    lifted between them. Returns (engine, ctx)."""
    from reactask.core.engine import Cut
    from reactask.core.model import Ctx

    spec = find_task("assembly")
    eng = Engine(spec)
    bar = (0.0, 0.10, 0.06)
    poses = {"A1": (bar[0] - 0.16, bar[1], bar[2]), "A2": (bar[0] + 0.16, bar[1], bar[2]),
             "bar": bar, "YL": (bar[0] - 0.03, bar[1], bar[2] + 0.0065),
             "YR": (bar[0] + 0.03, bar[1], bar[2] + 0.0065)}
    obs = eng.observation(20.0, poses)
    a1, a2 = eng.state.robots
    for rs, i, rank in ((a1, 5, 19.17), (a2, a2_subtask, 17.89)):
        rs.mode, rs.started, rs.between, rs.idle = Mode.AM, True, False, False
        rs.i, rs.j, rs.waiting, rs.grip = i, 2, False, True
        rs.completed = {1, 2, 3, 4} if rs is a1 else {1, 2}
        rs.cut = Cut(rank, i, 2)
    E = [eng.model.robots[k].subtasks[rs.i - 1].engage_key for k, rs in enumerate((a1, a2))]
    return eng, Ctx(obs.positions.tolist(), None, E)


def test_carriers_do_not_wait_for_each_others_cut_point():
    """Paper-notes N28, rule 1 (case A-(b) before it): two arms resumed at the manipulate of
    one carry. A1's cut-point came second, but it does not wait for A2's ("cut-point-order"):
    it would hold its end still while A2 moved off with the other. A2 at another object's
    manipulate (its push of YR): A1 waits, as N11 has it."""
    eng, ctx = _carry_cuts(3)
    cr, rs = eng.model.robots[0], eng.state.robots[0]
    assert eng._progress(0, cr, rs, ctx, 20.0).reason != "cut-point-order"
    eng, ctx = _carry_cuts(2)
    cr, rs = eng.model.robots[0], eng.state.robots[0]
    assert eng._progress(0, cr, rs, ctx, 20.0).reason == "cut-point-order"


def test_carriers_do_not_wait_for_each_others_cut_point_mutant(monkeypatch):
    """The rule removed: A1 waits for A2's cut-point at their common carry."""
    monkeypatch.setattr(Engine, "_carried_together", lambda self, m, oc, obj: False)
    eng, ctx = _carry_cuts(3)
    cr, rs = eng.model.robots[0], eng.state.robots[0]
    assert eng._progress(0, cr, rs, ctx, 20.0).reason == "cut-point-order"


def test_nobody_in_the_cell_an_unsupported_load_is_set_down_then_let_go():
    """Assembly draw 69: a person moves YR off the bar during the two arms' carry; the cut
    points send A2 back to place YR and A1 must give up the bar it holds up. Nobody in the
    cell: A1 sets the bar down ("set-down") and the task completes, with no release in mid-air."""
    spec, sc, ws = _draw("assembly", 69)
    reasons = set()
    r = run_episode(spec, sc, max_time=120, seed=ws,
                    on_step=lambda o, t, e: reasons.update(d.reason for d in t.decisions))
    assert r.success, r.failure
    assert "set-down" in reasons and r.metrics["midair_releases"] == 0


def test_set_down_removed_leaves_the_bar_held_up_mutant(monkeypatch):
    """The same draw without the set-down: A1 holds the bar up for ever ("unsupported")."""
    from reactask.core.support import SupportModel

    monkeypatch.setattr(SupportModel, "drop", lambda self, o, ctx: None)
    spec, sc, ws = _draw("assembly", 69)
    r = run_episode(spec, sc, max_time=120, seed=ws)
    assert not r.completed


def test_a_person_in_the_cell_keeps_an_unsupported_load_held(monkeypatch):
    """The set-down is for an empty cell only: beside a person the robot holds an object it may
    not let go of still (tests/scenarios/still-beside.yaml, the hand where it should not be as
    in the test above: "unsupported", never "set-down", while the person is there)."""
    monkeypatch.setattr(ScriptedHuman, "_robot_bodies", lambda self, skip: [])
    reasons = set()
    run_episode(find_task("stacking"), find_scenario("tests/scenarios/still-beside.yaml"),
                max_time=60,
                on_step=lambda o, t, e: reasons.update(
                    d.reason for d in t.decisions if any(v.presence.value != "absent"
                                                         for v in e.human_views())))
    assert "unsupported" in reasons and "set-down" not in reasons


def test_a_hand_on_an_object_at_rest_is_no_hand_over():
    """Assembly draw 24: the person rests a hand on the bar where A1 comes to hold it. The
    hand-over exception is for an object held out (off every support): A1 makes a protective
    stop above the hand and touches nobody."""
    spec, sc, ws = _draw("assembly", 24)
    r = run_episode(spec, sc, max_time=120, seed=ws)
    assert r.success, r.failure
    assert r.metrics["unsafe_contacts"] == 0


def test_a_hand_on_an_object_at_rest_is_no_hand_over_mutant(monkeypatch):
    """The exception for any object a hand is on (the rule removed): A1 comes down onto the
    hand on the bar at the contact speed, an unsafe contact."""
    monkeypatch.setattr(Engine, "_held_out", lambda self, o, ctx: True)
    spec, sc, ws = _draw("assembly", 24)
    r = run_episode(spec, sc, max_time=120, seed=ws)
    assert r.metrics["unsafe_contacts"] >= 1


def _cut_points(spec, sc, ws):
    cuts: list = []
    r = run_episode(spec, sc, max_time=120, seed=ws, on_step=lambda o, t, e: cuts.extend(
        (s.agent, s.cut_subtask, s.cut_phase) for s in t.switches if s.reason == "cut-point"))
    return r, cuts


def test_a_grasp_at_its_target_is_not_left_while_its_hold_is_needed():
    """Packing draw 78: a person takes c1 where A1 holds it at its target for A2's fix, puts it
    back and lets go. A1's cut-point keeps the hold (S1's manipulate, not its leave, paper-notes
    N28 item 4): no order violation, and A1 does not move off beside the hand."""
    r, cuts = _cut_points(*_draw("packing", 78))
    assert r.success, r.failure
    assert ("A1", 1, 2) in cuts and ("A1", 1, 3) not in cuts


def test_a_grasp_at_its_target_left_for_a_hand_beside_it_mutant(monkeypatch):
    """Without the grasp's case of Engine._leave_forbidden, the draw's leave begins while
    r̄^{12} holds (the order violation of 2026-12-20), 3 cm from the person's hand."""
    real = Engine._leave_forbidden
    monkeypatch.setattr(Engine, "_leave_forbidden", lambda self, rs, st, ctx, far:
                        False if st.grasps else real(self, rs, st, ctx, far))
    r, cuts = _cut_points(*_draw("packing", 78))
    assert ("A1", 1, 3) in cuts
    assert any(h["kind"] == "order_violation" and h["robot"] == "A1" for h in r.hazards)
