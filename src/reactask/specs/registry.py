"""The shipped tasks, by name (``reactask tasks``), and name-or-path resolution."""

from __future__ import annotations

from pathlib import Path

from ..core.task import SpecError, TaskSpec
from .loader import load_task

TASKS_DIR = Path(__file__).parent / "tasks"


def task_names() -> list[str]:
    """Names of the shipped tasks, in the paper's order."""
    order = ["stacking", "assembly", "packing"]
    found = sorted(p.stem for p in TASKS_DIR.glob("*.yaml"))
    return [n for n in order if n in found] + [n for n in found if n not in order]


def task_path(name: str) -> Path:
    """The YAML file of a shipped task."""
    p = TASKS_DIR / f"{name}.yaml"
    if not p.is_file():
        raise SpecError("", f"no shipped task named {name!r}; shipped tasks are "
                            f"{', '.join(task_names())} (or give a path to a .yaml file)")
    return p


def find_task(name_or_path: str | Path) -> TaskSpec:
    """Load a shipped task by name, or any task spec file by path."""
    s = str(name_or_path)
    if s.endswith((".yaml", ".yml")) or "/" in s or Path(s).is_file():
        return load_task(s)
    return load_task(task_path(s))


def _is_path(s: str) -> bool:
    return s.endswith((".yaml", ".yml")) or "/" in s


def scenario_task(scenario) -> TaskSpec:
    """The task a scenario is written for: its ``task:`` as a shipped name, or as a spec file
    (a relative path is read from the scenario file's own folder, as a user keeps the two side
    by side)."""
    ref = scenario.task
    if _is_path(ref):
        p = Path(ref)
        if not p.is_absolute() and scenario.source:
            beside = Path(scenario.source).parent / p
            if beside.is_file() or not p.is_file():
                p = beside
        return load_task(p)
    return find_task(ref)


def same_task(scenario, spec: TaskSpec) -> bool:
    """The scenario's ``task:`` names ``spec`` (by name, or as a file holding a task of that
    name)."""
    if _is_path(scenario.task):
        return scenario_task(scenario).name == spec.name
    return scenario.task == spec.name


SCENARIOS_DIR = Path(__file__).parent / "scenarios"


def scenario_names(task: str | None = None) -> list[str]:
    """Names of the shipped scenarios (optionally only those for one task)."""
    from .scenario import load_scenario

    out = []
    for p in sorted(SCENARIOS_DIR.glob("*.yaml")):
        if task is None or load_scenario(p).task == task:
            out.append(p.stem)
    return out


def find_scenario(name_or_path: str | Path):
    """Load a shipped scenario by name, or any scenario file by path."""
    from .scenario import load_scenario

    s = str(name_or_path)
    if s.endswith((".yaml", ".yml")) or "/" in s:
        return load_scenario(s)
    p = SCENARIOS_DIR / f"{s}.yaml"
    if not p.is_file():
        raise SpecError("", f"no shipped scenario named {s!r}; shipped scenarios are "
                            f"{', '.join(scenario_names())} (or give a path to a .yaml file)")
    return load_scenario(p)


def is_shipped(source: str | Path | None) -> bool:
    """A spec or scenario loaded from the shipped files (``source`` None: built in code from
    shipped data), not a user's copy elsewhere."""
    if source is None:
        return True
    folder = Path(source).resolve().parent
    return folder in (TASKS_DIR.resolve(), SCENARIOS_DIR.resolve())
