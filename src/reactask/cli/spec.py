"""Spec commands: list the shipped tasks and scenarios, check a file, and (static analysis of a
spec, before any cell runs) its schema, its verification and its graph."""

from __future__ import annotations

import enum
import json
import sys
from pathlib import Path
from typing import Optional

import typer
from rich.table import Table
from rich.text import Text

from ..core.task import SpecError
from .app import app
from .common import UserError, err, find_task, finish, json_option, out, status


@app.command(rich_help_panel="Specs")
def tasks(json_: bool = json_option()) -> None:
    """List the shipped tasks (the paper's three)."""
    from ..specs import task_names, task_path

    rows = []
    for name in task_names():
        spec = find_task(name)
        rows.append({"name": name, "spec": str(task_path(name)),
                     "robots": {r.name: len(r.subtasks) for r in spec.robots},
                     "humans": [h.name for h in spec.humans],
                     "description": spec.description})

    def text() -> None:
        t = Table("task", "robots (subtasks)", "humans", "spec")
        for r in rows:
            t.add_row(r["name"], ", ".join(f"{k} ({v})" for k, v in r["robots"].items()),
                      ", ".join(r["humans"]), r["spec"])
        out.print(t)

    finish(rows, json_, text)


@app.command(rich_help_panel="Specs")
def scenarios(task: Optional[str] = typer.Option(None, help="Only this task's scenarios."),
              json_: bool = json_option()) -> None:
    """List the shipped scenarios (the interaction cases of Sec. V.B)."""
    from ..specs import find_scenario, scenario_names

    rows = []
    for name in scenario_names(task):
        sc = find_scenario(name)
        rows.append({"name": name, "task": sc.task, "paper": sc.paper,
                     "description": sc.description})

    def text() -> None:
        t = Table("scenario", "task", "paper", "what the person does")
        for r in rows:
            t.add_row(r["name"], r["task"], r["paper"], r["description"])
        out.print(t)

    finish(rows, json_, text)


def _task_spec(name_or_path: str, command: str):
    """The task spec ``verify`` or ``graph`` works on; a scenario given instead is named as
    one, with its task."""
    if Path(name_or_path).is_file() and _is_scenario(name_or_path):
        from ..specs import find_scenario

        sc = find_scenario(name_or_path)
        raise UserError(f"{name_or_path} is a scenario (a scripted person for task "
                        f"{sc.task!r}); {command} takes a task spec: reactask {command} "
                        f"{sc.task}")
    return find_task(name_or_path)


def _is_scenario(name_or_path: str) -> bool:
    """A file with ``task`` and ``steps`` at the top, or a shipped scenario's name."""
    from ..specs.registry import SCENARIOS_DIR, TASKS_DIR

    p = Path(name_or_path)
    if p.is_file():
        from ..specs.loader import read_document

        try:  # with the loader's limits: a hostile file must not hang or crash this peek
            d, _ = read_document(p, "")
        except SpecError:
            return False  # the task loader reports the problem with its line
        return isinstance(d, dict) and "steps" in d and "robots" not in d
    return (not (TASKS_DIR / f"{name_or_path}.yaml").is_file()
            and (SCENARIOS_DIR / f"{name_or_path}.yaml").is_file())


@app.command(rich_help_panel="Specs")
def check(spec: str = typer.Argument(..., help="A task spec or scenario file (.yaml), or a "
                                               "shipped name."),
          task: Optional[str] = typer.Option(None, "--task", help="For a scenario: check it "
                                             "against this task instead of its own 'task'."),
          json_: bool = json_option()) -> None:
    """Validate a task spec or a scenario (exit 0 when valid, 1 with file:line and why).

    A scenario is checked against its task (its names, triggers and points)."""
    if _is_scenario(spec):
        from ..specs import find_scenario, scenario_task
        from ..specs.scenario import check_scenario

        sc = find_scenario(spec)
        t = find_task(task) if task else scenario_task(sc)
        check_scenario(sc, t)
        info = {"valid": True, "kind": "scenario", "name": sc.name, "task": t.name,
                "steps": len(sc.steps), "actions": sum(len(st.actions) for st in sc.steps),
                "expected_cuts": len(sc.expect.cut)}
        finish(info, json_, lambda: out.print(
            f"[green]valid[/green]: scenario {sc.name} on task {t.name} — {info['steps']} "
            f"steps, {info['actions']} actions, {info['expected_cuts']} expected cut-points"))
        return
    s = find_task(spec)
    info = {"valid": True, "kind": "task", "name": s.name,
            "robots": {r.name: len(r.subtasks) for r in s.robots},
            "humans": [h.name for h in s.humans], "objects": [o.name for o in s.objects],
            "reaction": s.reaction.name}
    finish(info, json_, lambda: out.print(
        f"[green]valid[/green]: {s.name} — robots "
        + ", ".join(f"{k} ({v} subtasks)" for k, v in info["robots"].items())
        + f"; {len(info['objects'])} objects; Ω_H = {s.reaction.name}"))




class Format(str, enum.Enum):
    task = "task"
    scenario = "scenario"


@app.command(rich_help_panel="Specs")
def schema(kind: Format = typer.Argument(..., help="task or scenario."),
           out_file: Optional[Path] = typer.Option(None, "--out", help="Write it to this file "
                                                   "instead of stdout.")) -> None:
    """Print the JSON Schema of the task or the scenario format (docs/spec.md is its reference).

    Editors complete and check a spec with it: the shipped files start with
    ``# yaml-language-server: $schema=...``."""
    from ..specs.schema import json_schema

    text = json.dumps(json_schema(kind.value), indent=2, ensure_ascii=False) + "\n"
    if out_file is None:
        sys.stdout.write(text)
        return
    try:
        out_file.write_text(text, encoding="utf-8")
    except OSError as e:
        raise UserError(f"cannot write {out_file}: {e}") from None
    err.print(f"schema: {out_file}", highlight=False, markup=False)


@app.command(rich_help_panel="Specs")
def verify(spec: str = typer.Argument(..., help="A shipped task name or a spec file."),
           interventions: int = typer.Option(1, "--interventions", "-i",
                                             help="People's interventions per trace (take, "
                                                  "move away, hand over, do a subtask, add)."),
           max_states: int = typer.Option(200_000, "--max-states",
                                          help="Give up (and say so) beyond this many states."),
           json_: bool = json_option()) -> None:
    """Search the task's abstract state space for deadlocks, zone overlaps and unreachable
    phases, before any cell runs.

    Exit 0 when nothing is found, 1 on any finding (each with the shortest trace that reaches
    it), 2 when the search stopped at --max-states before it was complete."""
    from ..analysis.verify import verify as run_verify

    if interventions < 0:
        raise UserError(f"--interventions must be 0 or more, got {interventions}")
    if max_states < 1:
        raise UserError(f"--max-states must be at least 1, got {max_states}")
    s = _task_spec(spec, "verify")
    with status(f"exploring {s.name}…", json_=json_):
        report = run_verify(s, interventions=interventions, max_states=max_states)
    data = report.to_dict()

    def text() -> None:
        head = (f"{s.name}: {report.states} abstract states, up to {interventions} "
                f"intervention{'s' if interventions != 1 else ''}")
        if report.truncated:
            out.print(f"[yellow]{head}: stopped at --max-states {max_states}; the search is "
                      f"not complete[/yellow]", highlight=False)
        if not report.findings:
            if not report.truncated:
                out.print(f"[green]ok[/green]: {head}; no deadlock, zone overlap or "
                          f"unreachable phase", highlight=False)
            return
        out.print(f"{head}: {len(report.findings)} finding"
                  f"{'s' if len(report.findings) != 1 else ''}", highlight=False)
        for f in report.findings:
            out.print(Text.assemble((f.kind, "red"), ": ", f.message), highlight=False)
            for c in f.conditions:
                out.print(Text(f"    waits on: {c}"), highlight=False)
            if not f.trace:
                out.print(Text("    trace: (the initial state)"), highlight=False)
                continue
            out.print(Text(f"    the shortest trace ({len(f.trace)} events):"),
                      highlight=False)
            for n, event in enumerate(f.trace, start=1):
                out.print(Text(f"    {n:3d}. {event}"), highlight=False)

    finish(data, json_, text)
    if report.findings:
        raise typer.Exit(1)
    if report.truncated:
        raise typer.Exit(2)


@app.command(rich_help_panel="Specs")
def graph(spec: str = typer.Argument(..., help="A shipped task name or a spec file."),
          out_file: Optional[Path] = typer.Option(None, "--out", help="Draw it to this file "
                                                  "(.svg, .png or .pdf)."),
          json_: bool = json_option("Print the graph's nodes and edges as JSON.")) -> None:
    """Draw the task: per robot its subtasks as approach / manipulate / leave, the
    collaboration conditions as edges between phases of different robots, and the human agent
    matrix. Without --out, the graph as text."""
    from ..analysis.structure import task_graph

    s = _task_spec(spec, "graph")
    g = task_graph(s).to_dict()
    if out_file is not None:
        if out_file.suffix.lower() not in (".svg", ".png", ".pdf"):
            raise typer.BadParameter(f"a .svg, .png or .pdf file, got {out_file.name!r}",
                                     param_hint="'--out'")
        try:
            from ..viz.taskgraph import draw_task_graph
        except ImportError as e:
            raise UserError(f"drawing needs the viz extra (pip install 'reactask[viz]'): {e}"
                            ) from None
        try:
            draw_task_graph(g, out_file)
        except OSError as e:
            raise UserError(f"cannot write {out_file}: {e}") from None

    def text() -> None:
        if out_file is not None:
            out.print(f"graph: {out_file}", highlight=False, markup=False)
            return
        from ..viz.taskgraph import graph_text

        out.print(Text(graph_text(g)), highlight=False)

    finish(g, json_, text)
