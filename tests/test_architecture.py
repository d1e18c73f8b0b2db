"""The layers: imports point toward the core, and the core does no I/O."""

import ast
import subprocess
import sys
from pathlib import Path

import reactask.core

SRC = Path(reactask.core.__file__).resolve().parents[1]

# What each layer may import from reactask (besides itself).
ALLOWED = {
    "core": set(),
    "specs": {"core"},
    "analysis": {"core", "specs"},
    "worlds": {"core", "specs"},
    "eval": {"core", "specs", "worlds", "baselines", "deploy", "record"},
    "baselines": {"core"},
    "viz": set(),
    # adapters to the outside: the wire schema and Zenoh node, logs and live view, perception
    "deploy": {"core", "specs", "worlds", "record"},
    "record": {"core", "specs", "deploy"},
    "perception": {"core"},
    "cli": {"core", "specs", "analysis", "worlds", "eval", "viz", "baselines", "deploy",
            "record", "perception"},
}
CORE_THIRD_PARTY = {"numpy"}
STDLIB_OK = {"__future__", "copy", "dataclasses", "enum", "itertools", "math", "re", "typing",
             "collections", "numbers"}


def imports(path: Path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield 0, a.name
        elif isinstance(node, ast.ImportFrom):
            yield node.level, node.module or ""


def layer_of(level: int, module: str, here: str) -> str | None:
    """The reactask layer an import refers to, or None for a third-party/stdlib module."""
    if level == 0:
        parts = module.split(".")
        return parts[1] if parts[0] == "reactask" and len(parts) > 1 else None
    if level == 1:
        return here
    return module.split(".")[0] if module else None


def test_imports_point_toward_the_core():
    for layer, allowed in ALLOWED.items():
        for path in (SRC / layer).glob("*.py"):
            for level, module in imports(path):
                target = layer_of(level, module, layer)
                if target is None or target == layer:
                    continue
                assert target in allowed, f"{path.name} ({layer}) imports {target}"


def test_the_core_imports_numpy_and_nothing_that_does_io():
    for path in (SRC / "core").glob("*.py"):
        for level, module in imports(path):
            if level:
                continue
            top = module.split(".")[0]
            assert top in CORE_THIRD_PARTY | STDLIB_OK, f"core/{path.name} imports {module}"
    code = ("import sys, reactask.core; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in "
            "{'yaml','matplotlib','typer','rich','py_trees','socket','zenoh','mujoco'}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_public_api_of_the_core_is_locked():
    assert sorted(reactask.core.__all__) == sorted([
        "CoefficientMatrix", "CollabTerm", "Decision", "Engine", "EngineOptions", "EngineState",
        "ExprError",
        "HumanSpec", "HumanView", "MatrixError", "Mode", "ModeSwitch", "ObjectSpec", "Observation",
        "ObservationError", "Pattern", "Phase", "Presence", "RobotSpec", "RobotState",
        "SafetyParams", "SpecError", "SubtaskSpec", "TABLE_I", "TaskModel", "TaskSpec", "Tick", "Tolerances",
        "TriggerParams", "builtin_matrix", "parse",
    ])
    for name in reactask.core.__all__:
        assert hasattr(reactask.core, name)


def test_text_output_needs_no_plotting_library():
    code = ("import sys; from reactask.viz import text_summary; import reactask.cli.main; "
            "print('matplotlib' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
