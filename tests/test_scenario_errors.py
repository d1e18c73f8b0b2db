"""Scenario files: every mistake the spec-tooling issue (13) found a user makes is one located
error (file:line: path: reason), never a traceback, and never a scenario that check accepts but
run cannot run to its end."""

import pytest

from reactask.core.task import SpecError
from reactask.specs import find_task
from reactask.specs.scenario import check_scenario, load_scenario

HEAD = "name: mine\ntask: stacking\n"
OK_STEP = "steps:\n  - actions: [enter, exit]\n"

# (id, file text, the line, the path and words of the error)
CASES = [
    ("misspelt when", HEAD + "steps:\n  - wen: {agent: A1}\n    actions: [enter]\n",
     4, "steps[1].wen", "unknown field"),
    ("steps a number", HEAD + "steps: 5\n", 3, "steps", "a list of steps"),
    ("actions a word", HEAD + "steps:\n  - actions: enter\n", 4, "steps[1].actions",
     "a list of actions"),
    ("expect a word", HEAD + OK_STEP + "expect: nope\n", 5, "expect", "cut: [...]"),
    ("expect unknown key", HEAD + OK_STEP + "expect: {cuts: []}\n", 5, "expect.cuts",
     "unknown field"),
    ("expect.cut a map", HEAD + OK_STEP + "expect: {cut: {agent: A1}}\n", 5, "expect.cut",
     "a list of cut-points"),
    ("expect.success a word", HEAD + OK_STEP + "expect: {success: maybe}\n", 5,
     "expect.success", "true or false"),
    ("subtask a list", HEAD + "steps:\n  - when: {agent: A1, subtask: [1]}\n"
     "    actions: [enter]\n", 4, "steps[1].when.subtask", "a subtask number"),
    ("subtask without agent", HEAD + "steps:\n  - when: {subtask: 2}\n    actions: [enter]\n",
     4, "steps[1].when.subtask", "needs agent"),
    ("speed a word", HEAD + "speed: fast\n" + OK_STEP, 3, "speed", "a number > 0"),
    ("time a word", HEAD + "steps:\n  - when: {time: abc}\n    actions: [enter]\n", 4,
     "steps[1].when.time", "seconds >= 0"),
    ("point with a name", HEAD + "steps:\n  - actions: [enter, {move: [x, O1, 0.1]}]\n", 4,
     "steps[1].actions[2].move", "[x, y, z]"),
    ("speed 0", HEAD + "steps:\n  - actions: [enter, {move: O1, speed: 0}]\n", 4,
     "steps[1].actions[2].speed", "a number > 0"),
    ("wait for ever", HEAD + "steps:\n  - actions: [enter, {wait: .inf}]\n", 4,
     "steps[1].actions[2].wait", "seconds >= 0"),
    ("NaN point", HEAD + "steps:\n  - actions: [enter, {move: [.nan, 0.1, 0.1]}]\n", 4,
     "steps[1].actions[2].move", "[x, y, z]"),
    ("task a number", "name: mine\ntask: 5\n" + OK_STEP, 2, "task", "a name"),
]


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_a_scenario_mistake_is_one_located_error(tmp_path, case):
    _, text, line, path, words = case
    p = tmp_path / "mine.yaml"
    p.write_text(text)
    with pytest.raises(SpecError) as e:
        sc = load_scenario(p)
        check_scenario(sc, find_task("stacking"))
    msg = str(e.value)
    assert msg.startswith(f"{p}:{line}: at {path}:"), msg
    assert words in msg, msg
