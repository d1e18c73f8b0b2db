"""The ``reactask`` command line. ``--json`` on every command for scripts; text otherwise.

Errors in user input (a bad spec, an unknown task, a malformed feature list) print one clear
line to stderr and exit 1; they never show a traceback. A rendering option that cannot apply
(``--video`` without ``--world mujoco``, an odd ``--size``, an unknown ``--camera``) is a usage
error, like an unknown option: exit 2 with the usage line.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import Any, Optional

import typer
from rich.console import Console
from rich.table import Table
from rich.text import Text

from ..core.reaction import MatrixError, builtin_matrix
from ..core.task import SpecError
from ..deploy.session import DEFAULT_MAX_AGE
from ..eval.methods import DEFAULT_METHODS
from ..eval.methods import METHODS as _METHODS

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help="Human-aware reactive task planning of sequential robotic manipulation tasks.",
)
# Piped output is read by grep and scripts: one table row a line, not wrapped at rich's 80
# columns for a non-terminal (COLUMNS, when set, still rules).
PIPE_WIDTH = 240


def _console(stderr: bool = False) -> Console:
    c = Console(stderr=stderr, soft_wrap=True)
    if not c.is_terminal and "COLUMNS" not in os.environ:
        c = Console(stderr=stderr, soft_wrap=True, width=PIPE_WIDTH)
    return c


out = _console()
err = _console(stderr=True)


def _version(value: bool) -> None:
    if value:
        from .. import __version__

        out.print(f"reactask {__version__}", highlight=False)
        raise typer.Exit()


@app.callback()
def _root(version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                       help="Print the version and exit.")) -> None:
    """Human-aware reactive task planning of sequential robotic manipulation tasks."""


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


@app.command()
def check(spec: str = typer.Argument(..., help="A task spec or scenario file (.yaml), or a "
                                               "shipped name."),
          task: Optional[str] = typer.Option(None, "--task", help="For a scenario: check it "
                                             "against this task instead of its own 'task'."),
          json_: bool = typer.Option(False, "--json", help="Print JSON.")) -> None:
    """Validate a task spec or a scenario (exit 0 when valid, 1 with file:line and why).

    A scenario is checked against its task (its names, triggers and points)."""
    if _is_scenario(spec):
        from ..specs import find_scenario, scenario_task
        from ..specs.scenario import check_scenario

        sc = find_scenario(spec)
        t = _task(task) if task else scenario_task(sc)
        check_scenario(sc, t)
        info = {"valid": True, "kind": "scenario", "name": sc.name, "task": t.name,
                "steps": len(sc.steps), "actions": sum(len(st.actions) for st in sc.steps),
                "expected_cuts": len(sc.expect.cut)}
        if json_:
            _emit(info)
        else:
            out.print(f"[green]valid[/green]: scenario {sc.name} on task {t.name} — "
                      f"{info['steps']} steps, {info['actions']} actions, "
                      f"{info['expected_cuts']} expected cut-points")
        return
    s = _task(spec)
    info = {"valid": True, "kind": "task", "name": s.name,
            "robots": {r.name: len(r.subtasks) for r in s.robots},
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


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise typer.BadParameter(f"WIDTHxHEIGHT in pixels, e.g. 640x480; got {text!r}",
                                 param_hint="'--size'") from None
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise typer.BadParameter(f"16 to 8192 pixels a side, got {text!r}",
                                 param_hint="'--size'")
    return w, h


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
    method: str = typer.Option("method", "--method", "-m",
                               help="The paper's method (default) or a baseline: "
                                    + ", ".join(m for m in _METHODS if m != "method") + "."),
    dt: float = typer.Option(0.01, help="Control period, in seconds."),
    seed: int = typer.Option(0, help="Seed for the world's noise."),
    hand_noise: float = typer.Option(
        0.0, help="Standard deviation of the tracked hand's noise, in metres."),
    video: Optional[Path] = typer.Option(
        None, "--video", help="Render the episode to this H.264 MP4 (--world mujoco only)."),
    frames: Optional[Path] = typer.Option(
        None, "--frames", help="Render the episode to PNG files frame_00000.png … in this "
                               "directory, replacing those already there (--world mujoco only)."),
    camera: str = typer.Option("overview", help="Camera for --video/--frames: overview, front "
                                                "or top."),
    fps: float = typer.Option(30.0, help="Frames per simulated second for --video/--frames, "
                                         "rounded to a whole number of control ticks."),
    size: str = typer.Option("640x480", help="Frame size for --video/--frames, WIDTHxHEIGHT."),
    overlay: bool = typer.Option(True, help="Print the simulated time on each frame."),
    mcap: Optional[Path] = typer.Option(
        None, "--mcap", help="Record the run to this MCAP file (observations, decisions, "
                             "modes, monitor, features, 3-D scene), to open in Foxglove or "
                             "check with reactask replay."),
    foxglove: bool = typer.Option(
        False, "--foxglove", help="Serve the run live to Foxglove over WebSocket on "
                                  "127.0.0.1, paced to real time."),
    foxglove_port: int = typer.Option(8765, "--foxglove-port",
                                      help="Port of the --foxglove server (0: any free one)."),
) -> None:
    """Run a task, alone or with a scripted person, and report its timeline and hazards.

    Exit status: 0 success (completed, and no unsafe contact, release in mid-air, tug or order
    violation, measured on the world's ground truth, and every cut-point the scenario's
    ``expect.cut`` lists seen, in order); 2 not completed; 3 completed with hazards (listed,
    and in --json "hazards") or with an expected cut-point not seen (listed, and in --json
    "expect"); 1 wrong input.

    With --world mujoco, --video and --frames render the episode headless (MUJOCO_GL=egl by
    default on Linux; set MUJOCO_GL=osmesa for OSMesa).
    """
    from ..eval.methods import MethodError, check_method, engine_for, method_spec
    from ..eval.runner import run_episode
    from ..specs import find_scenario, same_task

    if world not in ("kinematic", "mujoco"):
        raise UserError(f"unknown world {world!r}; available: kinematic, mujoco")
    try:
        check_method(method)
    except MethodError as e:
        raise UserError(str(e)) from None
    rendering = video is not None or frames is not None
    width = height = 0
    if rendering:
        if world != "mujoco":
            given = [o for o, v in (("--video", video), ("--frames", frames)) if v]
            raise typer.BadParameter(f"rendering needs --world mujoco (the {world} world has "
                                     f"no 3-D scene to render)", param_hint=given)
        width, height = _size(size)
        if not fps > 0:
            raise typer.BadParameter(f"must be positive, got {fps:g}", param_hint="'--fps'")
        if video is not None and (width % 2 or height % 2):
            raise typer.BadParameter(f"an H.264 video needs an even width and height, got "
                                     f"{width}x{height}", param_hint="'--size'")
    base_spec = _task(task)
    sc = find_scenario(scenario) if scenario else None
    if sc is not None and not same_task(sc, base_spec):
        raise UserError(f"scenario {sc.name!r} is written for task {sc.task!r}, not "
                        f"{base_spec.name!r}")
    spec = method_spec(base_spec, method)  # the spec as it runs (omega1: its own Ω_H)
    engine = engine_for(base_spec, method)
    world_obj = None
    if world == "mujoco":
        if rendering and sys.platform.startswith("linux"):
            # MuJoCo reads MUJOCO_GL once, on its first import: headless EGL unless told otherwise
            os.environ.setdefault("MUJOCO_GL", "egl")
        try:
            from ..worlds.mujoco.world import MujocoWorld
        except ImportError as e:
            raise UserError(f"the mujoco world needs the sim extra (pip install "
                            f"'reactask[sim]'): {e}") from None
        except (AttributeError, OSError, RuntimeError) as e:
            gl = os.environ.get("MUJOCO_GL")
            if not gl:
                raise
            raise UserError(f"mujoco cannot load its OpenGL back end MUJOCO_GL={gl} ({e!r}); "
                            f"headless rendering needs MUJOCO_GL=egl (libEGL) or "
                            f"MUJOCO_GL=osmesa (libOSMesa)") from None
        world_obj = MujocoWorld(spec, sc, dt=dt, seed=seed, hand_noise=hand_noise)
    recorder = None
    if rendering:
        from ..worlds.mujoco.render import Recorder, RenderError, camera_names

        cams = camera_names(world_obj.model)
        if camera not in cams:
            raise typer.BadParameter(f"no camera {camera!r} in the scene; it has: "
                                     + ", ".join(cams), param_hint="'--camera'")
        try:
            recorder = Recorder(world_obj, video=video, frames=frames, fps=fps, width=width,
                                height=height, camera=camera, overlay=overlay)
        except RenderError as e:
            raise UserError(str(e)) from None
        except OSError as e:
            raise UserError(f"cannot write {video if video is not None else frames}: {e}"
                            ) from None
    on_tick = recorder.on_tick if recorder is not None else None
    log, on_step = _open_log(spec, mcap, foxglove, foxglove_port,
                             {"command": "run", "scenario": sc.name if sc else None,
                              "world": world, "dt": dt, "seed": seed, "hand_noise": hand_noise})

    def status_line(t: float) -> str:
        line = f"simulated {t:6.1f} s"
        return line + (f", {recorder.frames_written} frames" if recorder is not None else "")

    quiet = json_ or not err.is_terminal
    try:
        if quiet:
            result = run_episode(spec, sc, dt=dt, max_time=max_time, seed=seed,
                                 hand_noise=hand_noise, world=world_obj, on_tick=on_tick,
                                 on_step=on_step, engine=engine)
        else:
            with err.status("rendering…" if recorder is not None else "running…") as status:
                result = run_episode(spec, sc, dt=dt, max_time=max_time, seed=seed,
                                     hand_noise=hand_noise, world=world_obj, on_tick=on_tick,
                                     on_step=on_step, engine=engine,
                                     progress=lambda t: status.update(status_line(t)))
        if log is not None:
            log.hazards(result.hazards)
    finally:
        if recorder is not None:
            recorder.close()
        if log is not None:
            log.close()
    data = result.to_json()
    data["method"] = method
    unmet: list[str] = []
    if sc is not None and sc.expect.cut:
        from ..eval.expect import unmet_cuts

        unmet = unmet_cuts(result.mode_switches, sc.expect.cut)
        data["expect"] = {"cut": len(sc.expect.cut), "unmet": unmet}
    if mcap is not None:
        data["mcap"] = str(mcap)
    if recorder is not None:
        data["video"] = str(video) if video is not None else None
        data["frames"] = str(frames) if frames is not None else None
        data["render"] = {"frames_written": recorder.frames_written,
                          "fps": round(recorder.fps, 3), "camera": recorder.camera,
                          "width": recorder.width, "height": recorder.height}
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
            f"{k}={v}" for k, v in m.items() if k not in ("idle_time", "peak_contact_force"))
            + "; idle " + ", ".join(f"{a} {v:.1f} s" for a, v in m["idle_time"].items()),
            highlight=False)
        for part, f in m.get("peak_contact_force", {}).items():
            out.print(f"peak contact force ({f['region']}, ISO/TS 15066 Annex A estimate): "
                      f"{f['force_n']:.0f} N, transient limit {f['limit_n']:.0f} N",
                      highlight=False)
        if result.failure:
            out.print(f"[red]{result.failure}[/red]")
        if sc is not None and sc.expect.cut:
            if unmet:
                for line in unmet:
                    out.print(f"[red]{sc.name}: {line}[/red]", highlight=False)
            else:
                out.print(f"{sc.name}: all {len(sc.expect.cut)} expected cut-points seen",
                          highlight=False)
        if png is not None:
            out.print(f"chart: {png}")
        if mcap is not None:
            out.print(f"log: {mcap} ({result.ticks} ticks; open it in Foxglove, check it with "
                      f"reactask replay)", highlight=False, markup=False)
        if recorder is not None:
            how = (f"{recorder.frames_written} frames, {recorder.width}x{recorder.height} at "
                   f"{recorder.fps:.3g} fps from camera {recorder.camera}")
            if video is not None:
                out.print(f"video: {video} ({how})", highlight=False)
            if frames is not None:
                out.print(f"frames: {frames} ({how}, as PNG)", highlight=False)
    if not result.completed:
        raise typer.Exit(2)
    if not result.success or unmet:
        raise typer.Exit(3)


def _open_log(spec: Any, mcap: Optional[Path], live: bool, port: int,
              meta: dict[str, Any]) -> tuple[Any, Any]:
    """The Foxglove log/live view of ``run --mcap/--foxglove`` and its on_step (or None, None).
    The live view paces the run to real time so that one can watch it."""
    if mcap is None and not live:
        return None, None
    if live and not 0 <= port <= 65535:
        raise typer.BadParameter(f"expected a port 0-65535, got {port}",
                                 param_hint="'--foxglove-port'")
    try:
        from ..record import Recording

        log = Recording(spec, mcap=mcap, port=port if live else None, meta=meta)
    except ImportError as e:
        raise UserError(f"--mcap and --foxglove need the deploy extra (pip install "
                        f"'reactask[deploy]'): {e}") from None
    except OSError as e:
        raise UserError(str(e)) from None
    if not live:
        return log, log.tick
    import time

    err.print(f"foxglove: live view on {log.url} (in Foxglove: Open connection → Foxglove "
              f"WebSocket → {log.url})", highlight=False, markup=False)
    clock: dict[str, float] = {}

    def on_step(obs: Any, tick: Any, engine: Any) -> None:
        log.tick(obs, tick, engine)
        if not clock:
            clock["wall"], clock["sim"] = time.monotonic(), obs.time
        ahead = (obs.time - clock["sim"]) - (time.monotonic() - clock["wall"])
        if ahead > 0:
            time.sleep(ahead)

    return log, on_step


def _check_world(world: str) -> None:
    if world not in ("kinematic", "mujoco"):
        raise typer.BadParameter(f"kinematic or mujoco, got {world!r}", param_hint="'--world'")
    if world == "mujoco":
        try:
            import mink  # noqa: F401
            import mujoco  # noqa: F401
        except ImportError as e:
            raise UserError(f"--world mujoco needs the sim extra (pip install "
                            f"'reactask[sim]'): {e}") from None


@app.command()
def tables(
    world: str = typer.Option("kinematic", help="kinematic (default) or mujoco."),
    json_: bool = typer.Option(False, "--json", help="Print JSON."),
) -> None:
    """Tables II-IV regenerated from the cases' runs, beside the paper's.

    Each case's scenario is run; the features f observed at its switch back to AM go through Ω_H^1..Ω_H^3, and each row is set beside the paper's."""
    from ..eval.tables import format_tables, paper_tables

    _check_world(world)
    if json_ or not err.is_terminal:
        data = paper_tables(world)
    else:
        with err.status("running the cases…") as status:
            data = paper_tables(world, progress=lambda n: status.update(f"running {n}…"))
    if json_:
        _emit(data)
    else:
        out.print(format_tables(data), highlight=False)


@app.command()
def ablate(
    world: str = typer.Option("kinematic", help="kinematic (default) or mujoco."),
    only: Optional[str] = typer.Option(None, help="Comma-separated ablations: collaboration, "
                                                  "environmental-features, mode-trigger."),
    json_: bool = typer.Option(False, "--json", help="Print JSON."),
) -> None:
    """The ablations of Sec. V.F (Fig. 11-14), each a pair of measured runs.

    The method with and without r̄ (Fig. 11), with Ω_H^1/Ω_H^2
    (Fig. 12), with a safety-only trigger (Fig. 14) and with no trigger (Fig. 13). Each side
    is a run; its success and contacts are measured, not declared."""
    from ..eval.ablate import ablations, format_ablations, load_ablations

    _check_world(world)
    names = None
    if only:
        names = [n.strip() for n in only.split(",") if n.strip()]
        known = list(load_ablations())
        bad = [n for n in names if n not in known]
        if bad:
            raise UserError(f"unknown ablation {bad[0]!r}; ablations are {', '.join(known)}")
    if json_ or not err.is_terminal:
        data = ablations(world, only=names)
    else:
        with err.status("running…") as status:
            data = ablations(world, only=names, progress=lambda n: status.update(f"{n}…"))
    if json_:
        for ab in data["ablations"].values():
            for side in ab.values():
                if isinstance(side, dict):
                    side.pop("result", None)  # the timelines are for charts (reactask report)
        _emit(data)
    else:
        out.print(format_ablations(data), highlight=False)


@app.command()
def bench(
    json_: bool = typer.Option(False, "--json", help="Print JSON."),
    repeats: int = typer.Option(5, help="Replays of each recorded episode."),
    quick: bool = typer.Option(False, help="A short run (scaling up to 100 robots)."),
    deploy: bool = typer.Option(False, "--deploy", help="Also the Zenoh node's latency at "
                                "1 kHz over loopback, two processes (a minute more)."),
) -> None:
    """Median engine step per paper task, against a py_trees tree, and a scaling series."""
    from ..eval.bench import format_bench, run_bench

    scaling = ((1, 10), (10, 10), (100, 10)) if quick else ((1, 10), (10, 10), (100, 10),
                                                             (1000, 10))
    if json_ or not err.is_terminal:
        result = run_bench(repeats=repeats, scaling=scaling, deploy=deploy)
    else:
        with err.status("benchmarking…") as status:
            result = run_bench(repeats=repeats, scaling=scaling, deploy=deploy,
                               progress=lambda msg: status.update(msg))
    if json_:
        _emit(result)
    else:
        out.print(format_bench(result), highlight=False)


@app.command()
def report(
    out_dir: Path = typer.Option(..., "--out", help="Folder for index.html and its PNGs."),
    world: str = typer.Option("kinematic", help="The world to run in: kinematic (default) or "
                                                "mujoco (physics; needs the sim extra)."),
    cases: Optional[str] = typer.Option(None, "--cases", help="Comma-separated interaction "
                                        "cases, e.g. S-a,S-c (default: all 13)."),
    episodes: int = typer.Option(50, "--episodes", help="Monte-Carlo episodes per task and "
                                 "method (0 skips the comparison)."),
    seed: int = typer.Option(0, "--seed", help="Seed of the Monte-Carlo episodes."),
    json_: bool = typer.Option(False, "--json", help="Print {index, figures} as JSON."),
) -> None:
    """Write one HTML report (index.html and its PNG figures) to read in a browser.

    Each case's
    task progress monitor and features λ1-λ3, Tables II-IV, the ablations and the Monte-Carlo
    comparison."""
    import importlib
    import inspect

    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from ..eval.features import case_data
    from ..specs import find_scenario, scenario_names, task_names
    from ..viz.report import render_report

    if world not in ("kinematic", "mujoco"):
        raise UserError(f"unknown world {world!r}; available: kinematic, mujoco")
    if episodes < 0:
        raise UserError(f"--episodes must be 0 or more, got {episodes}")
    names = ([c.strip() for c in cases.split(",") if c.strip()] if cases is not None
             else [n for t in task_names() for n in scenario_names(t)])  # the paper's order
    if not names:
        raise UserError("--cases names no case; shipped cases are "
                        + ", ".join(scenario_names()))
    scs = [find_scenario(n) for n in names]  # an unknown name is a SpecError: exit 1
    tasks_ = [t for t in task_names() if any(sc.task == t for sc in scs)]
    missing: dict[str, str] = {}

    def optional(section: str, module: str, fn: str, *args: Any, **kw: Any) -> Any:
        """Call reactask.eval.<module>.<fn> if it is there; else note why on the page."""
        try:
            f = getattr(importlib.import_module(f"reactask.eval.{module}"), fn)
        except (ImportError, AttributeError) as e:
            missing[section] = f"reactask.eval.{module}.{fn} is not importable: {e}"
            return None
        params = inspect.signature(f).parameters
        try:
            return f(*args, **{k: v for k, v in kw.items() if k in params})
        except Exception as e:  # noqa: BLE001 (a producer's failure must not lose the page)
            missing[section] = f"reactask.eval.{module}.{fn} failed: {type(e).__name__}: {e}"
            err.print(Text(f"warning: {missing[section]}", style="yellow"), highlight=False)
            return None

    steps = len(scs) + 2 + (len(tasks_) if episodes else 0) + 1
    with Progress(TextColumn("{task.description:<34}"), BarColumn(), TextColumn(
            "{task.completed}/{task.total}"), TimeElapsedColumn(), console=err,
            transient=True, disable=not err.is_terminal) as bar:
        job = bar.add_task("report", total=steps)

        def step(what: str) -> None:
            bar.update(job, description=what)

        case_list = []
        for sc in scs:
            step(f"case {sc.name}")
            try:
                case_list.append(case_data(sc.name, world=world))
            except ImportError as e:
                raise UserError(f"the {world} world is not available: {e}") from None
            bar.advance(job)
        step("tables II-IV")
        tables = optional("tables", "tables", "paper_tables", world=world, cases=names)
        bar.advance(job)
        step("ablations")
        ablations = optional("ablations", "ablate", "ablations", world=world)
        bar.advance(job)
        mc: dict[str, Any] | None = {}
        if not episodes:
            missing["montecarlo"] = "--episodes 0"
            mc = None
        for t in tasks_ if episodes else ():
            step(f"Monte-Carlo {t} ({episodes} episodes)")
            r = optional("montecarlo", "montecarlo", "montecarlo", t, episodes, seed,
                         world=world)
            bar.advance(job)
            if r is None:
                mc = None
                break
            mc[t] = r
        if mc is not None and not mc:
            mc = None
        step("writing the page")
        index, figures = render_report(out_dir, cases=case_list, tables=tables,
                                       ablations=ablations, montecarlo=mc, world=world,
                                       missing=missing)
        bar.advance(job)
    if json_:
        _emit({"index": str(index), "figures": [str(f) for f in figures],
               "missing": missing})
        return
    sys.stdout.write(f"report: {index} ({len(figures)} figures)\n")
    for section, why in missing.items():
        sys.stdout.write(f"  {section}: not available ({why})\n")


@app.command()
def replay(
    file: Path = typer.Argument(..., help="An MCAP log written by reactask run --mcap."),
    json_: bool = typer.Option(False, "--json", help="Print the result as JSON."),
) -> None:
    """Re-run the engine on a log's observations and list differing decisions.

    The task and engine options come from the log; every decision is compared with the
    recorded one. Exit 0 when all agree, 2 when some differ. A log whose writer died (never
    closed) is read up to its last complete chunk, and says so."""
    from ..record.replay import ReplayError, replay as replay_log

    try:
        result = replay_log(file)
    except ReplayError as e:
        raise UserError(str(e)) from None
    diffs = result["differences"]
    if json_:
        _emit(result)
    else:
        source = result["spec_source"] or "from the log"
        out.print(f"replayed {result['ticks']} ticks of task {result['task']} "
                  f"({', '.join(result['agents'])}; spec {source}): "
                  + ("no differences" if not diffs else f"{len(diffs)} differences"),
                  highlight=False, markup=False)
        if result.get("truncated"):
            out.print("  the log was never closed (its writer crashed or was killed): read up "
                      "to its last complete chunk", highlight=False, markup=False)
        for d in diffs[:20]:
            t = f"t={d['time']:.4f} s" if isinstance(d["time"], (int, float)) else "t=?"
            out.print(f"  tick {d['tick']} {t} {d['agent'] or '-'} {d['field']}: recorded "
                      f"{json.dumps(d['recorded'])}, replayed {json.dumps(d['replayed'])}",
                      highlight=False, markup=False)
        if len(diffs) > 20:
            out.print(f"  … {len(diffs) - 20} more (--json lists them all)", highlight=False,
                      markup=False)
    if diffs:
        raise typer.Exit(2)


@app.command()
def serve(
    spec: str = typer.Argument(..., help="A shipped task name or a spec file."),
    cell: str = typer.Option(..., "--cell", help="The cell's name: its keys are "
                                                 "reactask/<cell>/..."),
    config: Optional[Path] = typer.Option(
        None, "--config", help="A Zenoh JSON5 configuration file (default: router mode, "
                               "listening on tcp/127.0.0.1:PORT only, multicast scouting off)."),
    port: int = typer.Option(7447, "--port", help="Loopback port to listen on (without "
                                                  "--config)."),
    max_age: float = typer.Option(DEFAULT_MAX_AGE, "--max-age", help="Seconds without a fresh observation "
                                  "before every robot is stopped (HM)."),
    mcap: Optional[Path] = typer.Option(None, "--mcap", help="Record every tick to this MCAP "
                                        "file."),
    foxglove: bool = typer.Option(False, "--foxglove", help="Serve a Foxglove live view "
                                  "(ws://127.0.0.1:8765)."),
    duration: float = typer.Option(0.0, "--duration", help="Seconds to serve (0: until "
                                   "Ctrl-C)."),
    json_: bool = typer.Option(False, "--json", help="Print the final status as JSON."),
) -> None:
    """Serve a task's engine for one cell over Zenoh (docs/deploy.md).

    Observations in, one decision per robot out, a watchdog that stops every robot when the observations stop (docs/deploy.md)."""
    import signal

    try:
        from ..deploy.node import ReactaskNode
        from ..deploy.session import DeployError, listen_endpoints, loopback_config
    except ImportError as e:
        raise UserError(f"serve needs the deploy extra (pip install 'reactask[deploy]'): {e}"
                        ) from None
    task_spec = _task(spec)
    if not max_age > 0:
        raise UserError(f"--max-age must be a positive number of seconds, got {max_age}")
    if not duration >= 0:
        raise UserError(f"--duration must be 0 (until Ctrl-C) or more, got {duration}")
    if config is not None and not config.is_file():
        raise UserError(f"no Zenoh configuration file {config}")
    recorders: list[Any] = []

    def close_recorders() -> None:
        for r in recorders:
            try:
                r.close()
            except Exception:  # noqa: BLE001 - closing on the way out of an error
                pass

    if mcap is not None or foxglove:
        try:
            from ..record import LiveView, McapRecorder
        except ImportError as e:
            raise UserError(f"--mcap/--foxglove need reactask.record and the deploy extra: {e}"
                            ) from None
        try:
            if mcap is not None:
                recorders.append(McapRecorder(task_spec, mcap))
            if foxglove:
                recorders.append(LiveView(task_spec))
        except Exception as e:  # noqa: BLE001 - a path that cannot be written, a port in use
            close_recorders()
            raise UserError(f"cannot start the recorder: {e}") from None
    try:
        cfg = config if config is not None else loopback_config(port, listen=True)
        node = ReactaskNode(task_spec, cell, config=cfg, max_age=max_age, recorders=recorders)
    except (DeployError, ValueError) as e:
        close_recorders()
        raise UserError(str(e)) from None
    p = node.prefix
    info = sys.stderr if json_ else sys.stdout
    info.write(f"reactask serve: task {task_spec.name}, cell {cell}, robots "
               f"{', '.join(node.robots)}\n"
               f"  listening on {', '.join(listen_endpoints(cfg)) or '(no endpoint)'}\n"
               f"  keys {p}/observation (in); {p}/decision/<robot>, {p}/modes, {p}/monitor "
               f"(out); {p}/status (query)\n"
               f"  every robot stops (HM) after {max_age:g} s without a fresh observation\n")
    if mcap is not None:
        info.write(f"  recording to {mcap}\n")
    info.flush()

    def on_term(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, on_term)
    try:
        node.run(duration)
    except KeyboardInterrupt:
        pass
    finally:
        signal.signal(signal.SIGTERM, previous)
        status = node.status()
        node.close()
    if json_:
        _emit(status)
        return
    sys.stdout.write(f"served {status['ticks']} ticks in {status['uptime_s']:.1f} s: "
                     f"{status['received']} observations received, {status['rejected']} "
                     f"rejected, {status['stale_stops']} watchdog stop rounds, "
                     f"{status['restarts']} publisher restarts\n")
    for why, n in status["reasons"].items():
        sys.stdout.write(f"  rejected {n}: {why}\n")
    if status["recorder_errors"]:
        sys.stdout.write(f"  recorder errors: {status['recorder_errors']}\n")


@app.command()
def montecarlo(
    task: str = typer.Argument(..., help="A shipped task name or a spec file."),
    episodes: int = typer.Option(100, "--episodes", "-n", help="Randomized episodes."),
    seed: int = typer.Option(0, "--seed", help="Seed: episode e draws from (seed, e) only."),
    world: str = typer.Option("kinematic", help="The world to run in: kinematic (default) or "
                                                "mujoco (physics; needs the sim extra)."),
    workers: Optional[int] = typer.Option(None, "--workers", "-j",
                                          help="Processes (default: one per core; 1 runs "
                                               "inline). The result does not depend on it."),
    max_time: float = typer.Option(120.0, help="Simulated seconds before an episode fails."),
    methods: str = typer.Option(",".join(DEFAULT_METHODS), "--methods",
                                help="Comma-separated, of: " + ", ".join(_METHODS) + "."),
    json_: bool = typer.Option(False, "--json", help="Print JSON."),
) -> None:
    """Randomized human interventions against the method and its baselines.

    Take over, hand over, move away, add, hold, pass by; against the methods of --methods (the
    method, the paper's as printed, stop-on-human, ssm, no r̄, Ω_H^1, no trigger)."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from ..eval.methods import METHODS, MethodError, parse_methods
    from ..eval.montecarlo import montecarlo as run_mc

    try:
        chosen = parse_methods(methods)
    except MethodError as e:
        raise UserError(str(e)) from None

    if world not in ("kinematic", "mujoco"):
        raise UserError(f"unknown world {world!r}; available: kinematic, mujoco")
    if episodes < 1:
        raise UserError(f"--episodes must be at least 1, got {episodes}")
    if seed < 0:
        raise UserError(f"--seed must be 0 or more, got {seed}")
    if workers is not None and workers < 1:
        raise UserError(f"--workers must be at least 1, got {workers}")
    spec = _task(task)  # an unknown task is a SpecError: exit 1
    if world == "mujoco":
        try:
            import reactask.worlds.mujoco.world  # noqa: F401
        except ImportError as e:
            raise UserError(f"the mujoco world needs the sim extra (pip install "
                            f"'reactask[sim]'): {e}") from None
    with Progress(TextColumn(f"Monte-Carlo {spec.name}"), BarColumn(),
                  TextColumn("{task.completed}/{task.total} episodes"), TimeElapsedColumn(),
                  console=err, transient=True, disable=not err.is_terminal) as bar:
        job = bar.add_task("episodes", total=episodes)
        try:
            data = run_mc(task, episodes, seed, world=world, workers=workers,
                          max_time=max_time, methods=chosen,
                          progress=lambda done, total: bar.update(job, completed=done))
        except ValueError as e:  # e.g. a user's task on which no intervention can be drawn
            raise UserError(str(e)) from None
    if json_:
        _emit(data)
        return
    t = Table("method", "success", "95% CI", "unsafe contacts (ep.)", "mid-air", "tugs",
              "order", "min sep p5 m", "completed", "idle s", "cycle s", "stuck", "toppled",
              title=f"{data['task']}: {episodes} randomized episodes, seed {seed}, "
                    f"{world} world; success is strict (completed, no hazard)")
    for name in METHODS:
        m = data.get(name)
        if m is None:
            continue
        lo, hi = m["success_ci95"]
        sep = m["min_separation_p05"]
        t.add_row(name, f"{m['successes']}/{episodes}", f"{100 * lo:.0f}-{100 * hi:.0f}%",
                  f"{m['unsafe_contacts']} ({m['episodes_with_unsafe_contact']})",
                  str(m["midair_releases"]), str(m["tugs"]), str(m["order_violations"]),
                  "-" if sep is None else f"{sep:.3f}",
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


def main() -> None:
    try:
        app()
    except (SpecError, UserError, MatrixError) as e:
        # The message may quote the user's own text: never read it as markup.
        err.print(Text.assemble(("error:", "red"), " ", str(e)), highlight=False)
        sys.exit(1)


if __name__ == "__main__":
    main()
