"""Bad task specs: every problem is a SpecError naming the file, the line, the field and what was
expected; the CLI prints it as one line and exits 1, never with a traceback.

Each case starts from a private copy of a shipped spec (kept here, so that edits to the shipped
files do not move the expected line numbers) and breaks one thing.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from reactask.core import Engine, Mode, Observation, Presence, SpecError
from reactask.specs import load_task, task_names

STACKING = """\
# Single-arm stacking (a copy of the shipped spec, for error tests).
name: stacking
description: >-
  Single-arm stacking: blue blocks in a line at the bottom, yellow bricks on top.
humans:
  H: {start: [0.0, 0.75, 0.25]}
tolerances: {engage: 0.01, target: 0.01, home: 0.01, contact: 0.06}
reaction: {matrix: 3}
workspace:
  table: {center: [0.0, 0.1, -0.02], size: [1.0, 0.8, 0.04]}
objects:
  O1: {position: [-0.22, 0.14, 0.02], size: [0.04, 0.04, 0.04], color: blue}
  O2: {position: [-0.12, 0.22, 0.02], size: [0.04, 0.04, 0.04], color: blue}
  O3: {position: [0.18, 0.16, 0.02], size: [0.08, 0.04, 0.04], color: yellow}
  O4: {position: [0.26, 0.24, 0.02], size: [0.04, 0.04, 0.04], color: blue, present: false}
  O5: {position: [0.10, 0.28, 0.02], size: [0.08, 0.04, 0.04], color: yellow, present: false}
robots:
  A1:
    base: [0.0, -0.30, 0.0]
    home: [0.0, -0.12, 0.30]
    speed: 0.3
    subtasks:
      - {object: O1, pattern: pick-and-place, target: [-0.08, 0.02, 0.02], label: blue 1}
      - {object: O2, pattern: pick-and-place, target: [0.0, 0.02, 0.02], label: blue 2}
      - {object: O3, pattern: pick-and-place, target: [-0.04, 0.02, 0.06], label: yellow 1}
      - {object: O4, pattern: pick-and-place, target: [0.08, 0.02, 0.02], label: blue 3}
      - {object: O5, pattern: pick-and-place, target: [0.04, 0.02, 0.06], label: yellow 2}
"""

ASSEMBLY = """\
# Dual-arm assembly (a copy of the shipped spec, for error tests).
name: assembly
humans:
  H: {start: [0.0, 0.80, 0.25]}
tolerances: {engage: 0.01, target: 0.01, home: 0.01, contact: 0.06}
reaction: {matrix: 3}
objects:
  YL: {position: [-0.30, 0.18, 0.02], size: [0.04, 0.06, 0.04], color: yellow,
       handles: {push: [-0.03, 0.0, 0.0]}}
  YR: {position: [0.30, 0.18, 0.02], size: [0.04, 0.06, 0.04], color: yellow,
       handles: {push: [0.03, 0.0, 0.0]}}
  bar:
    position: [0.0, 0.26, 0.01]
    size: [0.44, 0.02, 0.02]
    color: green
    handles: {hold: [-0.20, 0.0, 0.0], left: [-0.16, 0.0, 0.0], right: [0.19, 0.0, 0.0]}
robots:
  A1:
    base: [-0.40, -0.30, 0.0]
    home: [-0.25, -0.12, 0.30]
    speed: 0.3
    subtasks:
      - {object: YL, pattern: pick-and-place, target: [-0.10, 0.0, 0.02], label: place YL}
      - object: bar
        handle: left
        pattern: pick-and-place
        target: [0.0, 0.0, 0.02]
        label: thread bar
        leave: {until: "at_target(A2.1) and at_home(A2.1)"}
      - object: bar
        handle: hold
        pattern: hold
        target: [0.0, 0.0, 0.02]
        label: hold bar
        manipulate: {until: "c(A2, 3)"}
      - {object: YL, handle: push, pattern: push, relative_to: bar, target: [-0.03, 0.0, 0.0],
         label: push YL}
      - object: bar
        handle: left
        pattern: pick-and-place
        target: [0.0, 0.30, 0.16]
        label: bar to frame
        approach: {until: "c(A2, 3)"}
  A2:
    base: [0.40, -0.30, 0.0]
    home: [0.25, -0.12, 0.30]
    speed: 0.3
    start: {until: "at_target(A1.2) and at_home(A1.2)"}
    subtasks:
      - object: YR
        pattern: pick-and-place
        target: [0.10, 0.0, 0.02]
        label: place YR
        leave: {until: "near(A1, A1.3) and at_target(A1.3)"}
      - {object: YR, handle: push, pattern: push, relative_to: bar, target: [0.03, 0.0, 0.0],
         label: push YR}
      - object: bar
        handle: right
        pattern: pick-and-place
        target: [0.0, 0.30, 0.16]
        label: bar to frame
        approach: {until: "c(A1, 5)"}
"""

# the shipped packing spec as it is (its zones)
PACKING = (Path(__file__).parent.parent / "src/reactask/specs/tasks/packing.yaml").read_text()
BASES = {"stacking": STACKING, "assembly": ASSEMBLY, "packing": PACKING}


def line_of(text: str, snippet: str) -> int:
    """1-based line of the (unique) snippet in text."""
    assert text.count(snippet) == 1, snippet
    return text[: text.index(snippet)].count("\n") + 1


def break_spec(base: str, old: str, new: str) -> str:
    assert base.count(old) == 1, f"{old!r} is not unique in the base spec"
    return base.replace(old, new)


def write(tmp_path: Path, name: str, text: str) -> Path:
    p = tmp_path / f"{name}.yaml"
    p.write_text(text, encoding="utf-8")
    return p


def spec_error(path: Path) -> SpecError:
    with pytest.raises(SpecError) as e:
        load_task(path)
    return e.value


@pytest.mark.parametrize("name", ["stacking", "assembly"])
def test_base_copies_load(tmp_path, name):
    spec = load_task(write(tmp_path, name, BASES[name]))
    assert spec.name == name
    assert spec.source == str(tmp_path / f"{name}.yaml")


# (id, base, old, new, marker for the expected line, field path, fragments of the message)
CASES = [
    ("unknown-top-level-field", "stacking", "reaction: {matrix: 3}\n",
     "reaction: {matrix: 3}\ncolour: red\n", "colour: red",
     "colour", ["unknown field 'colour'", "expected one of description, humans, name, objects, "
                "reaction, robots, safety, tolerances, trigger, workspace"]),
    ("misspelled-subtask-field", "stacking",
     "{object: O2, pattern: pick-and-place, target: [0.0, 0.02, 0.02]",
     "{object: O2, pattern: pick-and-place, tagret: [0.0, 0.02, 0.02]", "tagret",
     "robots.A1.subtasks[2].tagret",
     ["unknown field 'tagret'", "expected one of approach, handle, home, label, leave, "
      "manipulate, object, pattern, relative_to, target"]),
    ("missing-target", "stacking", "pattern: pick-and-place, target: [0.0, 0.02, 0.02], ",
     "pattern: pick-and-place, ", "{object: O2,", "robots.A1.subtasks[2]",
     ["missing field 'target'"]),
    ("missing-target-block-style", "assembly",
     "        target: [0.0, 0.0, 0.02]\n        label: hold bar\n",
     "        label: hold bar\n", "object: bar\n        handle: hold", "robots.A1.subtasks[3]",
     ["missing field 'target'"]),
    ("target-with-two-numbers", "stacking", "target: [0.0, 0.02, 0.02]",
     "target: [0.0, 0.02]", "target: [0.0, 0.02]", "robots.A1.subtasks[2].target",
     ["expected a list of 3 finite numbers", "[0.0, 0.02]"]),
    ("target-with-four-numbers-block-style", "assembly",
     "        target: [0.0, 0.0, 0.02]\n        label: hold bar",
     "        target: [0.0, 0.0, 0.02, 1.0]\n        label: hold bar", "[0.0, 0.0, 0.02, 1.0]",
     "robots.A1.subtasks[3].target", ["expected a list of 3 finite numbers"]),
    ("non-numeric-home", "stacking", "home: [0.0, -0.12, 0.30]", "home: [0.0, abc, 0.30]",
     "home: [0.0, abc", "robots.A1.home", ["expected a list of 3 numbers", "'abc'"]),
    ("non-numeric-subtask-home", "stacking", "label: yellow 1}",
     "label: yellow 1, home: up}", "home: up", "robots.A1.subtasks[3].home",
     ["expected a list of 3 numbers", "'up'"]),
    ("unknown-object", "stacking", "{object: O2, pattern", "{object: O9, pattern", "O9",
     "robots.A1.subtasks[2].object", ["no object named 'O9'", "objects are O1, O2, O3, O4, O5"]),
    ("unknown-handle", "assembly", "handle: hold", "handle: grip", "handle: grip",
     "robots.A1.subtasks[3].handle",
     ["object 'bar' has no handle 'grip'", "(it has: hold, left, right)"]),
    ("handle-on-object-without-handles", "stacking", "label: blue 1}",
     "label: blue 1, handle: top}", "handle: top", "robots.A1.subtasks[1].handle",
     ["object 'O1' has no handle 'top'", "(it has: none)"]),
    ("bad-pattern", "stacking", "{object: O3, pattern: pick-and-place",
     "{object: O3, pattern: pick-n-place", "pick-n-place", "robots.A1.subtasks[3].pattern",
     ["expected one of pick-and-place, push, hold, fix", "'pick-n-place'"]),
    ("bad-expression-syntax", "assembly", 'manipulate: {until: "c(A2, 3)"}',
     'manipulate: {until: "c(A2, 3) and"}', 'c(A2, 3) and"',
     "robots.A1.subtasks[3].manipulate.until",
     ["bad expression 'c(A2, 3) and'", "at column 13", "unexpected end of expression"]),
    ("bad-expression-character", "assembly", '{until: "c(A1, 5)"}',
     '{until: "c(A1, 5) $ c(A1, 4)"}', "c(A1, 5) $", "robots.A2.subtasks[3].approach.until",
     ["at column 10", "unexpected character '$'"]),
    ("bad-expression-in-start", "assembly",
     'start: {until: "at_target(A1.2) and at_home(A1.2)"}',
     'start: {until: "at_target(A1.2) and (at_home(A1.2)"}', "start: {until",
     "robots.A2.start.until",
     ["bad expression", "unexpected end of expression"]),
    ("unknown-predicate", "assembly", 'manipulate: {until: "c(A2, 3)"}',
     'manipulate: {until: "c(A2, 3) and touches(A2, bar)"}', "touches(",
     "robots.A1.subtasks[3].manipulate",
     ["unknown predicate 'touches'", "at column 14", "known: far, near, off_target"]),
    ("nonexistent-subtask", "assembly", 'leave: {until: "at_target(A2.1) and at_home(A2.1)"}',
     'leave: {until: "at_target(A2.9) and at_home(A2.1)"}', "A2.9",
     "robots.A1.subtasks[2].leave", ["'A2.9'", "robot A2 has subtasks 1..3"]),
    ("nonexistent-robot", "assembly", 'leave: {until: "near(A1, A1.3) and at_target(A1.3)"}',
     'leave: {until: "near(A1, A1.3) and at_target(A7.3)"}', "A7.3",
     "robots.A2.subtasks[1].leave", ["'A7.3' is not a subtask reference ROBOT.i",
                                     "at column 20"]),
    ("wrong-arity", "assembly", '{until: "c(A1, 5)"}', '{until: "c(A1)"}', "c(A1)",
     "robots.A2.subtasks[3].approach", ["c() takes 2 arguments, got 1"]),
    ("relative-to-itself", "assembly", "{object: YL, handle: push, pattern: push, relative_to: bar",
     "{object: YL, handle: push, pattern: push, relative_to: YL", "relative_to: YL",
     "robots.A1.subtasks[4].relative_to", ["expected another object's name", "'YL'"]),
    ("relative-to-unknown", "assembly",
     "{object: YR, handle: push, pattern: push, relative_to: bar",
     "{object: YR, handle: push, pattern: push, relative_to: frame", "relative_to: frame",
     "robots.A2.subtasks[2].relative_to", ["expected another object's name", "'frame'"]),
    ("duplicate-key", "stacking", "    speed: 0.3\n", "    speed: 0.3\n    speed: 0.4\n",
     "speed: 0.4", "robots.A1.speed", ["this key appears twice"]),
    ("duplicate-object", "stacking", "  O5: {position: [0.10, 0.28, 0.02]",
     "  O4: {position: [0.10, 0.28, 0.02]", "  O4: {position: [0.10",
     "objects.O4", ["this key appears twice"]),
    ("name-used-twice", "stacking", "  O5: {position: [0.10, 0.28, 0.02]",
     "  A1: {position: [0.10, 0.28, 0.02]", "  A1: {position", "objects.A1",
     ["the name 'A1' is used twice"]),
    ("tolerance-not-positive", "stacking", "engage: 0.01,", "engage: -0.01,", "engage: -0.01",
     "tolerances.engage", ["expected a positive number", "-0.01"]),
    ("bad-quaternion", "stacking", "O1: {position: [-0.22, 0.14, 0.02],",
     "O1: {position: [-0.22, 0.14, 0.02], orientation: [1, 1, 0, 0],", "orientation:",
     "objects.O1.orientation", ["expected a unit quaternion", "norm 1.4142"]),
    ("present-not-bool", "stacking", "color: blue, present: false}",
     "color: blue, present: nope}", "present: nope", "objects.O4.present",
     ["expected true or false", "'nope'"]),
    ("matrix-out-of-range", "stacking", "reaction: {matrix: 3}", "reaction: {matrix: 4}",
     "matrix: 4", "reaction.matrix", ["expected 1, 2 or 3", "got 4"]),
    ("truth-table-missing-combination", "stacking", "reaction: {matrix: 3}",
     "reaction: {truth_table: [{f: '1,1', phase: 1}, {f: '1,0', phase: 2}, "
     "{f: '0,0', phase: 3}]}", "reaction:", "reaction.truth_table", ["no row covers f = [0,1]"]),
    ("truth-table-contradiction", "stacking", "reaction: {matrix: 3}",
     "reaction:\n  truth_table: [{f: '1,-', phase: 1}, {f: '-,0', phase: 3},\n"
     "                {f: '0,1', phase: 3}]", "truth_table:", "reaction.truth_table",
     ["rows disagree on f = [1,0]: phases [1, 3]"]),
    ("truth-table-row-missing-phase", "stacking", "reaction: {matrix: 3}",
     "reaction:\n  truth_table:\n    - {f: '1,-', phase: 1}\n    - {f: '0,-'}",
     "{f: '0,-'}", "reaction.truth_table[2]", ["missing field 'phase'"]),
    ("trigger-unknown-field", "stacking", "reaction: {matrix: 3}\n",
     "reaction: {matrix: 3}\ntrigger: {speed: 0.1}\n", "trigger:", "trigger.speed",
     ["unknown field 'speed'", "speed_off, speed_on"]),
    # Values that would switch part of the fail-safe rule off (issue 10): `check` said "valid".
    ("trigger-speed-on-unsafe", "stacking", "reaction: {matrix: 3}\n",
     "reaction: {matrix: 3}\ntrigger: {speed_on: 1e308}\n", "trigger:", "trigger.speed_on",
     ["1e+308 is outside the safe range (0, 0.25] m/s", "a faster hand would count as still"]),
    ("trigger-max-pose-age-unsafe", "stacking", "reaction: {matrix: 3}\n",
     "reaction: {matrix: 3}\ntrigger: {max_pose_age: 1e308}\n", "trigger:",
     "trigger.max_pose_age", ["outside the safe range (0, 0.5] s"]),
    ("trigger-absent-hold-too-short", "stacking", "reaction: {matrix: 3}\n",
     "reaction: {matrix: 3}\ntrigger: {absent_hold: 0.01}\n", "trigger:",
     "trigger.absent_hold", ["0.01 is outside the safe range [0.1, 3600] s",
                             "flickers between absent and tracked"]),
    # The SSM and hand-over parameters (issue 11): a hand-over "allowed" at 1 m/s is not one.
    ("safety-contact-speed-unsafe", "stacking", "reaction: {matrix: 3}\n",
     "reaction: {matrix: 3}\nsafety: {contact_speed: 1.0}\n", "safety:",
     "safety.contact_speed", ["1 is outside the safe range (0, 0.25] m/s"]),
    ("safety-unknown-field", "stacking", "reaction: {matrix: 3}\n",
     "reaction: {matrix: 3}\nsafety: {contact_sped: 0.1}\n", "safety:", "safety.contact_sped",
     ["unknown field 'contact_sped'"]),
    ("safety-not-a-number", "stacking", "reaction: {matrix: 3}\n",
     "reaction: {matrix: 3}\nsafety: {stop_decel: fast}\n", "safety:", "safety.stop_decel",
     ["expected a number"]),
    # Sec. V.D (issue 12): what a robot may let go of to a person
    ("safety-release-mass-unsafe", "stacking", "reaction: {matrix: 3}\n",
     "reaction: {matrix: 3}\nsafety: {release_mass: 30}\n", "safety:", "safety.release_mass",
     ["30 is outside the safe range [0, 25] kg"]),
    ("object-mass-not-positive", "stacking", "color: yellow}", "color: yellow, mass: -1}",
     "  O3: {", "objects.O3.mass", ["expected a positive number, got -1"]),
    # zones (issue 12): a box per arm that the other arms never enter
    ("zone-upside-down", "packing", "    speed: 0.3\n    zone: {min: [-1.0,",
     "    speed: 0.3\n    zone: {min: [1.0,", "    zone: {min: [1.0,", "robots.A1.zone",
     ["min [1.0, -1.0, -0.1] must be below max [-0.18, 1.0, 1.5] on every axis"]),
    ("zone-missing-corner", "packing", "zone: {min: [-1.0, -1.0, -0.1], max: [-0.18, 1.0, 1.5]}",
     "zone: {min: [-1.0, -1.0, -0.1]}", "    zone: {min: [-1.0, -1.0, -0.1]}", "robots.A1.zone",
     ["missing field 'max'"]),
    ("zone-holds-another-arms-target", "packing", "max: [-0.18, 1.0, 1.5]}",
     "max: [0.1, 1.0, 1.5]}", "target: [0.0, 0.02, 0.01]\n        label: fix c1",
     "robots.A2.subtasks[1].target",
     ["[0.0, 0.02, 0.01] lies in A1's zone (robots.A1.zone): A2 may not go there"]),
    ("tolerance-engage-unsafe", "stacking", "tolerances: {engage: 0.01,",
     "tolerances: {engage: 0.5,", "tolerances:", "tolerances.engage",
     ["0.5 is outside the safe range (0, 0.05] m",
      "closes the gripper before it reaches the object"]),
    ("tolerance-contact-too-small", "stacking", "contact: 0.06}", "contact: 0.001}",
     "tolerances:", "tolerances.contact", ["outside the safe range [0.01, 0.25] m"]),
    ("object-name-not-identifier", "stacking", "  O3: {", "  3O: {", "  3O: {", "objects.3O",
     ["names must be identifiers (letters, digits, _; not starting with a digit)"]),
    ("expression-not-a-string-or-mapping", "stacking", "label: blue 2}",
     "label: blue 2, leave: 5}", "leave: 5", "robots.A1.subtasks[2].leave",
     ["expected a mapping with fields until, while", "got 5"]),
    # -- the workspace and the geometry (issue 13) --
    ("fixture-field-misspelt", "packing", "box: {position:", "box: {positon:", "box: {",
     "workspace.fixtures.box.positon", ["unknown field 'positon'",
                                        "expected one of color, position, size"]),
    ("workspace-field-unknown", "packing", "  fixtures:\n", "  fixture:\n", "  fixture:",
     "workspace.fixture", ["unknown field 'fixture'", "expected one of fixtures, table"]),
    ("fixture-past-the-table-edge", "packing", "box: {position: [0.0, 0.08, 0.015]",
     "box: {position: [0.5, 0.08, 0.015]", "box: {", "workspace.fixtures.box.position",
     ["the fixture reaches past the table's edge", "x -0.6..0.6"]),
    ("fixture-in-the-table", "packing", "box: {position: [0.0, 0.08, 0.015]",
     "box: {position: [0.0, 0.08, -0.05]", "box: {", "workspace.fixtures.box.position",
     ["the fixture's bottom is 0.065 m into the table top"]),
    ("table-size-negative", "stacking", "size: [1.0, 0.8, 0.04]}", "size: [-1.0, 0.8, 0.04]}",
     "table: {", "workspace.table.size", ["expected three sizes > 0"]),
    ("object-size-negative", "stacking", "O1: {position: [-0.22, 0.14, 0.02], size: [0.04,",
     "O1: {position: [-0.22, 0.14, 0.02], size: [-0.04,", "O1: {", "objects.O1.size",
     ["expected three sizes > 0 (full extents, m), got [-0.04, 0.04, 0.04]"]),
    ("object-under-the-table", "stacking", "O1: {position: [-0.22, 0.14, 0.02]",
     "O1: {position: [-0.22, 0.14, -0.3]", "O1: {", "objects.O1.position",
     ["puts O1's bottom 0.320 m into the table top (z = 0"]),
    ("target-under-the-table", "stacking", "target: [0.0, 0.02, 0.02]",
     "target: [0.0, 0.02, -0.02]", "target: [0.0, 0.02, -0.02]",
     "robots.A1.subtasks[2].target", ["puts O2's bottom 0.040 m into the table top"]),
    ("target-out-of-reach", "stacking", "target: [0.0, 0.02, 0.02]", "target: [2.5, 0.02, 0.02]",
     "target: [2.5, 0.02, 0.02]", "robots.A1.subtasks[2].target",
     ["[2.5, 0.02, 0.02] is 2.52 m from A1's shoulder: beyond an arm's reach (0.85 m)"]),
    ("object-out-of-every-handlers-reach", "stacking", "O2: {position: [-0.12, 0.22, 0.02]",
     "O2: {position: [-0.12, 0.92, 0.02]", "O2: {", "objects.O2.position",
     ["beyond the reach (0.85 m) of every arm that handles it (A1)"]),
    ("colour-misspelt", "stacking", "O1: {position: [-0.22, 0.14, 0.02], size: [0.04, 0.04, "
     "0.04], color: blue}", "O1: {position: [-0.22, 0.14, 0.02], size: [0.04, 0.04, 0.04], "
     "color: bleu}", "O1: {", "objects.O1.color", ["unknown colour 'bleu'", "blue"]),
]


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_bad_spec_error_names_file_line_path(tmp_path, case):
    name, base, old, new, marker, path, fragments = case
    text = break_spec(BASES[base], old, new)
    p = write(tmp_path, name, text)
    err = spec_error(p)
    msg = str(err)
    line = line_of(text, marker)
    assert msg.startswith(f"{p}:{line}:"), msg
    assert err.file == str(p) and err.line == line
    assert err.path == path, msg
    assert f" at {path}: " in msg, msg
    for frag in fragments:
        assert frag in msg, (frag, msg)
    assert "\n" not in msg


def test_missing_top_level_field(tmp_path):
    text = break_spec(STACKING, "name: stacking\n", "")
    p = write(tmp_path, "noname", text)
    err = spec_error(p)
    # The root mapping starts at its first key (after the comment).
    assert str(err) == f"{p}:2: missing field 'name'"


def test_invalid_yaml_tab(tmp_path):
    text = break_spec(STACKING, "    speed: 0.3\n", "\tspeed: 0.3\n")
    p = write(tmp_path, "tab", text)
    err = spec_error(p)
    line = line_of(text, "\tspeed")
    assert str(err).startswith(f"{p}:{line}: not valid YAML: "), str(err)
    assert "'\\t'" in str(err)


def test_invalid_yaml_indentation(tmp_path):
    text = break_spec(STACKING, "    speed: 0.3\n", "      speed: 0.3\n")
    p = write(tmp_path, "indent", text)
    err = spec_error(p)
    line = line_of(text, "      speed")
    assert str(err).startswith(f"{p}:{line}: not valid YAML: "), str(err)


def test_invalid_yaml_unclosed_flow(tmp_path):
    text = break_spec(STACKING, "label: blue 2}", "label: blue 2")
    p = write(tmp_path, "unclosed", text)
    err = spec_error(p)
    assert re.match(re.escape(str(p)) + r":\d+: not valid YAML: ", str(err)), str(err)


@pytest.mark.parametrize("text", ["", "\n\n", "# only a comment\n"], ids=["empty", "blank",
                                                                       "comment"])
def test_empty_file(tmp_path, text):
    p = write(tmp_path, "empty", text)
    err = spec_error(p)
    assert str(err) == f"{p}: the file is empty; a task needs name, robots and objects"
    assert err.line is None


@pytest.mark.parametrize("text, kind", [("- a\n- b\n", "a list"), ("hello\n", "'hello'")])
def test_top_level_not_a_mapping(tmp_path, text, kind):
    p = write(tmp_path, "notmap", text)
    err = spec_error(p)
    assert str(err).startswith(f"{p}:1: expected a mapping with fields description, ")
    assert str(err).endswith(f"got {kind}")


def test_missing_file(tmp_path):
    p = tmp_path / "nope.yaml"
    err = spec_error(p)
    assert str(err).startswith(f"{p}: cannot read the file")


TINY_TABLE = """\
reaction:
  name: mine
  truth_table:
    - {f: '1,1', phase: 3}
    - {f: '1,0', phase: 2}
    - {f: '0,-', phase: 1}
"""


def test_complete_truth_table_loads_and_is_used(tmp_path):
    text = break_spec(STACKING, "reaction: {matrix: 3}\n", TINY_TABLE)
    spec = load_task(write(tmp_path, "table", text))
    m = spec.reaction
    assert m.name == "mine" and m.n_features == 2
    assert [m.phase(f) for f in [(1, 1, 0, 0), (1, 0, 1, 1), (0, 1, 1, 0), (0, 0, 0, 1)]] == [
        3, 2, 1, 1]
    # Through the engine: A1 approaching O1 is interrupted and resumes with f = [1, 1, 1, 0].
    # Ω_H^3 would cut to the approach (j* = 1); this table says leave (j* = 3).
    engine = Engine(spec)
    ents = engine.entities
    pos = np.full((len(ents), 3), np.nan)
    for o in spec.objects:
        if o.present:
            pos[ents.index(o.name)] = o.position
    pos[ents.index("A1")] = spec.robots[0].home
    valid = np.isfinite(pos).all(axis=1)
    hold = spec.trigger.absent_hold
    for t in np.arange(0.0, hold + 0.005, 0.01):  # the cell clear for absent_hold: A1 starts
        d0 = engine.step(Observation(t, pos, valid, humans=(Presence.ABSENT,))).decisions[0]
    assert (d0.mode, d0.subtask, d0.phase.label) == (Mode.AM, 1, "approach")
    d1 = engine.step(Observation(hold + 0.01, pos, valid, humans=(Presence.UNKNOWN,)))
    assert d1.decisions[0].mode is Mode.HM
    for t in np.arange(hold + 0.02, 2 * hold + 0.015, 0.01):  # absent again, for absent_hold
        tick = engine.step(Observation(t, pos, valid, humans=(Presence.ABSENT,)))
        assert tick.decisions[0].mode is Mode.HM
    tick = engine.step(Observation(2 * hold + 0.03, pos, valid, humans=(Presence.ABSENT,)))
    (sw,) = tick.switches
    assert sw.reason == "cut-point" and sw.features == (1, 1, 1, 0)
    assert sw.omega_h == (0, 0, 1) and sw.cut_phase == 3


# --------------------------------------------------------------------------------------------
# regressions: each was a bug found by these tests
# --------------------------------------------------------------------------------------------


def test_human_start_scalar_is_a_spec_error(tmp_path):
    text = break_spec(STACKING, "H: {start: [0.0, 0.75, 0.25]}", "H: {start: 5}")
    p = write(tmp_path, "hstart", text)
    err = spec_error(p)
    assert str(err).startswith(f"{p}:{line_of(text, 'start: 5')}: at humans.H.start: ")


@pytest.mark.parametrize("start", ["[0.0, 0.75]", "[a, b, c]"])
def test_human_start_must_be_three_numbers(tmp_path, start):
    text = break_spec(STACKING, "H: {start: [0.0, 0.75, 0.25]}", f"H: {{start: {start}}}")
    err = spec_error(write(tmp_path, "hstart", text))
    assert err.path == "humans.H.start"


def test_yaml_merge_key_is_not_a_crash(tmp_path):
    text = break_spec(
        STACKING, "  O2: {position: [-0.12, 0.22, 0.02], size: [0.04, 0.04, 0.04], color: blue}",
        "  O2: {<<: {size: [0.04, 0.04, 0.04]}, position: [-0.12, 0.22, 0.02], color: blue}")
    p = write(tmp_path, "merge", text)
    try:
        spec = load_task(p)
    except SpecError:
        return  # refusing merge keys with a located SpecError would be fine too
    assert spec.objects[1].size == (0.04, 0.04, 0.04)


def test_error_about_a_block_mapping_key_points_at_the_key(tmp_path):
    text = break_spec(STACKING, "  A1:\n", "  1A:\n")
    p = write(tmp_path, "robotname", text)
    err = spec_error(p)
    assert err.path == "robots.1A" and "names must be identifiers" in str(err)
    assert err.line == line_of(text, "  1A:"), str(err)


def test_non_utf8_file_is_a_spec_error(tmp_path):
    p = tmp_path / "latin1.yaml"
    p.write_bytes(STACKING.replace("blue 1", "bl\xe9 1").encode("latin-1"))
    err = spec_error(p)
    assert str(err).startswith(f"{p}")


def test_control_character_error_is_one_located_line(tmp_path):
    text = STACKING.replace("blue 2", "blue\x07 2")
    p = write(tmp_path, "ctrl", text)
    err = spec_error(p)
    assert "\n" not in str(err)
    assert str(err).startswith(f"{p}:{line_of(text, 'blue' + chr(7))}: not valid YAML")


def test_matrix_true_is_rejected(tmp_path):
    text = break_spec(STACKING, "reaction: {matrix: 3}", "reaction: {matrix: true}")
    err = spec_error(write(tmp_path, "mtrue", text))
    assert err.path == "reaction.matrix"


# --------------------------------------------------------------------------------------------
# CLI
# --------------------------------------------------------------------------------------------


def _cli(*args: str, columns: int | None = 400) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env.pop("COLUMNS", None)
    if columns is not None:
        env["COLUMNS"] = str(columns)
    env["NO_COLOR"] = "1"
    return subprocess.run([sys.executable, "-m", "reactask.cli.main", *args],
                          capture_output=True, text=True, env=env, timeout=60)


def test_cli_check_bad_spec_exits_1_with_one_error_line(tmp_path):
    text = break_spec(STACKING, "{object: O2, pattern: pick-and-place, target: [0.0, 0.02, 0.02]",
                      "{object: O2, pattern: pick-and-place, tagret: [0.0, 0.02, 0.02]")
    bad = write(tmp_path, "bad", text)
    r = _cli("check", str(bad))
    assert r.returncode == 1, r
    assert "Traceback" not in r.stderr + r.stdout
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    line = line_of(text, "tagret")
    assert lines[0].startswith(f"error: {bad}:{line}: at robots.A1.subtasks[2].tagret: "
                               "unknown field 'tagret'"), lines[0]
    assert r.stdout == ""


def test_cli_check_empty_and_missing_files(tmp_path):
    empty = write(tmp_path, "empty", "")
    r = _cli("check", str(empty))
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert r.stderr.strip() == f"error: {empty}: the file is empty; a task needs name, robots " \
                               "and objects"
    r = _cli("check", "no-such-task")
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert r.stderr.strip().startswith("error: ") and "no shipped task named" in r.stderr


@pytest.mark.parametrize("task", ["stacking", "assembly", "packing"])
def test_cli_check_shipped_tasks(task):
    assert task in task_names()
    r = _cli("check", task)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith(f"valid: {task}")
    assert r.stderr == ""


def test_cli_check_json(tmp_path):
    import json

    r = _cli("check", "assembly", "--json")
    assert r.returncode == 0, r.stderr
    info = json.loads(r.stdout)
    assert info["valid"] is True and info["robots"] == {"A1": 5, "A2": 3}


def test_cli_error_is_one_line_at_default_width(tmp_path):
    text = break_spec(STACKING, "{object: O2, pattern: pick-and-place, target: [0.0, 0.02, 0.02]",
                      "{object: O2, pattern: pick-and-place, tagret: [0.0, 0.02, 0.02]")
    r = _cli("check", str(write(tmp_path, "bad", text)), columns=80)
    assert r.returncode == 1
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_cli_error_with_markup_like_text_does_not_crash(tmp_path):
    bad = write(tmp_path, "markup", STACKING + '"x[/b]": 1\n')
    r = _cli("check", str(bad))
    assert r.returncode == 1
    assert "Traceback" not in r.stderr, r.stderr[-300:]
    assert "unknown field 'x[/b]'" in r.stderr


def test_cli_error_prints_brackets_verbatim(tmp_path):
    bad = write(tmp_path, "markup", STACKING + "mode[bold]x: 1\n")
    r = _cli("check", str(bad))
    assert r.returncode == 1
    assert "unknown field 'mode[bold]x'" in r.stderr, r.stderr


def test_cli_entry_point_if_installed(tmp_path):
    exe = Path(sys.executable).with_name("reactask")
    if not exe.exists():
        pytest.skip("no reactask entry point next to the interpreter")
    bad = write(tmp_path, "empty", "")
    r = subprocess.run([str(exe), "check", str(bad)], capture_output=True, text=True,
                       timeout=60, env=dict(os.environ, COLUMNS="400"))
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert r.stderr.startswith("error: ")
