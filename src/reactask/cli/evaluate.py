"""Evaluation beyond the paper's tables: the randomized Monte-Carlo against the baselines, the
engine benchmark, and the HTML report that gathers everything."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any, Optional

import typer
from rich.table import Table
from rich.text import Text

from ..eval.methods import DEFAULT_METHODS
from ..eval.methods import METHODS as _METHODS
from .app import app
from .common import (
    UserError,
    World,
    emit,
    err,
    find_task,
    finish,
    json_option,
    need_sim,
    out,
    progress_bar,
    status,
    world_option,
)


def print_montecarlo(data: dict[str, Any]) -> None:
    """The tables of a Monte-Carlo result (``reactask montecarlo``, ``reactask campaign``):
    rates and hazard totals per method, success by intervention kind, the method's failures."""
    from ..eval.methods import METHODS

    episodes = data["episodes"]
    t = Table("method", "success", "95% CI", "unsafe contacts (ep.)", "mid-air", "tugs",
              "order", "SSM excess s/ep.", "min sep p5 m", "completed", "idle s", "cycle s",
              "stuck", "toppled",
              title=f"{data['task']}: {episodes} randomized episodes, seed {data['seed']}, "
                    f"{data['world']} world; success is strict (completed, no hazard)")
    for name in METHODS:
        m = data.get(name)
        if m is None:
            continue
        lo, hi = m["success_ci95"]
        sep, ssm = m["min_separation_p05"], m["ssm_violation_s"]
        t.add_row(name, f"{m['successes']}/{episodes}", f"{100 * lo:.0f}-{100 * hi:.0f}%",
                  f"{m['unsafe_contacts']} ({m['episodes_with_unsafe_contact']})",
                  str(m["midair_releases"]), str(m["tugs"]), str(m["order_violations"]),
                  "-" if ssm is None else f"{ssm:.2f}", "-" if sep is None else f"{sep:.3f}",
                  f"{100 * m['completed_rate']:.0f}%",
                  "-" if m["mean_idle_s"] is None else f"{m['mean_idle_s']:.1f}",
                  "-" if m["mean_cycle_s"] is None else f"{m['mean_cycle_s']:.1f}",
                  str(m["stuck"]), str(m["toppled"]))
    out.print(t)
    kinds = list(data["interventions"])
    k = Table("method", *[f"{kd} ({data['interventions'][kd]})" for kd in kinds],
              title="success rate by intervention kind (episodes)")
    for name in METHODS:
        if name in data:
            k.add_row(name, *[f"{100 * data[name]['by_kind'][kd]:.0f}%" for kd in kinds])
    out.print(k)
    fails = data["failures"]
    if fails:
        out.print(Text(f"{len(fails)} failed episodes of the method (--json lists them with "
                       f"their scenarios):", style="yellow"))
        for f in fails[:10]:
            out.print(Text(f"  episode {f['episode']} {f['kind']}: "
                           f"{f['scenario']['description']} -- {f['failure']}"),
                      highlight=False)
        if len(fails) > 10:
            out.print(f"  … and {len(fails) - 10} more")


def check_runs(episodes: int, seed: int, workers: int | None) -> None:
    """The Monte-Carlo's counts, as ``montecarlo`` and ``campaign`` take them."""
    if episodes < 1:
        raise UserError(f"--episodes must be at least 1, got {episodes}")
    if seed < 0:
        raise UserError(f"--seed must be 0 or more, got {seed}")
    if workers is not None and workers < 1:
        raise UserError(f"--workers must be at least 1, got {workers}")


def _stored(store: Path, task: str | None) -> dict[str, Any]:
    """A campaign store's Monte-Carlo result; ``task``, when given, must be the store's."""
    from ..eval.campaign import CampaignError, load_result

    try:
        data = load_result(store)
    except CampaignError as e:
        raise UserError(str(e)) from None
    if task is not None and task not in (data["task"], data["store"]["manifest"].get("task")):
        raise UserError(f"{store} is a campaign of task {data['task']!r}, not {task!r}")
    return data


@app.command(rich_help_panel="Evaluation")
def montecarlo(
    task: Optional[str] = typer.Argument(None, help="A shipped task name or a spec file "
                                         "(may be left out with --store)."),
    episodes: int = typer.Option(100, "--episodes", "-n", help="Randomized episodes."),
    seed: int = typer.Option(0, "--seed", help="Seed: episode e draws from (seed, e) only."),
    world: World = world_option(),
    workers: Optional[int] = typer.Option(None, "--workers", "-j",
                                          help="Processes (default: one per core; 1 runs "
                                               "inline). The result does not depend on it."),
    max_time: float = typer.Option(120.0, help="Simulated seconds before an episode fails."),
    methods: str = typer.Option(",".join(DEFAULT_METHODS), "--methods",
                                help="Comma-separated, of: " + ", ".join(_METHODS) + "."),
    store: Optional[Path] = typer.Option(
        None, "--store", help="Read a campaign's store (`reactask campaign --out DIR`) "
                              "instead of running episodes; the other options are the "
                              "store's own."),
    json_: bool = json_option(),
) -> None:
    """Randomized human interventions against the method and its baselines.

    Take over, hand over, move away, add, hold, pass by; against the methods of --methods (the
    method, the paper's as printed, stop-on-human, ssm, no r̄, Ω_H^1, no trigger)."""
    from ..eval.methods import MethodError, parse_methods
    from ..eval.montecarlo import montecarlo as run_mc

    if store is not None:
        data = _stored(store, task)
        if json_:
            emit(data)
        else:
            print_montecarlo(data)
        return
    if task is None:
        raise UserError("give the TASK (a shipped task name or a spec file), or --store DIR")
    try:
        chosen = parse_methods(methods)
    except MethodError as e:
        raise UserError(str(e)) from None
    check_runs(episodes, seed, workers)
    spec = find_task(task)  # an unknown task is a SpecError: exit 1
    need_sim(world)
    with progress_bar(f"Monte-Carlo {spec.name}", episodes, "episodes", json_=json_) as update:
        try:
            data = run_mc(task, episodes, seed, world=world.value, workers=workers,
                          max_time=max_time, methods=chosen,
                          progress=lambda done, total: update(completed=done))
        except ValueError as e:  # e.g. a user's task on which no intervention can be drawn
            raise UserError(str(e)) from None
    if json_:
        emit(data)
        return
    print_montecarlo(data)


@app.command(rich_help_panel="Evaluation")
def bench(
    json_: bool = json_option(),
    repeats: int = typer.Option(5, help="Replays of each recorded episode."),
    quick: bool = typer.Option(False, help="A short run (scaling up to 100 robots)."),
    deploy: bool = typer.Option(False, "--deploy", help="Also the Zenoh node's latency at "
                                "1 kHz over loopback, two processes (a minute more)."),
) -> None:
    """Median engine step per paper task, against a py_trees tree, and a scaling series."""
    from ..eval.bench import format_bench, run_bench

    scaling = ((1, 10), (10, 10), (100, 10)) if quick else ((1, 10), (10, 10), (100, 10),
                                                             (1000, 10))
    with status("benchmarking…", json_=json_) as update:
        result = run_bench(repeats=repeats, scaling=scaling, deploy=deploy, progress=update)
    finish(result, json_, lambda: out.print(format_bench(result), highlight=False))


@app.command(rich_help_panel="Evaluation")
def report(
    out_dir: Path = typer.Option(..., "--out", help="Folder for index.html and its PNGs."),
    world: World = world_option(),
    task: Optional[str] = typer.Option(None, "--task", help="Report on this task (a shipped "
                                       "name or a spec file) instead of the paper's three."),
    cases: Optional[list[str]] = typer.Option(
        None, "--cases", help="Interaction cases: shipped names (comma-separated, e.g. "
                              "S-a,S-c) or scenario files; may be repeated. Default: every "
                              "shipped case of the tasks reported on."),
    episodes: int = typer.Option(50, "--episodes", help="Monte-Carlo episodes per task and "
                                 "method (0 skips the comparison)."),
    seed: int = typer.Option(0, "--seed", help="Seed of the Monte-Carlo episodes."),
    stores: Optional[list[Path]] = typer.Option(
        None, "--store", help="A campaign's store (`reactask campaign --out DIR`) to take a "
                              "task's Monte-Carlo comparison from instead of running it; may "
                              "be repeated, one a task."),
    json_: bool = json_option("Print {index, figures, missing} as JSON."),
) -> None:
    """Write one HTML report (index.html and its PNG figures) to read in a browser.

    Each task's structure (its graph), each case's task progress monitor and features λ1-λ3,
    Tables II-IV and the ablations (the paper's shipped cases only), and the Monte-Carlo
    comparison. With --task FILE and --cases FILE..., the report is on a user's own cell."""
    import importlib
    import inspect

    from ..eval.features import case_data
    from ..specs import (
        find_scenario,
        same_task,
        scenario_names,
        scenario_task,
        task_names,
    )
    from ..specs.registry import is_shipped
    from ..specs.scenario import check_scenario
    from ..viz.report import render_report

    if episodes < 0:
        raise UserError(f"--episodes must be 0 or more, got {episodes}")
    need_sim(world)
    shipped = task_names()
    user_task = find_task(task) if task is not None else None
    names = [c.strip() for arg in cases or () for c in
             (arg.split(",") if not arg.endswith((".yaml", ".yml")) else [arg]) if c.strip()]
    if cases is None:  # every shipped case of the tasks reported on, in the paper's order
        if user_task is None:
            names = [n for t in shipped for n in scenario_names(t)]
        elif user_task.name in shipped and is_shipped(user_task.source):
            names = scenario_names(user_task.name)
    if cases is not None and not names:
        raise UserError("--cases names no case; shipped cases are "
                        + ", ".join(scenario_names()))
    scs = [find_scenario(n) for n in names]  # an unknown name is a SpecError: exit 1
    specs: dict[str, Any] = {}
    case_specs = []
    for sc in scs:
        if user_task is not None:
            if not same_task(sc, user_task):
                raise UserError(f"scenario {sc.name!r} is written for task {sc.task!r}, not "
                                f"{user_task.name!r}")
            t = user_task
        else:
            t = scenario_task(sc)
        check_scenario(sc, t)  # a scenario the task cannot run is a located error, not a page
        specs.setdefault(t.name, t)
        case_specs.append(t)
    if user_task is not None:
        specs = {user_task.name: user_task}
    elif not specs:
        specs = {n: find_task(n) for n in shipped}
    # the paper's tables and ablations are its shipped cases on its shipped tasks
    paper = (all(is_shipped(sc.source) for sc in scs)
             and all(n in shipped and is_shipped(s.source) for n, s in specs.items()))
    mc_task = {n: (task if user_task is not None else n) for n in specs}
    missing: dict[str, str] = {}

    def optional(section: str, module: str, fn: str, *args: Any, **kw: Any) -> Any:
        """Call reactask.<module>.<fn> if it is there; else note why on the page."""
        try:
            f = getattr(importlib.import_module(f"reactask.{module}"), fn)
        except (ImportError, AttributeError) as e:
            missing[section] = f"reactask.{module}.{fn} is not importable: {e}"
            return None
        params = inspect.signature(f).parameters
        try:
            return f(*args, **{k: v for k, v in kw.items() if k in params})
        except Exception as e:  # noqa: BLE001 (a producer's failure must not lose the page)
            missing[section] = f"reactask.{module}.{fn} failed: {type(e).__name__}: {e}"
            err.print(Text(f"warning: {missing[section]}", style="yellow"), highlight=False)
            return None

    stored: dict[str, Any] = {}
    for st in stores or ():
        data = _stored(st, None)
        if data["task"] not in specs:
            raise UserError(f"{st} is a campaign of task {data['task']!r}, which this report "
                            f"is not on ({', '.join(specs)})")
        stored[data["task"]] = data
    steps = len(specs) + len(scs) + 2 + (len(specs) if episodes or stored else 0) + 1
    with progress_bar("report", steps, json_=json_) as update:
        graphs = {}
        for name, spec in specs.items():
            update(description=f"structure of {name}")
            g = optional("graphs", "analysis.structure", "task_graph", spec)
            if g is not None:
                graphs[name] = g.to_dict()
                # what `reactask verify` finds, one intervention (under a second a task)
                v = optional("verify", "analysis.verify", "verify", spec, interventions=1)
                if v is not None:
                    graphs[name]["verify"] = v.to_dict()
            update(advance=1)
        case_list = []
        for sc, spec in zip(scs, case_specs):
            update(description=f"case {sc.name}")
            try:
                case_list.append(case_data(sc.source or sc.name, world=world.value, spec=spec))
            except ImportError as e:
                raise UserError(f"the {world.value} world is not available: {e}") from None
            update(advance=1)
        tables = ablations = None
        if paper:
            update(description="tables II-IV")
            tables = optional("tables", "eval.tables", "paper_tables", world=world.value,
                              cases=names)
            update(advance=1, description="ablations")
            ablations = optional("ablations", "eval.ablate", "ablations", world=world.value)
            update(advance=1)
        else:
            missing["tables"] = missing["ablations"] = (
                "Tables II-IV and the ablations are the paper's cases on its shipped tasks")
            update(advance=2)
        mc: dict[str, Any] | None = {}
        if not episodes and not stored:
            missing["montecarlo"] = "--episodes 0"
            mc = None
        for name in specs if episodes or stored else ():
            if name in stored or not episodes:
                if name in stored:
                    mc[name] = stored[name]  # type: ignore[index]
                update(advance=1)
                continue
            update(description=f"Monte-Carlo {name} ({episodes} episodes)")
            r = optional("montecarlo", "eval.montecarlo", "montecarlo", mc_task[name],
                         episodes, seed, world=world.value)
            update(advance=1)
            if r is None:
                mc = None
                break
            mc[name] = r  # type: ignore[index]
        if mc is not None and not mc:
            mc = None
        update(description="writing the page")
        index, figures = render_report(out_dir, cases=case_list, tables=tables,
                                       ablations=ablations, montecarlo=mc, world=world.value,
                                       missing=missing, graphs=graphs)
        update(advance=1)

    def text() -> None:
        sys.stdout.write(f"report: {index} ({len(figures)} figures)\n")
        for section, why in missing.items():
            sys.stdout.write(f"  {section}: not available ({why})\n")

    finish({"index": str(index), "figures": [str(f) for f in figures], "missing": missing},
           json_, text)
