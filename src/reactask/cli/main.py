"""The ``reactask`` command line. ``--json`` on every command for scripts; text otherwise.

Errors in user input (a bad spec, an unknown task, a malformed feature list) print one clear
line to stderr and exit 1; they never show a traceback.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any, Optional

import typer
from rich.console import Console
from rich.table import Table
from rich.text import Text

from ..core.reaction import MatrixError, builtin_matrix
from ..core.task import SpecError

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help="Human-aware reactive task planning of sequential robotic manipulation tasks.",
)
out = Console(soft_wrap=True)
err = Console(stderr=True, soft_wrap=True)


class UserError(Exception):
    """Wrong input from the user: printed as one line, exit code 1."""


def _emit(data: Any) -> None:
    sys.stdout.write(json.dumps(data, indent=2, ensure_ascii=False) + "\n")


def _task(name_or_path: str):
    from ..specs import find_task

    return find_task(name_or_path)


@app.command()
def tasks(json_: bool = typer.Option(False, "--json", help="Print JSON.")) -> None:
    """List the shipped tasks (the paper's three)."""
    from ..specs import task_names, task_path

    rows = []
    for name in task_names():
        spec = _task(name)
        rows.append({"name": name, "spec": str(task_path(name)),
                     "robots": {r.name: len(r.subtasks) for r in spec.robots},
                     "humans": [h.name for h in spec.humans],
                     "description": spec.description})
    if json_:
        _emit(rows)
        return
    t = Table("task", "robots (subtasks)", "humans", "spec")
    for r in rows:
        t.add_row(r["name"], ", ".join(f"{k} ({v})" for k, v in r["robots"].items()),
                  ", ".join(r["humans"]), r["spec"])
    out.print(t)


@app.command()
def scenarios(task: Optional[str] = typer.Option(None, help="Only this task's scenarios."),
              json_: bool = typer.Option(False, "--json", help="Print JSON.")) -> None:
    """List the shipped scenarios (the interaction cases of Sec. V.B)."""
    from ..specs import find_scenario, scenario_names

    rows = []
    for name in scenario_names(task):
        sc = find_scenario(name)
        rows.append({"name": name, "task": sc.task, "paper": sc.paper,
                     "description": sc.description})
    if json_:
        _emit(rows)
        return
    t = Table("scenario", "task", "paper", "what the person does")
    for r in rows:
        t.add_row(r["name"], r["task"], r["paper"], r["description"])
    out.print(t)


@app.command()
def check(spec: str = typer.Argument(..., help="A task spec file (.yaml) or a shipped name."),
          json_: bool = typer.Option(False, "--json", help="Print JSON.")) -> None:
    """Validate a task spec; exit 0 when valid, 1 with the reason when not."""
    s = _task(spec)
    info = {"valid": True, "name": s.name, "robots": {r.name: len(r.subtasks) for r in s.robots},
            "humans": [h.name for h in s.humans], "objects": [o.name for o in s.objects],
            "reaction": s.reaction.name}
    if json_:
        _emit(info)
    else:
        out.print(f"[green]valid[/green]: {s.name} — robots "
                  + ", ".join(f"{k} ({v} subtasks)" for k, v in info["robots"].items())
                  + f"; {len(info['objects'])} objects; Ω_H = {s.reaction.name}")


def _features(text: str) -> list[int]:
    parts = [p.strip() for p in text.replace(" ", ",").split(",") if p.strip()]
    if not 2 <= len(parts) <= 4 or any(p not in ("0", "1") for p in parts):
        raise UserError(f"--features takes 2 to 4 comma-separated 0/1 values (f1,f2[,f3[,f4]]),"
                        f" got {text!r}")
    return [int(p) for p in parts]


@app.command()
def reaction(
    matrix: int = typer.Option(3, "--matrix", "-m", help="Ω_H^1, Ω_H^2 or Ω_H^3 (Eq. 14-16)."),
    features: Optional[str] = typer.Option(None, "--features", "-f",
                                           help="f1,f2[,f3[,f4]] as 0/1 (Sec. IV.B)."),
    case: Optional[str] = typer.Option(None, "--case", "-c",
                                       help="A row of Tables II-IV, e.g. 'S-(c)' or 'A-(c)-A2'."),
    printed: bool = typer.Option(False, "--printed",
                                 help="Use Eq. (15)/(16) exactly as printed (see paper-notes)."),
    json_: bool = typer.Option(False, "--json", help="Print JSON."),
) -> None:
    """The cut-point phase j* that a human agent coefficient matrix gives for features f."""
    if matrix not in (1, 2, 3):
        raise UserError(f"--matrix must be 1, 2 or 3, got {matrix}")
    if (features is None) == (case is None):
        raise UserError("give either --features f1,f2[,f3[,f4]] or --case NAME")
    m = builtin_matrix(matrix, literal=printed)
    row = None
    if case is not None:
        from ..specs.paper_tables import find_row

        try:
            row = find_row(case)
        except KeyError as e:
            raise UserError(str(e.args[0])) from None
        f = list(row.features)
    else:
        f = _features(features or "")
        if len(f) < m.n_features:
            raise UserError(f"Ω_H^{matrix} reads {m.n_features} features (f1..f{m.n_features}),"
                            f" got {len(f)}")
    diag = list(m.diag(f))
    j = m.phase(f)
    result: dict[str, Any] = {"omega_h": diag, "phase": j}
    if row is not None:
        pd, pj = row.printed[matrix]
        result.update({"case": row.case, "table": row.table, "features": list(row.features),
                       "paper": {"omega_h": list(pd), "phase": pj}})
    if json_:
        _emit(result)
        return
    names = {1: "approach", 2: "manipulate", 3: "leave"}
    label = f"{row.case} " if row else ""
    out.print(f"{label}f = {f}  diag(Ω_H^{matrix}) = {diag}  j* = {j} ({names[j]})")
    if row is not None and (tuple(diag), j) != row.printed[matrix]:
        pd, pj = row.printed[matrix]
        out.print(f"[yellow]the paper prints {list(pd)}/{pj} here; see docs/paper-notes.md"
                  f"[/yellow]")


@app.command()
def run(
    task: str = typer.Argument(..., help="A shipped task name or a spec file."),
    scenario: Optional[str] = typer.Option(None, "--scenario", "-s",
                                           help="A shipped scenario name or a scenario file."),
    world: str = typer.Option("kinematic", help="The world to run in: kinematic (default) or "
                                                "mujoco (physics; needs the sim extra)."),
    json_: bool = typer.Option(False, "--json", help="Print the result as JSON."),
    png: Optional[Path] = typer.Option(None, "--png", help="Write the Gantt chart here."),
    max_time: float = typer.Option(240.0, help="Simulated seconds before giving up."),
    dt: float = typer.Option(0.01, help="Control period, in seconds."),
    seed: int = typer.Option(0, help="Seed for the world's noise."),
    hand_noise: float = typer.Option(
        0.0, help="Standard deviation of the tracked hand's noise, in metres."),
) -> None:
    """Run a task, alone or with a scripted person, and report its timeline."""
    from ..eval.runner import run_episode
    from ..specs import find_scenario

    if world not in ("kinematic", "mujoco"):
        raise UserError(f"unknown world {world!r}; available: kinematic, mujoco")
    spec = _task(task)
    sc = find_scenario(scenario) if scenario else None
    if sc is not None and sc.task != spec.name:
        raise UserError(f"scenario {sc.name!r} is written for task {sc.task!r}, not "
                        f"{spec.name!r}")
    world_obj = None
    if world == "mujoco":
        try:
            from ..worlds.mujoco.world import MujocoWorld
        except ImportError as e:
            raise UserError(f"the mujoco world needs the sim extra (pip install "
                            f"'reactask[sim]'): {e}") from None
        world_obj = MujocoWorld(spec, sc, dt=dt, seed=seed, hand_noise=hand_noise)
    quiet = json_ or not err.is_terminal
    if quiet:
        result = run_episode(spec, sc, dt=dt, max_time=max_time, seed=seed,
                             hand_noise=hand_noise, world=world_obj)
    else:
        with err.status("running…") as status:
            result = run_episode(spec, sc, dt=dt, max_time=max_time, seed=seed,
                                 hand_noise=hand_noise, world=world_obj,
                                 progress=lambda t: status.update(f"simulated {t:6.1f} s"))
    data = result.to_json()
    if png is not None:
        from ..viz import gantt, save

        save(gantt(data), png)
    if json_:
        _emit(data)
    else:
        from ..viz import text_summary

        out.print(text_summary(data), highlight=False)
        m = data["metrics"]
        out.print("metrics: " + ", ".join(
            f"{k}={v}" for k, v in m.items() if k != "idle_time")
            + "; idle " + ", ".join(f"{a} {v:.1f} s" for a, v in m["idle_time"].items()),
            highlight=False)
        if result.failure:
            out.print(f"[red]{result.failure}[/red]")
        if png is not None:
            out.print(f"chart: {png}")
    if not result.success:
        raise typer.Exit(2)


@app.command()
def bench(
    json_: bool = typer.Option(False, "--json", help="Print JSON."),
    repeats: int = typer.Option(5, help="Replays of each recorded episode."),
    quick: bool = typer.Option(False, help="A short run (scaling up to 100 robots)."),
) -> None:
    """Median engine step per paper task, against a py_trees tree, and a scaling series."""
    from ..eval.bench import format_bench, run_bench

    scaling = ((1, 10), (10, 10), (100, 10)) if quick else ((1, 10), (10, 10), (100, 10),
                                                             (1000, 10))
    if json_ or not err.is_terminal:
        result = run_bench(repeats=repeats, scaling=scaling)
    else:
        with err.status("benchmarking…") as status:
            result = run_bench(repeats=repeats, scaling=scaling,
                               progress=lambda msg: status.update(msg))
    if json_:
        _emit(result)
    else:
        out.print(format_bench(result), highlight=False)


def main() -> None:
    try:
        app()
    except (SpecError, UserError, MatrixError) as e:
        # The message may quote the user's own text: never read it as markup.
        err.print(Text.assemble(("error:", "red"), " ", str(e)), highlight=False)
        sys.exit(1)


if __name__ == "__main__":
    main()
