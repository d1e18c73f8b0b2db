"""The one description of each spec format (reactask.specs.schema) and everything made from it:
the loaders' key sets, the JSON Schemas, docs/spec.md.

* every shipped task and scenario validates against its committed JSON Schema;
* the committed schemas and docs/spec.md are what the module generates now;
* the loader and the JSON Schema agree on every mapping: a document that uses every field is
  accepted by both; one unknown key, a missing required key, two of an exactly-one group are
  refused by both (an open mapping takes an unknown key in both);
* the ranges and defaults are the core's;
* the reference lists every field.
"""

from __future__ import annotations

import ast
import copy
import dataclasses
import re
from pathlib import Path
from typing import Any, Iterator

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from jsonschema import Draft202012Validator

from reactask.core.task import (OBJECT_RANGES, SAFETY_RANGES, TOLERANCE_RANGES, TRIGGER_RANGES,
                                ObjectSpec, RobotSpec, SafetyParams, SpecError, SubtaskSpec,
                                Tolerances, TriggerParams)
from reactask.specs import find_task, load_task, task_from_data
from reactask.specs import schema
from reactask.specs.colors import COLORS
from reactask.specs.scenario import (Expectation, PaperRowRef, Scenario, Trigger, check_scenario,
                                     load_scenario, scenario_from_data)

ROOT = Path(__file__).resolve().parents[1]
SPECS = ROOT / "src/reactask/specs"
KINDS: tuple[schema.Kind, ...] = ("task", "scenario")
REGENERATE = "regenerate with: python -m reactask.specs.schema"


def validator(kind: schema.Kind) -> Draft202012Validator:
    return Draft202012Validator(schema.json_schema(kind))


VALIDATORS = {k: validator(k) for k in KINDS}


def schema_errors(kind: schema.Kind, doc: Any) -> list[str]:
    return [f"{'/'.join(map(str, e.absolute_path))}: {e.message}"
            for e in VALIDATORS[kind].iter_errors(doc)]


def read(path: Path) -> Any:
    return yaml.safe_load(path.read_text(encoding="utf-8"))


# --------------------------------------------------------------------------------------------
# the shipped files
# --------------------------------------------------------------------------------------------

def shipped() -> list[tuple[str, Path]]:
    """Every shipped file of the two formats (an ablation file that is a scenario included)."""
    out = [("task", p) for p in sorted((SPECS / "tasks").glob("*.yaml"))]
    out += [("scenario", p) for p in sorted((SPECS / "scenarios").glob("*.yaml"))]
    for p in sorted((SPECS / "ablations").glob("*.yaml")):
        d = read(p)
        if isinstance(d, dict) and {"task", "steps"} <= set(d):
            out.append(("scenario", p))
    return out


SHIPPED = shipped()
FIXTURES = ([("task", p) for p in sorted((ROOT / "tests/tasks").glob("*.yaml"))]
            + [("scenario", p) for p in sorted((ROOT / "tests/scenarios").glob("*.yaml"))])


def test_the_shipped_files_are_found():
    kinds = [k for k, _ in SHIPPED]
    assert kinds.count("task") >= 3 and kinds.count("scenario") >= 13
    assert ("scenario", SPECS / "ablations/fig13.yaml") in SHIPPED  # a scenario, kept there
    assert ("scenario", SPECS / "ablations/ablations.yaml") not in SHIPPED  # another format


@pytest.mark.parametrize("kind", KINDS)
def test_the_schemas_are_valid_draft_2020_12(kind):
    s = schema.json_schema(kind)
    Draft202012Validator.check_schema(s)
    assert s["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    assert s["$id"] and s["title"]


@pytest.mark.parametrize("kind, path", SHIPPED + FIXTURES,
                         ids=[str(p.relative_to(ROOT)) for _, p in SHIPPED + FIXTURES])
def test_every_shipped_file_validates_against_its_schema(kind, path):
    assert schema_errors(kind, read(path)) == []


@pytest.mark.parametrize("kind, path", SHIPPED, ids=[p.name for _, p in SHIPPED])
def test_every_shipped_file_names_its_schema_on_its_first_line(kind, path):
    first = path.read_text(encoding="utf-8").splitlines()[0]
    assert first == f"# yaml-language-server: $schema=../schemas/{kind}.schema.json"
    assert (path.parent / first.split("=", 1)[1]).resolve().is_file()


def test_the_schema_line_moves_no_error_line(tmp_path):
    """A shipped file's first line is the schema comment: errors still name the file's lines."""
    text = (SPECS / "tasks/stacking.yaml").read_text(encoding="utf-8")
    lines = text.splitlines()
    at = next(i for i, line in enumerate(lines, start=1) if line.strip() == "speed: 0.3")
    p = tmp_path / "stacking.yaml"
    p.write_text(text.replace("    speed: 0.3\n", "    sped: 0.3\n"), encoding="utf-8")
    with pytest.raises(SpecError) as e:
        load_task(p)
    assert e.value.line == at and e.value.path == "robots.A1.sped", str(e.value)
    sc = (SPECS / "scenarios/S-c.yaml").read_text(encoding="utf-8")
    at = next(i for i, line in enumerate(sc.splitlines(), start=1) if line.startswith("paper:"))
    p = tmp_path / "S-c.yaml"
    p.write_text(sc.replace("paper:", "papers:", 1), encoding="utf-8")
    with pytest.raises(SpecError) as e:
        load_scenario(p)
    assert e.value.line == at and e.value.path == "papers", str(e.value)


@pytest.mark.parametrize("kind", KINDS)
def test_the_examples_in_the_reference_load_and_validate(kind):
    text = schema.TASK_EXAMPLE if kind == "task" else schema.SCENARIO_EXAMPLE
    doc = yaml.safe_load(text)
    assert schema_errors(kind, doc) == []
    if kind == "task":
        task_from_data(doc)
    else:
        check_scenario(scenario_from_data(doc), find_task(doc["task"]))


# --------------------------------------------------------------------------------------------
# the committed files are what the module generates
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("kind", KINDS)
def test_the_committed_json_schema_is_up_to_date(kind):
    p = SPECS / "schemas" / f"{kind}.schema.json"
    assert p.is_file(), f"{p} is missing; {REGENERATE}"
    assert p.read_text(encoding="utf-8") == schema.schema_text(kind), (
        f"{p.relative_to(ROOT)} is not what reactask.specs.schema generates; {REGENERATE}")


def test_docs_spec_md_is_up_to_date():
    p = ROOT / "docs/spec.md"
    text = p.read_text(encoding="utf-8")
    assert schema.generated_block(text) is not None, f"docs/spec.md has no generated part; " \
                                                     f"{REGENERATE}"
    assert schema.generated_block(text) == schema.markdown(), (
        f"docs/spec.md is not what reactask.specs.schema generates; {REGENERATE}")
    assert "python -m reactask.specs.schema" in text
    assert schema.stale(ROOT) == [], REGENERATE


def test_write_all_regenerates_the_three_files_and_keeps_the_hand_written_text(tmp_path):
    changed = schema.write_all(tmp_path)
    assert sorted(p.relative_to(tmp_path).as_posix() for p in changed) == [
        "docs/spec.md", "src/reactask/specs/schemas/scenario.schema.json",
        "src/reactask/specs/schemas/task.schema.json"]
    assert schema.write_all(tmp_path) == [] and schema.stale(tmp_path) == []
    doc = tmp_path / "docs/spec.md"
    doc.write_text("# Mine\n\nMy words.\n\n" + schema.BEGIN + "\nold\n" + schema.END
                   + "\n\nMore of mine.\n", encoding="utf-8")
    assert schema.stale(tmp_path) == [doc]
    assert schema.main(["--check", "--root", str(tmp_path)]) == 1
    assert schema.main(["--root", str(tmp_path)]) == 0
    text = doc.read_text(encoding="utf-8")
    assert text.startswith("# Mine\n\nMy words.\n\n" + schema.BEGIN)
    assert text.endswith(schema.END + "\nMore of mine.\n")
    assert schema.generated_block(text) == schema.markdown()
    assert schema.main(["--check", "--root", str(tmp_path)]) == 0


def test_the_schema_module_imports_only_the_core_and_the_standard_library():
    """(and the colour list, a leaf module that imports nothing of reactask)"""
    import sys

    tree = ast.parse((SPECS / "schema.py").read_text(encoding="utf-8"))
    for n in ast.walk(tree):
        if isinstance(n, ast.ImportFrom) and n.level:
            assert n.module in ("core.task", "core.types", "colors"), n.module
        elif isinstance(n, (ast.Import, ast.ImportFrom)):
            names = [a.name for a in n.names] if isinstance(n, ast.Import) else [n.module]
            for name in names:
                assert name.split(".")[0] in sys.stdlib_module_names, name
    colors = ast.parse((SPECS / "colors.py").read_text(encoding="utf-8"))
    assert not [n for n in ast.walk(colors) if isinstance(n, ast.ImportFrom) and n.level]


# --------------------------------------------------------------------------------------------
# the loader and the JSON Schema agree, mapping by mapping
# --------------------------------------------------------------------------------------------

def _params(cls: type) -> str:
    return "{" + ", ".join(f"{f.name}: {f.default}" for f in dataclasses.fields(cls)) + "}"


# Every field of the task format, at least once (the reaction's matrix in TASK_2).
TASK_FULL = f"""\
name: everything
description: Every field of the task format.
humans:
  H: {{start: [0.0, 0.75, 0.25]}}
tolerances: {_params(Tolerances)}
trigger: {_params(TriggerParams)}
safety: {_params(SafetyParams)}
reaction:
  name: mine
  truth_table:
    - {{f: '1,1', phase: 3}}
    - {{f: '1,0', phase: 2}}
    - {{f: '0,-', phase: 1}}
workspace:
  table: {{center: [0.0, 0.1, -0.02], size: [1.2, 0.8, 0.04], color: white}}
  fixtures:
    box: {{position: [0.0, 0.08, 0.015], size: [0.34, 0.18, 0.03], color: brown}}
objects:
  O1: {{position: [-0.22, 0.14, 0.02], orientation: [1, 0, 0, 0], handles: {{top: [0, 0, 0.02]}},
       present: true, size: [0.04, 0.04, 0.04], color: blue, shape: box, mass: 0.1}}
  O2: {{position: [-0.12, 0.22, 0.02], color: Yellow}}
  O3: {{position: [0.30, 0.24, 0.02], present: false}}
robots:
  A1:
    home: [-0.25, -0.12, 0.30]
    base: [-0.40, -0.30, 0.0]
    speed: 0.3
    start: {{while: "true"}}
    zone: {{min: [-1.0, -1.0, -0.1], max: [-0.5, 1.0, 1.5]}}
    subtasks:
      - {{object: O1, target: [-0.1, 0.02, 0.02], pattern: pick-and-place, handle: top,
         home: [-0.2, -0.1, 0.3], label: one, approach: {{while: "true"}}}}
      - {{object: O2, relative_to: O1, target: [0.0, 0.0, 0.04], pattern: hold,
         manipulate: {{until: "at_target(A2.1)"}}, leave: {{until: "true"}}}}
  A2:
    home: [0.25, -0.12, 0.30]
    base: [0.40, -0.30, 0.0]
    subtasks:
      - {{object: O3, target: [0.2, 0.1, 0.02], approach: "true"}}
"""

TASK_2 = TASK_FULL.replace("""reaction:
  name: mine
  truth_table:
    - {f: '1,1', phase: 3}
    - {f: '1,0', phase: 2}
    - {f: '0,-', phase: 1}
""", "reaction: {matrix: 2}\n")

# Every field of the scenario format, at least once (it runs on TASK_FULL).
SCENARIO_FULL = """\
name: everything
task: everything
human: H
description: Every field of the scenario format.
paper: nowhere
speed: 0.5
motion: minimum_jerk
steps:
  - when: {agent: A1, subtask: 1, phase: approach, mode: AM, time: 0.5, after: 0.0,
           reaction: 0.2, sees: {gripper_on: O1, carrying: O1, robot_near: 0.5,
                                 robot_away: 0.1, robot_stopped: true}}
    patience: 5.0
    actions:
      - {enter: null}
      - {move: O1.top, speed: 0.3}
      - {grasp: O1}
      - {release: null}
      - {add: O3}
      - {wait: 0.5}
      - {exit: null}
    otherwise: [{move: O1}, exit]
  - when: A1.1 manipulate
    actions: [enter, {move: A1.1.target}, {move: [0.0, 0.3, 0.1]}, release, exit]
expect:
  success: true
  cut:
    - {agent: A1, subtask: 1, features: [1, 0, 1, 0], cut_phase: 2, next_subtask: 2,
       paper: {features: [1, 0, 1, 0], cut_phase: 2}}
rows:
  row-1: {agent: A1, subtask: 1, nth: 1}
"""

DOCS = {"task": [yaml.safe_load(TASK_FULL), yaml.safe_load(TASK_2)],
        "scenario": [yaml.safe_load(SCENARIO_FULL)]}
SPEC = task_from_data(DOCS["task"][0])


def load(kind: schema.Kind, doc: Any) -> None:
    """What `reactask check` does with a file of this kind (raises SpecError)."""
    if kind == "task":
        task_from_data(doc)
    else:
        check_scenario(scenario_from_data(doc), SPEC)


def loader_error(kind: schema.Kind, doc: Any) -> SpecError | None:
    try:
        load(kind, doc)
    except SpecError as e:
        return e
    return None


def assert_both_accept(kind: schema.Kind, doc: Any) -> None:
    assert loader_error(kind, doc) is None, str(loader_error(kind, doc))
    assert schema_errors(kind, doc) == []


def assert_both_refuse(kind: schema.Kind, doc: Any) -> SpecError:
    err = loader_error(kind, doc)
    assert err is not None, "the loader accepts it"
    assert schema_errors(kind, doc), f"the JSON Schema accepts it (the loader: {err})"
    return err


def instances(data: Any, address: str) -> Iterator[tuple[str, dict]]:
    """The mappings at an address (``robots.*.subtasks[]``) of a document, with the loader's
    path of each (``robots.A1.subtasks[2]``)."""
    steps = re.findall(r"\[\]|[^.\[\]]+", address)

    def walk(d: Any, path: str, rest: list[str]) -> Iterator[tuple[str, Any]]:
        if not rest:
            yield path, d
            return
        step, more = rest[0], rest[1:]
        if step == "*" and isinstance(d, dict):
            for k, v in d.items():
                yield from walk(v, f"{path}.{k}" if path else str(k), more)
        elif step == "[]" and isinstance(d, list):
            for n, v in enumerate(d, start=1):
                yield from walk(v, f"{path}[{n}]", more)
        elif isinstance(d, dict) and step in d:
            yield from walk(d[step], f"{path}.{step}" if path else step, more)

    for path, d in walk(data, "", steps):
        if isinstance(d, dict):
            yield path, d


ADDRESSES: list[tuple[schema.Kind, str]] = [(kind, a) for kind in KINDS
                                            for a in schema.addresses(kind)]


IDS = [f"{k}:{a or 'top'}" for k, a in ADDRESSES]


def first(kind: schema.Kind, address: str) -> tuple[int, str]:
    """(which document, the path) of the first mapping at an address in the full documents."""
    for n, doc in enumerate(DOCS[kind]):
        for path, _ in instances(doc, address):
            return n, path
    raise AssertionError(f"no {kind} document has a mapping at {address!r}")


def at(doc: Any, path: str) -> dict:
    d = doc
    for step in re.findall(r"\[\d+\]|[^.\[\]]+", path):
        d = d[int(step[1:-1]) - 1] if step.startswith("[") else d[step]
    return d


def edited(kind: schema.Kind, address: str) -> tuple[Any, dict, str]:
    """A copy of the first full document with a mapping at the address, that mapping, its
    path."""
    n, path = first(kind, address)
    doc = copy.deepcopy(DOCS[kind][n])
    return doc, at(doc, path), path


@pytest.mark.parametrize("kind", KINDS)
def test_the_full_documents_are_accepted_by_both(kind):
    for doc in DOCS[kind]:
        assert_both_accept(kind, doc)


@pytest.mark.parametrize("kind", KINDS)
def test_the_full_documents_use_every_field_of_the_schema(kind):
    """So that the tests below exercise every key: a field added to the schema must be added
    to the full documents too (and so be accepted by the loader)."""
    used: dict[int, set[str]] = {}
    for address, obj in schema.addresses(kind).items():
        for doc in DOCS[kind]:
            for _, d in instances(doc, address):
                used.setdefault(id(obj), set()).update(d)
    for address, obj in schema.addresses(kind).items():
        missing = obj.keys - used.get(id(obj), set())
        assert not missing, f"the full {kind} documents never use {sorted(missing)} at {address}"


@pytest.mark.parametrize("kind, address", ADDRESSES, ids=IDS)
def test_an_unknown_key_is_refused_by_both_or_taken_by_both_where_the_mapping_is_open(kind,
                                                                                      address):
    doc, d, path = edited(kind, address)
    d["zz_unknown"] = 1
    if schema.node(kind, address).open:
        assert_both_accept(kind, doc)
        return
    err = assert_both_refuse(kind, doc)
    assert err.path.startswith(path) and "zz_unknown" in str(err), str(err)


@pytest.mark.parametrize("kind, address", ADDRESSES, ids=IDS)
def test_the_loader_allows_exactly_the_schemas_keys(kind, address):
    """Each key of the schema's mapping is accepted where it is, alone of the optional ones
    (``keys`` is what the loader's unknown-field message lists)."""
    obj = schema.node(kind, address)
    assert schema.keys(kind, address) == obj.keys
    doc, d, path = edited(kind, address)
    d["zz_unknown"] = 1
    err = loader_error(kind, doc)
    if obj.open:
        assert err is None
        return
    assert err is not None
    for key in obj.keys:  # the loader's message names what it allows: the schema's keys
        assert re.search(rf"(^|[ ,;]){re.escape(key)}($|[ ,;)])", err.message), (key, err.message)
    if "expected one of" in err.message:  # ... and no other
        listed = err.message.split("expected one of ", 1)[1].split(", ")
        assert set(listed) == set(obj.keys), err.message


@pytest.mark.parametrize("kind, address, key", [
    (k, a, f) for k, a in ADDRESSES
    for f in schema.node(k, a).required], ids=lambda v: v or "top")
def test_a_missing_required_key_is_refused_by_both(kind, address, key):
    doc, d, _ = edited(kind, address)
    del d[key]
    assert_both_refuse(kind, doc)


# a value each key of an exactly-one group would take alone
ONE_OF_VALUES = {"while": "true", "until": "true", "matrix": 3,
                 "truth_table": [{"f": "-", "phase": 1}], "enter": None, "move": "O1",
                 "grasp": "O1", "release": None, "add": "O3", "wait": 1.0, "exit": None}


@pytest.mark.parametrize("kind, address", [(k, a) for k, a in ADDRESSES
                                           if schema.node(k, a).one_of])
def test_anything_but_exactly_one_of_a_group_is_refused_by_both(kind, address):
    obj = schema.node(kind, address)
    for key in obj.one_of:  # each alone: accepted
        doc, d, _ = edited(kind, address)
        for k in obj.one_of:
            d.pop(k, None)
        d[key] = ONE_OF_VALUES[key]
        assert_both_accept(kind, doc)
        d[next(k for k in obj.one_of if k != key)] = ONE_OF_VALUES[key]  # two: refused
        assert_both_refuse(kind, doc)
    doc, d, _ = edited(kind, address)  # none: refused
    for k in obj.one_of:
        d.pop(k, None)
    assert_both_refuse(kind, doc)


def test_the_rules_between_fields_hold_in_both():
    doc, d, _ = edited("scenario", "steps[].when")
    del d["agent"]  # subtask, phase and mode need it
    assert_both_refuse("scenario", doc)
    doc, d, _ = edited("scenario", "steps[]")
    del d["patience"]  # otherwise needs it
    assert_both_refuse("scenario", doc)
    d["otherwise"] = []  # ... unless it is empty
    assert_both_accept("scenario", doc)
    doc, d, _ = edited("scenario", "steps[].when.sees")
    d.clear()  # at least one sight
    assert_both_refuse("scenario", doc)


@pytest.mark.parametrize("kind, address, name", [
    (k, a, f.name) for k, a in ADDRESSES for f in schema.node(k, a).fields
    if isinstance(f.type, schema.Str) and f.type.enum])
def test_every_enum_value_is_accepted_and_no_other_by_both(kind, address, name):
    enum = schema.node(kind, address).field(name).type.enum
    for value in enum:
        doc, d, _ = edited(kind, address)
        d[name] = value
        assert_both_accept(kind, doc)
    doc, d, _ = edited(kind, address)
    d[name] = "no-such-" + name
    assert_both_refuse(kind, doc)


@pytest.mark.parametrize("value", [*COLORS, *(c.upper() for c in COLORS), "Blue", "bleu", ""])
def test_colours_agree(value):
    doc, d, _ = edited("task", "objects.*")
    d["color"] = value
    if value.lower() in COLORS:
        assert_both_accept("task", doc)
    else:
        assert_both_refuse("task", doc)


@settings(max_examples=60, deadline=None)
@given(where=st.sampled_from([(k, a) for k, a in ADDRESSES
                              if not schema.node(k, a).open]),
       key=st.text(min_size=1, max_size=12))
def test_any_unknown_key_is_refused_by_both(where, key):
    kind, address = where
    obj = schema.node(kind, address)
    doc, d, _ = edited(kind, address)
    if key in obj.keys:
        return
    d[key] = 1
    assert_both_refuse(kind, doc)


# --------------------------------------------------------------------------------------------
# the core's ranges and defaults
# --------------------------------------------------------------------------------------------

RANGES = [("tolerances", TOLERANCE_RANGES, Tolerances), ("trigger", TRIGGER_RANGES, TriggerParams),
          ("safety", SAFETY_RANGES, SafetyParams)]


@pytest.mark.parametrize("section, ranges, cls", RANGES, ids=[r[0] for r in RANGES])
def test_the_schemas_ranges_are_the_cores(section, ranges, cls):
    props = schema.json_schema("task")["$defs"][section]["properties"]
    assert set(props) == set(ranges) == {f.name for f in dataclasses.fields(cls)}
    for name, (lo, hi, lo_open, unit, why) in ranges.items():
        p = props[name]
        assert p["type"] == "number" and p["maximum"] == hi
        assert p.get("exclusiveMinimum" if lo_open else "minimum") == lo
        assert ("minimum" if lo_open else "exclusiveMinimum") not in p
        assert unit in p["description"] and why in p["description"]
        assert p["default"] == getattr(cls(), name)


def test_the_object_mass_range_is_the_cores():
    p = schema.json_schema("task")["$defs"]["object"]["properties"]["mass"]
    lo, hi, lo_open, unit, why = OBJECT_RANGES["mass"]
    number = next(a for a in p["anyOf"] if a.get("type") == "number")
    assert number["maximum"] == hi and number["exclusiveMinimum" if lo_open else "minimum"] == lo


def _outside(lo: float, hi: float, lo_open: bool) -> list[float]:
    return [lo if lo_open else lo - max(abs(lo) * 0.01, 1e-6), hi + max(abs(hi) * 0.01, 1e-6)]


@pytest.mark.parametrize("section, name", [(s, n) for s, r, _ in RANGES for n in r]
                         + [("objects.*", "mass")])
def test_a_value_outside_a_cores_range_is_refused_by_both(section, name):
    ranges = {s: r for s, r, _ in RANGES} | {"objects.*": OBJECT_RANGES}
    lo, hi, lo_open, _, _ = ranges[section][name]
    for value in _outside(lo, hi, lo_open):
        doc, d, _ = edited("task", section)
        d[name] = value
        err = assert_both_refuse("task", doc)
        assert "outside the safe range" in err.message or "positive" in err.message, str(err)
    doc, d, _ = edited("task", section)
    d[name] = hi  # the bound itself (another field's rule may still refuse it in the loader)
    assert schema_errors("task", doc) == []


def _json_default(cls: Any, name: str) -> Any:
    f = cls.__dataclass_fields__[name]
    v = f.default if f.default is not dataclasses.MISSING else f.default_factory()
    v = getattr(v, "value", v)
    return list(v) if isinstance(v, tuple) else v


@pytest.mark.parametrize("kind, address, name, cls, attr", [
    ("task", "objects.*", "orientation", ObjectSpec, "orientation"),
    ("task", "objects.*", "size", ObjectSpec, "size"),
    ("task", "objects.*", "present", ObjectSpec, "present"),
    ("task", "objects.*", "color", ObjectSpec, "color"),
    ("task", "objects.*", "shape", ObjectSpec, "shape"),
    ("task", "robots.*", "speed", RobotSpec, "speed"),
    ("task", "robots.*.subtasks[]", "pattern", SubtaskSpec, "pattern"),
    ("scenario", "", "speed", Scenario, "speed"),
    ("scenario", "", "motion", Scenario, "motion"),
    ("scenario", "", "description", Scenario, "description"),
    ("scenario", "steps[].when", "reaction", Trigger, "reaction"),
    ("scenario", "expect", "success", Expectation, "success"),
    ("scenario", "rows.*", "nth", PaperRowRef, "nth"),
])
def test_the_defaults_are_the_dataclasses(kind, address, name, cls, attr):
    assert schema.node(kind, address).field(name).default == _json_default(cls, attr)


def test_the_scenario_words_come_from_the_schema():
    from reactask.specs import scenario

    assert scenario.ACTIONS == schema.node("scenario", "steps[].actions[]").one_of
    assert scenario.SEES == schema.node("scenario", "steps[].when.sees").names
    assert scenario.PHASES == schema.PHASES
    assert scenario.MOTIONS == ("constant", "minimum_jerk")


def test_addresses_and_keys():
    assert schema.keys("task", "robots.*.subtasks[]") == {
        "object", "target", "pattern", "handle", "home", "relative_to", "approach",
        "manipulate", "leave", "label"}
    assert schema.keys("task", "robots.*.start") == {"while", "until"}
    assert schema.keys("scenario", "steps[].otherwise[]") == schema.keys("scenario",
                                                                          "steps[].actions[]")
    for kind in KINDS:  # one JSON Schema definition per mapping
        objs = {id(o): o for o in schema.addresses(kind).values()}
        assert len({o.name for o in objs.values()}) == len(objs)
        defs = schema.json_schema(kind)["$defs"]
        assert {o.name for o in objs.values()} - {schema.root(kind).name} <= set(defs)
    with pytest.raises(KeyError, match="no mapping at 'robots.A1'"):
        schema.keys("task", "robots.A1")
    with pytest.raises(ValueError, match="no format"):
        schema.keys("recipe", "")


# --------------------------------------------------------------------------------------------
# the reference
# --------------------------------------------------------------------------------------------

def _sections(text: str) -> dict[str, str]:
    """docs/spec.md's sections by heading."""
    parts = re.split(r"^(#{2,3} .*)$", text, flags=re.M)
    return {parts[i].strip(): parts[i + 1] for i in range(1, len(parts) - 1, 2)}


def test_the_reference_lists_every_field_under_its_mapping():
    text = (ROOT / "docs/spec.md").read_text(encoding="utf-8")
    assert "\n## Task specs\n" in text and "\n## Scenarios\n" in text
    tasks, scenarios = text.split("\n## Task specs\n", 1)[1].split("\n## Scenarios\n", 1)
    for kind, part in (("task", tasks), ("scenario", scenarios)):
        sections = _sections(part)
        seen: set[int] = set()
        for address, obj in schema.addresses(kind).items():
            if id(obj) in seen:
                assert f"`{address}`" in part, address  # listed under "Also at"
                continue
            seen.add(id(obj))
            head = "### Top level" if not address else f"### `{address}`"
            (section,) = [s for h, s in sections.items() if h.startswith(head + ":")] or [""]
            assert section, f"no section {head!r} in docs/spec.md"
            assert obj.title.split(":")[0] in section
            for f in obj.fields:
                assert f"| `{f.name}` |" in section, (address, f.name)
    sections = _sections(tasks)
    for section, ranges, _ in RANGES:
        body = sections[f"### `{section}`: {section}"]
        for name, (lo, hi, lo_open, unit, why) in ranges.items():
            row = next(line for line in body.splitlines() if line.startswith(f"| `{name}` |"))
            assert f"{'(' if lo_open else '['}{lo:g}, {hi:g}] {unit}" in row and why in row


# (mapping, field) that the loader takes whatever they hold: text it reads with str() (the JSON
# Schema asks for a string), the map form of the plain actions (whose value nobody reads), and
# what an expected cut-point holds besides agent, features and cut_phase (compared with a run's
# cut-points, never checked: the JSON Schema gives their types)
LENIENT = {("task", "description"), ("scenario", "description"), ("scenario", "paper"),
           ("reaction", "name"), ("action", "enter"), ("action", "release"), ("action", "exit"),
           ("cut", "subtask"), ("cut", "next_subtask"), ("cut", "paper"),
           ("paper_cut", "features"), ("paper_cut", "cut_phase")}


@pytest.mark.parametrize("kind, address, name", [
    (k, a, f.name) for k, a in ADDRESSES for f in schema.node(k, a).fields])
def test_the_loader_reads_every_key_of_the_schema(kind, address, name):
    """A key of the schema that the loader allowed but never read would be accepted with any
    value: a value of no type the schema gives is refused by both (but for LENIENT)."""
    doc, d, _ = edited(kind, address)
    obj = schema.node(kind, address)
    if name in obj.one_of:  # alone of its group
        for k in obj.one_of:
            d.pop(k, None)
    d[name] = [["x"]]
    if (obj.name, name) in LENIENT:
        assert loader_error(kind, doc) is None
        if not isinstance(schema.node(kind, address).field(name).type, schema.Anything):
            assert schema_errors(kind, doc)
        return
    assert_both_refuse(kind, doc)
