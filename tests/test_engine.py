"""The engine tick by tick on small hand-built tasks: phases, waits, fail-safe, trigger, cuts."""

import math

import numpy as np
import pytest

from reactask.core import (CollabTerm, Engine, HumanSpec, Mode, ObjectSpec, ObservationError,
                           Phase, RobotSpec, SubtaskSpec, TaskSpec)

HOME1, HOME2 = (0.0, -0.2, 0.3), (0.4, -0.2, 0.3)


def one_robot(**robot_kw) -> TaskSpec:
    return TaskSpec(
        name="tiny",
        robots=(RobotSpec("A1", home=HOME1, subtasks=(
            SubtaskSpec("B", target=(0.2, 0.0, 0.02)),
            SubtaskSpec("C", target=(0.2, 0.1, 0.02)),
        ), **robot_kw),),
        objects=(ObjectSpec("B", (0.0, 0.2, 0.02)), ObjectSpec("C", (0.1, 0.2, 0.02)),
                 ObjectSpec("D", (0.3, 0.2, 0.02), present=False)),
        humans=(HumanSpec("H"),),
    )


def two_robots(a2_manipulate: str | None = None, a2_start: str | None = None) -> TaskSpec:
    return TaskSpec(
        name="duo",
        robots=(
            RobotSpec("A1", home=HOME1, subtasks=(SubtaskSpec("C", target=(0.2, 0.1, 0.02)),)),
            RobotSpec("A2", home=HOME2, subtasks=(
                SubtaskSpec("B", target=(0.0, 0.2, 0.02), pattern="fix",
                            manipulate=CollabTerm(a2_manipulate, until=True)
                            if a2_manipulate else None),),
                start=CollabTerm(a2_start, until=True) if a2_start else None),
        ),
        objects=(ObjectSpec("B", (0.0, 0.2, 0.02)), ObjectSpec("C", (0.1, 0.2, 0.02))),
    )


class Driver:
    """Feeds observations by name, keeping the last pose of everything."""

    def __init__(self, spec: TaskSpec, **poses):
        self.engine = Engine(spec)
        self.poses = {r.name: r.home for r in spec.robots}
        self.poses.update({o.name: o.position for o in spec.objects if o.present})
        self.poses.update(poses)
        self.humans = {}
        # Every robot starts stopped until the person has been reported absent for
        # trigger.absent_hold: the tests start once that is over.
        self.t = -round(spec.trigger.absent_hold + 0.05, 6)
        while self.t < -0.005:
            self.tick()
        assert all(d.mode is Mode.AM for d in self.tick(dt=0.005).decisions)
        self.t = 0.0

    def tick(self, dt=0.01, **changes):
        self.t = round(self.t + dt, 6)
        for k, v in changes.items():
            if v is None:
                self.poses.pop(k, None)
            else:
                self.poses[k] = v
        humans = dict(self.humans)
        for h in self.engine.model.human_names:  # no pose, no word: the person is away
            if h not in self.poses:
                humans.setdefault(h, "absent")
        obs = self.engine.observation(self.t, self.poses, humans=humans)
        return self.engine.step(obs)

    def d(self, tick, agent="A1"):
        return next(d for d in tick.decisions if d.agent == agent)


def test_automatic_mode_approach_manipulate_leave_then_next_subtask():
    drv = Driver(one_robot())
    d = drv.d(drv.tick())
    assert (d.mode, d.subtask, d.phase, d.grip) == (Mode.AM, 1, Phase.APPROACH, False)
    assert d.target == (0.0, 0.2, 0.02)
    # at the object (within tolerances.engage = 1 cm): manipulate, gripper closed, aim = target
    d = drv.d(drv.tick(A1=(0.0, 0.205, 0.02)))
    assert (d.subtask, d.phase, d.grip, d.waiting) == (1, Phase.MANIPULATE, True, False)
    # the object is driven to its target: aim = x + (o* - o)
    assert d.target == pytest.approx((0.2, 0.005, 0.02))
    d = drv.d(drv.tick(A1=(0.2, 0.005, 0.02), B=(0.2, 0.0, 0.02)))
    assert (d.subtask, d.phase, d.grip, d.target) == (1, Phase.LEAVE, False, HOME1)
    assert drv.engine.monitor("A1") == (0, 0, 1, 0, 0, 0)
    # home: S1 is complete and S2's approach starts in the same tick (Eq. 7's gate opens)
    d = drv.d(drv.tick(A1=HOME1))
    assert (d.subtask, d.phase) == (2, Phase.APPROACH)
    assert drv.engine.monitor("A1") == (0, 0, 0, 1, 0, 0)


def test_phases_already_satisfied_are_skipped_in_one_tick():
    # the robot already sits on B: approach is done, manipulate starts at once
    drv = Driver(one_robot(), A1=(0.0, 0.2, 0.02))
    d = drv.d(drv.tick())
    assert (d.subtask, d.phase) == (1, Phase.MANIPULATE)


def test_done_when_every_goal_is_met_and_an_added_object_extends_the_sequence():
    spec = TaskSpec(name="add", robots=(RobotSpec("A1", home=HOME1, subtasks=(
        SubtaskSpec("B", target=(0.0, 0.2, 0.02)),
        SubtaskSpec("D", target=(0.3, 0.0, 0.02)))),),
        objects=(ObjectSpec("B", (0.0, 0.2, 0.02)),
                 ObjectSpec("D", (0.3, 0.2, 0.02), present=False)))
    drv = Driver(spec)
    d = drv.d(drv.tick())
    assert (d.subtask, d.phase, d.reason) == (None, None, "done")
    d = drv.d(drv.tick(D=(0.3, 0.25, 0.02)))  # a person puts D on the table
    assert (d.subtask, d.phase) == (2, Phase.APPROACH)


def test_start_gate_and_collaboration_wait():
    spec = two_robots(a2_start="at_target(A1.1)",
                      a2_manipulate="at_target(A1.1) and far(A1, C)")
    drv = Driver(spec)
    t = drv.tick()
    a2 = drv.d(t, "A2")
    # r̄_2^{03} holds A2 before its first subtask (subtask 0, a wait)
    assert (a2.subtask, a2.phase, a2.waiting, a2.phase_label) == (0, Phase.LEAVE, True, "wait")
    t = drv.tick(C=(0.2, 0.1, 0.02), A1=(0.2, 0.1, 0.02))
    a2 = drv.d(t, "A2")
    assert (a2.subtask, a2.phase) == (1, Phase.APPROACH)
    # A2 at B: the fix is in place at once (r2 = 0) but r̄2 holds while A1 is still at C
    a2 = drv.d(drv.tick(A2=(0.0, 0.2, 0.02)), "A2")
    # (a manipulate held by r̄ is still the active phase: it is labelled "manipulate")
    assert (a2.phase, a2.waiting, a2.phase_label) == (Phase.MANIPULATE, True, "manipulate")
    a2 = drv.d(drv.tick(A1=HOME1), "A2")
    assert a2.phase is Phase.LEAVE


def check_unknown_nan_and_stale_human_poses_stop_the_robots(engine_cls=Engine):
    """From a still, tracked hand with the robot back in AM (so that a re-acquired hand, which
    counts as moving anyway, cannot be what stops it): unknown, NaN and stale each stop it.
    tests/test_failsafe_mutants.py runs this with each of those rules removed."""
    spec = one_robot()
    for setup in ("unknown", "nan", "stale"):
        drv = Driver(spec)
        drv.engine = engine_cls(spec)
        drv.t = -1.0
        for _ in range(100):  # the cell clear, then a hand that settles
            drv.tick(H=(0.5, 0.5, 0.3) if drv.t > -0.5 else None)
        d = drv.d(drv.tick(H=(0.5, 0.5, 0.3)))
        assert d.mode is Mode.AM, setup
        if setup == "unknown":
            drv.humans = {"H": "unknown"}
            tick = drv.tick()
        elif setup == "nan":
            tick = drv.tick(H=(math.nan, 0.5, 0.3))
        else:
            obs = drv.engine.observation(drv.t + 0.01, dict(drv.poses), stamps={"H": drv.t - 1})
            tick = drv.engine.step(obs)
        d = tick.decisions[0]
        assert (d.mode, d.reason) == (Mode.HM, "human-unknown"), setup
        assert d.target == HOME1  # holds where it stopped
        assert [s.to for s in tick.switches] == [Mode.HM]


def test_unknown_nan_and_stale_human_poses_stop_the_robots():
    check_unknown_nan_and_stale_human_poses_stop_the_robots()


def test_a_person_who_stands_still_lets_the_robot_resume_and_one_who_leaves_too():
    drv = Driver(one_robot())
    drv.tick()
    d = drv.d(drv.tick(H=(0.5, 0.5, 0.3)))
    assert d.mode is Mode.HM  # a newly tracked hand counts as moving
    modes = [drv.d(drv.tick(H=(0.5, 0.5, 0.3))).mode for _ in range(60)]
    assert modes[0] is Mode.HM and modes[-1] is Mode.AM
    # back to AM after settle (0.4 s) and no sooner
    first_am = modes.index(Mode.AM)
    assert 0.35 <= (first_am + 1) * 0.01 <= 0.6


def test_noisy_static_hand_does_not_chatter():
    rng = np.random.default_rng(3)
    drv = Driver(one_robot())
    drv.tick()
    switches = 0
    for _ in range(600):  # 6 s of a still hand with 6 mm noise at 100 Hz
        hand = tuple(np.array([0.5, 0.5, 0.3]) + rng.normal(0, 0.006, 3))
        switches += len(drv.tick(H=hand).switches)
    assert switches == 2  # to HM when it appears, back to AM once, then never again


def test_invalid_object_pose_stops_the_robot_that_needs_it_only():
    spec = two_robots()
    drv = Driver(spec)
    drv.tick()
    t = drv.tick(C=None)  # A1's object is lost by the tracker
    assert drv.d(t, "A1").mode is Mode.HM and drv.d(t, "A1").reason == "pose-invalid"
    assert drv.d(t, "A2").mode is Mode.AM
    t = drv.tick(C=(0.1, 0.2, 0.02))
    assert drv.d(t, "A1").mode is Mode.AM
    cut = [s for s in t.switches if s.agent == "A1"][0]
    assert cut.to is Mode.AM and cut.features == (1, 1, 1, 0) and cut.cut_phase == 1


def test_h_e_keeps_a_robot_in_hm_while_the_other_agents_work_for_it():
    """P-(c)-1's mechanism: A2's fix is held by A1's progress (r̄_2^{12} reads d(C, C*)).

    While A1 carries C to its target, d(C, C*) decreases, so A2's h_e = 1 and A2 stays in HM
    although the person stands still; A2 comes back only once C is placed.
    """
    spec = two_robots(a2_manipulate="at_target(A1.1)")
    drv = Driver(spec, A1=(0.1, 0.2, 0.02), A2=(0.0, 0.2, 0.02))
    drv.tick()
    t = drv.tick(H=(0.5, 0.6, 0.3))
    assert all(d.mode is Mode.HM for d in t.decisions)
    drv_switches = []
    for _ in range(60):  # the person stands still: A1 returns to AM
        t = drv.tick(H=(0.5, 0.6, 0.3))
        drv_switches += t.switches
    assert drv.d(t, "A1").mode is Mode.AM
    # A1 carries C toward its target at 0.1 m/s; A2 must stay in HM, contributing
    c = np.array([0.1, 0.2, 0.02])
    goal = np.array([0.2, 0.1, 0.02])
    reasons = []
    while np.linalg.norm(goal - c) > 0.005:
        c = c + (goal - c) / np.linalg.norm(goal - c) * 0.001
        t = drv.tick(A1=tuple(c), C=tuple(c), H=(0.5, 0.6, 0.3))
        reasons.append(drv.d(t, "A2").reason)
    # A2 went back to its fix (f1 = 1: the fix is still needed -> j* = 2), and once A1's
    # progress shows up in A2's features, A2 is back in HM: "A2 waits for A1 before leaving
    # to reset" (P-(c)-1).
    first_cut = [s for s in drv_switches if s.agent == "A2" and s.to is Mode.AM][0]
    assert first_cut.features == (1, 0, 1, 0) and first_cut.cut_phase == 2
    assert reasons[-1] == "human-contributing" and "human-moving" not in reasons
    for _ in range(200):  # the rate estimate decays (τ_slow), then h_e settles
        t = drv.tick(A1=tuple(goal), C=tuple(goal), H=(0.5, 0.6, 0.3))
        if drv.d(t, "A2").mode is Mode.AM:
            break
    a2 = drv.d(t, "A2")
    assert a2.mode is Mode.AM
    sw = [s for s in t.switches if s.agent == "A2"][0]
    assert sw.features == (0, 0, 1, 0) and sw.cut_phase == 3  # fix done: leave


def _two_cut_points(related: bool) -> TaskSpec:
    # A2's leave reads A1's subtask (a condition that always holds): that relates the two.
    leave = CollabTerm("at_target(A1.1) or off_target(A1.1)", until=True) if related else None
    return TaskSpec(name="order", robots=(
        RobotSpec("A1", home=HOME1, subtasks=(SubtaskSpec("C", target=(0.2, 0.1, 0.02)),)),
        RobotSpec("A2", home=HOME2, subtasks=(SubtaskSpec("B", target=(0.3, 0.0, 0.02),
                                                          leave=leave),))),
        objects=(ObjectSpec("B", (0.0, 0.2, 0.02)), ObjectSpec("C", (0.1, 0.2, 0.02))))


def _cut_back(drv: "Driver"):
    drv.tick()  # both start approaching at t = 0.01 ...
    drv.engine.state.robots[1].first_entry[(1, 1)] = 0.5  # ... say A2 started later
    drv.tick(H=(0.5, 0.6, 0.3))
    for _ in range(60):
        t = drv.tick(H=None)
        if t.switches:
            return t
    raise AssertionError("no cut-point")


def test_cut_points_of_unrelated_robots_do_not_wait_for_each_other():
    # N11 as amended by issue 12: no condition connects A1 and A2, so A2 cuts back at once.
    drv = Driver(_two_cut_points(related=False))
    assert drv.engine.model.related == (frozenset({0}), frozenset({1}))
    t = _cut_back(drv)
    assert all(s.cut_phase == 1 for s in t.switches)
    assert not drv.d(t, "A2").waiting and drv.d(t, "A2").reason == ""


def test_cut_points_run_in_chronological_order():
    spec = _two_cut_points(related=True)
    drv = Driver(spec)
    assert drv.engine.model.related == (frozenset({0, 1}),) * 2
    t = _cut_back(drv)
    assert {s.agent for s in t.switches} == {"A1", "A2"}
    assert all(s.cut_phase == 1 for s in t.switches)
    a1, a2 = drv.d(t, "A1"), drv.d(t, "A2")
    assert a1.phase is Phase.APPROACH and not a1.waiting
    assert (a2.waiting, a2.reason) == (True, "cut-point-order")
    assert drv.d(drv.tick(), "A2").reason == "cut-point-order"
    # once A1 has finished its cut phase (reached C), A2 may go
    d = drv.d(drv.tick(A1=(0.1, 0.2, 0.02)), "A2")
    assert d.reason == "" and d.phase is Phase.APPROACH


def test_withdraw_returns_the_held_object_to_where_it_was_grasped():
    """S-(c)'s mechanism on a two-subtask robot: B is moved off its target during S2."""
    drv = Driver(one_robot(), B=(0.2, 0.0, 0.02), A1=(0.1, 0.2, 0.02))
    d = drv.d(drv.tick())
    assert (d.subtask, d.phase) == (2, Phase.MANIPULATE)  # grasped C where it lay
    grasp_ee = (0.1, 0.2, 0.02)
    drv.tick(A1=(0.15, 0.15, 0.05), C=(0.15, 0.15, 0.05))
    drv.tick(H=(0.2, 0.0, 0.05))  # a person comes in ...
    drv.tick(B=(0.0, 0.3, 0.02), H=(0.0, 0.3, 0.05))  # ... takes B off its target
    for _ in range(100):
        t = drv.tick(H=None)
        if t.switches:
            break
    sw = t.switches[0]
    assert (sw.features, sw.cut_phase, sw.next_subtask) == ((1, 0, 1, 1), 1, 1)
    d = drv.d(t)
    assert (d.subtask, d.phase, d.withdraw, d.grip) == (2, Phase.APPROACH, True, True)
    assert d.target == pytest.approx(grasp_ee)  # drives C back to where it was grasped
    d = drv.d(drv.tick(A1=grasp_ee, C=(0.1, 0.2, 0.02)))
    assert (d.subtask, d.phase, d.grip) == (2, Phase.LEAVE, False)
    d = drv.d(drv.tick(A1=HOME1))
    assert (d.subtask, d.phase) == (1, Phase.APPROACH)  # redo S1, then S2


def test_a_subtask_whose_object_got_a_new_target_is_silenced():
    spec = TaskSpec(name="retarget", robots=(RobotSpec("A1", home=HOME1, subtasks=(
        SubtaskSpec("B", target=(0.2, 0.0, 0.02)),
        SubtaskSpec("B", target=(0.3, 0.0, 0.02), pattern="push"))),),
        objects=(ObjectSpec("B", (0.0, 0.2, 0.02)),))
    drv = Driver(spec, B=(0.2, 0.0, 0.02))
    d = drv.d(drv.tick())
    assert d.subtask == 2  # S1 met, S2 starts
    drv.tick(B=(0.3, 0.0, 0.02), A1=(0.3, 0.0, 0.02))  # pushed to S2's target
    d = drv.d(drv.tick(A1=HOME1))
    # B is off S1's target now, but S2 gave it a new target: S1 must not come back
    assert (d.subtask, d.reason) == (None, "done")


def test_observation_errors():
    eng = Engine(one_robot())
    obs = eng.observation(1.0, {"A1": HOME1})
    eng.step(obs)
    with pytest.raises(ObservationError, match="time must increase"):
        eng.step(obs)
    with pytest.raises(ObservationError, match="unknown entities"):
        eng.observation(2.0, {"A9": HOME1})
    bad = type(obs)(time=3.0, positions=np.zeros((2, 3)))
    with pytest.raises(ObservationError, match="rows"):
        eng.step(bad)
