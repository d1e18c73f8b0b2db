"""Would the fail-safe tests notice if a rule were removed? (issue 10, item 7)

Each mutant below is one rule of reactask.core.presence / trigger / engine taken out by a
textual edit of the real source (the edit must apply exactly once, so this list cannot silently
go stale). The mutated modules are executed into fresh module objects and wired into a fresh
Engine class; the real package is untouched. A mutant is *caught* when the case named beside it
(tests/test_failsafe.py) fails against it, and, for every mutant, when the random-stream property
fails too. A mutant that nothing catches means a rule without a test.
"""

from __future__ import annotations

import importlib
import inspect
import sys
import types

import pytest

import test_failsafe as F
import test_engine as TE

# name -> (module, old text, new text, the case that must catch it)
MUTANTS = {
    "no absent_hold": (
        "presence", "if t - self.absent_since >= self.p.absent_hold:", "if True:",
        F.case_tracked_absent_flicker),
    "absent with a pose in the cell is absent": (
        "presence", 'if pos is not None:  # "absent", with a pose', 'if False:  # "absent", with a pose',
        F.case_absent_with_a_pose_at_the_gripper),
    "a person left out is absent": (
        "engine", "Presence.TRACKED if h in positions else Presence.UNKNOWN",
        "Presence.TRACKED if h in positions else Presence.ABSENT", F.case_person_left_out),
    "unknown is not moving": (
        "presence", 'return _UNKNOWN, True, ("reported-unknown"',
        'return _UNKNOWN, False, ("reported-unknown"', F.case_person_left_out),
    "stamps of unknown age are fresh": (
        "presence", "if not s <= t or s - s != 0.0:", "if False:", F.case_stamp_of_unknown_age),
    "stale poses are fresh": (
        "presence", "elif t - s > max_pose_age and i in human_rows:", "elif False:",
        F.case_stale_pose),
    "no gap rule": (
        "engine", "gap = s.ticks > 0 and t - s.time > max_age", "gap = False",
        F.case_gap_between_ticks),
    "no jump rule": (
        "presence", "if last is not None and (math.dist", "if False and (math.dist", F.case_jump),
    "no onset rule": (
        "trigger", "if not self.moving and self.anchor is not None:", "if False:",
        F.case_motion_onset_slow),
    "no cell bounds (NaN still caught)": (
        "presence", "if not (x0 <= x <= x1 and y0 <= y <= y1 and z0 <= z <= z1):",
        "if not (x == x and y == y and z == z):", F.case_huge_coordinates),
    "no check of positions at all": (
        "presence", "if not (x0 <= x <= x1 and y0 <= y <= y1 and z0 <= z <= z1):", "if False:",
        F.case_nan_and_inf_pose),
    "orientations unchecked": (
        "presence", "if not lo <= n2 <= hi:", "if False:", F.case_bad_orientation),
    "a wrong number of presences is not refused": (
        "engine", "if obs.humans is not None and len(obs.humans) != self._n_humans:", "if False:",
        F.case_malformed_input_raises_and_changes_nothing),
    "a failed step uses up its time": (
        "engine", "        t = self._admit(obs)\n",
        "        s.time = max(s.time, getattr(obs, 'time', s.time) - 1e-9)\n"
        "        t = self._admit(obs)\n",
        F.case_malformed_input_raises_and_changes_nothing),
}


def _exec(name: str, edits: list[tuple[str, str]]) -> types.ModuleType:
    real = importlib.import_module(f"reactask.core.{name}")
    src = inspect.getsource(real)
    for old, new in edits:
        assert src.count(old) == 1, f"mutant text not found once in core/{name}.py: {old!r}"
        src = src.replace(old, new)
    mod = types.ModuleType(f"reactask.core._mutant_{name}")
    mod.__package__ = "reactask.core"
    mod.__file__ = real.__file__
    sys.modules[mod.__name__] = mod  # dataclasses look their module up while decorating
    try:
        exec(compile(src, f"<mutant core/{name}.py>", "exec"), mod.__dict__)
    finally:
        del sys.modules[mod.__name__]
    return mod


def mutant_engine(module: str, old: str, new: str) -> type:
    """An Engine class whose ``module`` (presence, trigger or engine) has ``old`` -> ``new``."""
    trigger = _exec("trigger", [(old, new)] if module == "trigger" else [])
    presence = _exec("presence", [(old, new)] if module == "presence" else [])
    presence.HumanMotion = trigger.HumanMotion
    engine = _exec("engine", [(old, new)] if module == "engine" else [])
    engine.HumanJudge = presence.HumanJudge
    engine.row_faults = presence.row_faults
    engine.row_faults_arrays = presence.row_faults_arrays

    class Isolated(engine.Engine):
        """The rule under test alone: without the physical safety of N22, which stops a robot
        for geometry that is not finite by itself (a second line, not the rule measured)."""

        def __init__(self, spec, options=None):
            super().__init__(spec, options or engine.EngineOptions(separation=False))

    return Isolated


def _fails(fn, *args) -> bool:
    try:
        fn(*args)
    except Exception:  # noqa: BLE001 - an AssertionError, or a crash the rule prevented
        return True
    return False


def test_the_unmutated_copy_passes():
    """The machinery itself: a copy with no edit passes the cases and the property."""
    E = mutant_engine("presence", "QUAT_TOL = 0.01", "QUAT_TOL = 0.01")
    for case in F.CASES:
        assert not _fails(case, E), case.__name__
    assert not _fails(F.check_streams, E, 100, F.TASKS, False)


@pytest.mark.parametrize("name", sorted(MUTANTS))
def test_each_rule_removed_is_caught_by_its_case(name):
    module, old, new, case = MUTANTS[name]
    E = mutant_engine(module, old, new)
    assert _fails(case, E), f"{name}: {case.__name__} still passes without the rule"


# Not by the streams: a malformed input is not a stream of observations; a jump is a fast
# motion as well, so the robots stop for it with or without the rule (case_jump checks the
# classification instead).
_NOT_BY_STREAMS = {"no jump rule", "a wrong number of presences is not refused",
                   "a failed step uses up its time"}


@pytest.mark.parametrize("name", sorted(set(MUTANTS) - _NOT_BY_STREAMS))
def test_each_rule_removed_is_caught_by_the_random_streams(name):
    module, old, new, _ = MUTANTS[name]
    E = mutant_engine(module, old, new)
    assert _fails(F.check_streams, E, 300, F.TASKS, False), \
        f"{name}: 300 random streams never noticed"


def test_the_old_stale_and_nan_tests_now_fail_without_their_rules():
    """tests/test_engine.py's stale/NaN/unknown test passed on main with the stale or NaN
    handling removed (a re-acquired hand counts as moving anyway); it now starts from a settled
    hand, so each handling it names is what stops the robot."""
    for name in ("stale poses are fresh", "no check of positions at all",
                 "unknown is not moving"):
        module, old, new, _ = MUTANTS[name]
        E = mutant_engine(module, old, new)
        assert _fails(TE.check_unknown_nan_and_stale_human_poses_stop_the_robots, E), name
