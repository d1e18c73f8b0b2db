"""People who react like people (issue 11, item 2): what they see, after a reaction time, with
bell-shaped reaches; patience when nobody comes; and the SSM baseline that watches them."""

import math

import numpy as np
import pytest

from reactask.core.engine import SSM_BODY, Engine, EngineOptions
from reactask.core.ssm import protective_separation
from reactask.core.types import Mode, Observation, Presence
from reactask.eval.interventions import draw_intervention
from reactask.eval.methods import engine_for
from reactask.eval.runner import run_episode
from reactask.specs import find_task
from reactask.specs.scenario import scenario_from_data
from reactask.worlds.human import RobotSeen, ScriptedHuman, minimum_jerk


def test_minimum_jerk_profile_hand_worked():
    # s(τ) = 10τ³ − 15τ⁴ + 6τ⁵: s(0) = 0, s(1/2) = 10/8 − 15/16 + 6/32 = 0.5, s(1) = 1; the
    # speed s'(τ) = 30τ² − 60τ³ + 30τ⁴ peaks at τ = 1/2 with 30/4 − 60/8 + 30/16 = 1.875
    assert minimum_jerk(0.0) == 0.0 and minimum_jerk(1.0) == pytest.approx(1.0)
    assert minimum_jerk(0.5) == pytest.approx(0.5)
    h = 1e-6
    assert (minimum_jerk(0.5 + h) - minimum_jerk(0.5 - h)) / (2 * h) == pytest.approx(1.875)
    assert minimum_jerk(-1.0) == 0.0 and minimum_jerk(2.0) == pytest.approx(1.0)


def _person(steps, motion="constant", speed=0.4):
    spec = find_task("stacking")
    sc = scenario_from_data({"name": "p", "task": "stacking", "motion": motion,
                             "speed": speed, "steps": steps})
    return spec, ScriptedHuman(spec, spec.humans[0], sc)


def _objects(spec):
    return {o.name: list(o.position) if o.present else None for o in spec.objects}


def test_a_minimum_jerk_reach_is_bell_shaped_and_peaks_at_its_speed():
    spec, h = _person([{"actions": ["enter", {"move": [0.0, 0.2, 0.1]}]}],
                      motion="minimum_jerk", speed=1.0)
    objs = _objects(spec)
    speeds, t = [], 0.0
    while not h.done and len(speeds) < 400 and h.k < 1:
        h.step(t, 0.01, (), objs)
        speeds.append(h.speed)
        t += 0.01
    speeds = [v for v in speeds if v > 0]
    assert max(speeds) == pytest.approx(1.0, rel=0.02)
    k = speeds.index(max(speeds))
    assert speeds[0] < 0.1 and speeds[-1] < 0.1  # slow at both ends ...
    assert 0.35 < k / len(speeds) < 0.65  # ... fastest in the middle
    assert h.pos == pytest.approx([0.0, 0.2, 0.1])


def test_a_person_reacts_to_what_they_see_after_their_reaction_time():
    steps = [{"actions": ["enter", {"move": "O1"}, {"grasp": "O1"}]},
             {"when": {"sees": {"gripper_on": "O1"}, "reaction": 0.3},
              "actions": ["release", "exit"]}]
    spec, h = _person(steps)
    objs = _objects(spec)
    o1 = objs["O1"]
    far = RobotSeen("A1", (0.0, -0.12, 0.3), True, 0.0, None)
    on = RobotSeen("A1", tuple(o1), True, 0.0, None)
    t = 0.0
    for _ in range(200):  # reach O1 and take it; the gripper is far: nothing to react to
        h.step(t, 0.01, (), objs, [far])
        t += 0.01
    assert h.held is not None and h.held[0] == "O1"
    seen_at = t
    while h.held is not None and t < seen_at + 2:
        h.step(t, 0.01, (), objs, [on])
        t += 0.01
    assert t - seen_at == pytest.approx(0.3 + 0.01, abs=0.011)
    # an open gripper at the object is not "on" it; a world that shows nothing never triggers
    spec, h2 = _person(steps)
    objs2, t = _objects(spec), 0.0
    for _ in range(200):
        h2.step(t, 0.01, (), objs2, [far])
        t += 0.01
    for _ in range(200):
        h2.step(t, 0.01, (), objs2, [on._replace(closed=False)])
        t += 0.01
    assert h2.held is not None
    for _ in range(100):
        h2.step(t, 0.01, (), objs2, None)
        t += 0.01
    assert h2.held is not None


def test_patience_runs_out_and_the_person_does_what_a_person_then_does():
    steps = [{"actions": ["enter", {"move": "O1"}, {"grasp": "O1"}]},
             {"when": {"sees": {"gripper_on": "O1"}}, "actions": ["release", "exit"],
              "patience": 1.0, "otherwise": [{"move": "A1.1.target"}, "release", "exit"]}]
    spec, h = _person(steps)
    objs, t = _objects(spec), 0.0
    while not h.done and t < 20:
        h.step(t, 0.01, (), objs, [])
        if h.held is not None:
            o, off = h.held
            objs[o] = [h.pos[i] + off[i] for i in range(3)]
        t += 0.01
    assert h.done
    assert any(a == "patience" for _, _, a in h.log)
    tgt = find_task("stacking").robots[0].subtasks[0].target
    assert math.dist(objs["O1"], tgt) < 0.01


def test_stop_on_human_completes_a_hand_over_with_a_patient_person():
    """The deadlock of the old scripts (the person waits for a robot stopped by definition) is
    gone: the person's patience runs out, they put the object at its target and leave."""
    spec = find_task("stacking")
    for s in range(100):
        kind, data = draw_intervention(spec, np.random.default_rng([7, s]), kind="hand_over")
        break
    sc = scenario_from_data(dict(data, name="ho"))
    r = run_episode(spec, sc, engine=engine_for(spec, "stop_on_human"), max_time=120)
    assert r.completed, r.failure
    m = run_episode(spec, sc, engine=engine_for(spec, "method"), max_time=120)
    assert m.completed and m.sim_time < r.sim_time  # slowly


# -- the ssm baseline -----------------------------------------------------------------------


def _obs(engine, t, hand, presence=Presence.TRACKED):
    m = engine.model
    pos = np.full((len(m.entities), 3), np.nan)
    valid = np.ones(len(m.entities), dtype=bool)
    spec = engine.spec
    for k, r in enumerate(spec.robots):
        pos[k] = r.home
    for idx, o in zip(m.object_idx, spec.objects):
        if o.present:
            pos[idx] = o.position
        else:
            valid[idx] = False
    for idx in m.human_idx:
        if hand is None:
            valid[idx] = False
        else:
            pos[idx] = hand
    return Observation(time=t, positions=pos, valid=valid,
                       humans=(presence,) * len(m.human_idx))


def _run(engine, hand, ticks=80, t0=0.0, presence=Presence.TRACKED):
    d = None
    for n in range(ticks):
        d = engine.step(_obs(engine, round(t0 + (n + 1) * 0.01, 6), hand, presence))
    return d


def test_ssm_stops_a_robot_for_a_still_hand_within_the_protective_distance_only():
    spec = find_task("stacking")
    home = spec.robots[0].home
    base = spec.robots[0].base
    # S_p at the robot's speed for a still, tracked hand (the measurement floor): 0.1 m/s
    s_p = protective_separation(spec.safety.human_speed_floor, spec.robots[0].speed, spec.safety)
    # a hand straight above home, farther than S_p + the bodies' allowance: no stop
    far = (home[0], home[1], home[2] + SSM_BODY + s_p + 0.1)
    e = Engine(spec, EngineOptions(trigger="ssm", cut_points=False, separation=False))
    d = _run(e, far)
    assert d.decisions[0].mode is Mode.AM
    near = (home[0], home[1], home[2] + SSM_BODY + s_p - 0.02)
    d = _run(e, near, t0=0.8)
    assert d.decisions[0].mode is Mode.HM and d.decisions[0].reason == "separation"
    # just past S_p is not enough to start again (hysteresis), well past it is
    d = _run(e, (home[0], home[1], home[2] + SSM_BODY + s_p + 0.02), t0=1.6)
    assert d.decisions[0].mode is Mode.HM
    d = _run(e, far, t0=2.4)
    assert d.decisions[0].mode is Mode.AM
    assert base is not None


def test_ssm_stops_every_robot_for_an_unknown_person_and_the_method_does_not_for_a_still_one():
    spec = find_task("stacking")
    e = Engine(spec, EngineOptions(trigger="ssm", cut_points=False, separation=False))
    _run(e, (0.0, 0.8, 0.3))
    d = _run(e, (0.0, 0.8, 0.3), t0=0.8, presence=Presence.UNKNOWN)
    assert all(x.mode is Mode.HM for x in d.decisions)
    home = spec.robots[0].home
    # within the baseline's S_p beside the arm, on the side it moves away from (to O1): ssm
    # stops; the method, whose limit is the speed toward the person (N22), goes on
    still = (home[0] + 0.12, home[1] - 0.06, home[2])
    m = Engine(spec)
    assert _run(m, still).decisions[0].mode is Mode.AM
    s = Engine(spec, EngineOptions(trigger="ssm", cut_points=False, separation=False))
    assert _run(s, still).decisions[0].mode is Mode.HM


def test_the_ssm_tests_fail_without_the_rule(monkeypatch):
    """Mutation check: an ssm trigger that never stops fails the test above."""
    monkeypatch.setattr(Engine, "_ssm_step", lambda self, P, unknown: None)
    with pytest.raises(AssertionError):
        test_ssm_stops_a_robot_for_a_still_hand_within_the_protective_distance_only()


# -- keeping out of the way of the robots a person sees (issue 12) ------------------------------

def _gap(h, robots):
    from reactask.worlds.bodies import arm_body

    bodies = [(arm_body(h._bases[r.name], r.tcp), False) for r in robots]
    return h._clearance(h.pos, bodies)


def test_a_reach_waits_clear_of_a_robot_in_its_way_and_goes_on_when_it_has_gone():
    """O2 (-0.12, 0.22) with A1's stopped gripper 8 cm above its side toward the person: the
    hand never comes within CLEAR of the arm on its way (FINAL_CLEAR at the end), backs off and
    waits still; once the arm has gone it takes O2. Without the rule it runs into the gripper."""
    from reactask.worlds import human

    steps = [{"actions": ["enter", {"move": "O2"}, {"grasp": "O2"}, "exit"]}]
    spec, h = _person(steps)
    objs = _objects(spec)
    inway = [RobotSeen("A1", (-0.12, 0.30, 0.06), False, 0.0, None)]
    gone = [RobotSeen("A1", (0.0, -0.12, 0.3), False, 0.0, None)]
    t, gaps, still = 0.0, [], 0
    while t < 6.0:
        before = list(h.pos)
        h.step(t, 0.01, (), objs, inway)
        t += 0.01
        if h.inside:
            gaps.append(_gap(h, inway))
            still += before == h.pos
    assert h.held is None and min(gaps) >= human.FINAL_CLEAR and still > 300
    while h.held is None and t < 12.0:
        h.step(t, 0.01, (), objs, gone)
        t += 0.01
    assert h.held is not None and h.held[0] == "O2"
    # the rule removed: the same reach touches the gripper
    spec, h = _person(steps)
    h._robot_bodies = lambda skip: []
    objs = _objects(spec)
    t, gaps = 0.0, []
    while t < 6.0 and h.held is None:
        h.step(t, 0.01, (), objs, inway)
        t += 0.01
        gaps.append(_gap(h, inway))
    assert min(gaps) <= 0.005


def test_a_reach_for_an_object_a_robot_keeps_in_the_way_is_given_up():
    from reactask.worlds import human

    steps = [{"actions": ["enter", {"move": "O2"}, {"grasp": "O2"}, {"wait": 1.0}, "exit"]}]
    spec, h = _person(steps)
    objs = _objects(spec)
    inway = [RobotSeen("A1", (-0.12, 0.30, 0.06), False, 0.0, None)]
    t = 0.0
    while not h.done and t < 20.0:
        h.step(t, 0.01, (), objs, inway)
        t += 0.01
    assert h.done and ("gave up" in [a for _, _, a in h.log])
    gave = next(tt for tt, _, a in h.log if a == "gave up")
    assert gave >= human.GIVE_UP
    assert objs["O2"] == list(next(o for o in spec.objects if o.name == "O2").position)


def test_a_person_takes_an_object_out_of_the_gripper_that_holds_it():
    """A take-over: the hand goes to the gripper holding the object (the one exception)."""
    steps = [{"actions": ["enter", {"move": "O2"}, {"grasp": "O2"}]}]
    spec, h = _person(steps)
    objs = _objects(spec)
    o2 = objs["O2"]
    holding = [RobotSeen("A1", tuple(o2), True, 0.0, "O2")]
    t = 0.0
    while h.held is None and t < 5.0:
        h.step(t, 0.01, (), objs, holding)
        t += 0.01
    assert h.held is not None and h.held[0] == "O2" and t < 3.0


def _carry(seen, steps, until=20.0):
    """Run a person carrying O2 beside the still robots ``seen``; (person, objects, gaps)."""
    spec, h = _person(steps)
    objs = _objects(spec)
    t, gaps = 0.0, []
    while not h.done and t < until:
        h.step(t, 0.01, (), objs, seen(h, objs) if callable(seen) else seen)
        t += 0.01
        if h.held is not None:  # as a world carries it
            objs[h.held[0]] = [h.pos[i] + h.held[1][i] for i in range(3)]
        if h.inside:
            gaps.append(_gap(h, seen(h, objs) if callable(seen) else seen))
    return h, objs, gaps


def test_a_carry_blocked_by_a_still_arm_goes_the_rest_of_its_way_never_through_the_arm():
    """O2 carried by way of (0.0, 0.10, 0.03), under A1's stopped gripper: the person
    waits, and after GIVE_UP drops that way point for the next one ("way round") and puts O2
    down at the last; no part of the person comes within FINAL_CLEAR of the arm. (The model
    before: after GIVE_UP a carry went on through the arm, 0.4 m/s into a still wrist.)"""
    from reactask.worlds import human

    steps = [{"actions": ["enter", {"move": "O2"}, {"grasp": "O2"},
                          {"move": [0.0, 0.10, 0.03]}, {"move": [-0.25, 0.35, 0.06]},
                          {"move": [-0.25, 0.35, 0.02]}, "release", "exit"]}]
    # (closed: an open gripper this near O2 would be one coming to take it, a hand-over)
    inway = [RobotSeen("A1", (0.0, 0.17, 0.05), True, 0.0, None)]
    h, objs, gaps = _carry(inway, steps, until=30.0)
    acts = [a for _, _, a in h.log]
    assert h.done and "way round" in acts, acts
    assert min(gaps) >= human.FINAL_CLEAR
    assert objs["O2"] == pytest.approx([-0.25, 0.35, 0.02], abs=0.005)


def test_a_carry_whose_last_way_point_stays_blocked_waits_and_never_pushes():
    """The same arm at the place O2 goes: nothing to drop, so the person keeps waiting (a stuck
    episode, measured as one), clear of the arm, and never lets O2 go in mid-air."""
    from reactask.worlds import human

    steps = [{"actions": ["enter", {"move": "O2"}, {"grasp": "O2"},
                          {"move": [0.0, 0.10, 0.03]}, "release", "exit"]}]
    inway = [RobotSeen("A1", (0.0, 0.17, 0.05), True, 0.0, None)]
    h, objs, gaps = _carry(inway, steps, until=25.0)
    assert not h.done and h.held is not None
    assert min(gaps) >= human.FINAL_CLEAR


def test_a_person_lets_go_of_what_a_gripper_closes_on_while_they_wait():
    """Carrying O2 with A1's gripper in the way: once that gripper has closed around O2 (a
    robot that wants it back, or one that will not let go of it), the person lets go ("handed
    back") and goes on to the step's exit; a closed finger that only presses on O2 is not
    taking it."""
    steps = [{"actions": ["enter", {"move": "O2"}, {"grasp": "O2"},
                          {"move": [0.0, 0.10, 0.03]}, "release", "exit"]}]

    def seen(grasping):
        def at(h, objs):
            o = objs["O2"]
            if h.held is None or not h._waiting:
                return [RobotSeen("A1", (0.0, 0.17, 0.05), True, 0.0, None)]
            return [RobotSeen("A1", tuple(o), True, 0.0, "O2", grasping)]
        return at

    h, objs, _ = _carry(seen(True), steps, until=10.0)
    acts = [a for _, _, a in h.log]
    assert "handed back" in acts and h.done and h.held is None
    h, objs, _ = _carry(seen(False), steps, until=10.0)
    assert "handed back" not in [a for _, _, a in h.log] and h.held is not None


def test_a_gripper_that_holds_another_object_beside_the_carried_one_is_not_taking_it():
    """Only a gripper closed around *this* object takes it back: a robot that grasps its own
    object next to the one the person carries (c1 is 24 cm long in packing: every gripper
    within 14 cm of its centre is "on" it by the sight's measure) must not make them let go of
    theirs in mid-air (Monte-Carlo draw 92 of packing)."""
    steps = [{"actions": ["enter", {"move": "O2"}, {"grasp": "O2"},
                          {"move": [0.0, 0.10, 0.03]}, "release", "exit"]}]

    def at(h, objs):
        o = objs["O2"]
        if h.held is None or not h._waiting:
            return [RobotSeen("A1", (0.0, 0.17, 0.05), True, 0.0, None)]
        return [RobotSeen("A1", tuple(o), True, 0.0, "O1", True)]

    h, _, _ = _carry(at, steps, until=10.0)
    assert "handed back" not in [a for _, _, a in h.log] and h.held is not None


def _trace(steps, motion="minimum_jerk", speed=1.0, until=20.0):
    """The palm's path of a person running ``steps`` with no robot in view."""
    spec, h = _person(steps, motion=motion, speed=speed)
    objs = _objects(spec)
    t, path = 0.0, []
    while not h.done and t < until:
        h.step(t, 0.01, (), objs, [])
        t += 0.01
        if h.held is not None:
            objs[h.held[0]] = [h.pos[i] + h.held[1][i] for i in range(3)]
        path.append((round(t, 2), tuple(h.pos), h.held is not None))
    return h, objs, path


def test_a_person_sets_what_goes_to_a_target_down_from_above():
    """O3 carried to where A1's S3 puts it (A1.3.target, then released): the palm goes over the
    point first (PLACE_ABOVE higher) and comes straight down the last PLACE_ABOVE; a point of
    the script's own is followed as written (A-(c) slides a block along the bar)."""
    from reactask.worlds import human

    steps = [{"actions": ["enter", {"move": "O3"}, {"grasp": "O3"}, {"move": "A1.3.target"},
                          "release", "exit"]}]
    h, objs, path = _trace(steps)
    spec = find_task("stacking")
    target = spec.robots[0].subtasks[2].target
    assert objs["O3"] == pytest.approx(list(target), abs=0.002)
    held = [p for _, p, holding in path if holding]
    low = _last_descent(held, human.PLACE_ABOVE)
    # below the over point, the hand is above the point it lets go at (within 2 mm)
    assert low and all(math.hypot(p[0] - held[-1][0], p[1] - held[-1][1]) < 0.002 for p in low)
    # the same carry to the point as a list goes straight there
    pt = [list(target)]
    steps = [{"actions": ["enter", {"move": "O3"}, {"grasp": "O3"}, {"move": pt[0]},
                          "release", "exit"]}]
    _, _, path = _trace(steps)
    held = [p for _, p, holding in path if holding]
    assert max(p[2] for p in held) < held[-1][2] + human.PLACE_ABOVE - 0.005  # never over it


def _last_descent(held, above):
    """The carry's points after it was last ``above`` (less 5 mm) over where it let go."""
    top = held[-1][2] + above - 0.005
    last = max(i for i, p in enumerate(held) if p[2] >= top)
    return held[last + 1:]


def test_no_reach_is_shorter_than_a_persons_shortest_movement():
    """A 4 mm reach at 1 m/s takes MIN_MOVE_TIME (0.2 s), not one tick."""
    from reactask.worlds import human

    spec = find_task("stacking")
    o1 = list(spec.objects[0].position)
    start = [o1[0], o1[1], o1[2] + 0.1]
    steps = [{"actions": ["enter", {"move": start}, {"move": [start[0], start[1],
                                                                start[2] + 0.004]}]}]
    h, _, path = _trace(steps)
    began = [t for t, _, a in h.log if a == "move"][-1]
    moving = [t for (t, p, _), (_, q, _) in zip(path, path[1:]) if t > began and p != q]
    assert human.MIN_MOVE_TIME == 0.2 and len(moving) >= 19  # 0.2 s of 10 ms ticks


def test_a_person_hands_back_only_after_seeing_the_gripper_keep_it():
    """A gripper closed on what the person carries while they wait: they let go after
    HANDBACK_REACTION (0.4 s), not at once (a gripper about to yield would open as they let go:
    the object fell)."""
    from reactask.worlds import human

    steps = [{"actions": ["enter", {"move": "O2"}, {"grasp": "O2"},
                          {"move": [0.0, 0.10, 0.03]}, "release", "exit"]}]
    first = []

    def seen(h, objs):
        o = objs["O2"]
        if h.held is None or not h._waiting:
            return [RobotSeen("A1", (0.0, 0.17, 0.05), True, 0.0, None)]
        first.append(len(first))
        return [RobotSeen("A1", tuple(o), True, 0.0, "O2", True)]

    h, _, _ = _carry(seen, steps, until=10.0)
    back = [t for t, _, a in h.log if a == "handed back"]
    assert human.HANDBACK_REACTION == 0.4 and back and len(first) >= 40  # 0.4 s of ticks
