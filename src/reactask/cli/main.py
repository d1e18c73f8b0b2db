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


def _is_scenario(name_or_path: str) -> bool:
    """A file with ``task`` and ``steps`` at the top, or a shipped scenario's name."""
    from ..specs.registry import SCENARIOS_DIR, TASKS_DIR

    p = Path(name_or_path)
    if p.is_file():
        import yaml

        try:
            d = yaml.safe_load(p.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, yaml.YAMLError):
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
    """Validate a task spec or a scenario; exit 0 when valid, 1 with file:line and the reason
    when not. A scenario is checked against its task (its names, triggers and points)."""
    if _is_scenario(spec):
        from ..specs import find_scenario
        from ..specs.scenario import check_scenario

        sc = find_scenario(spec)
        t = _task(task or sc.task)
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
) -> None:
    """Run a task, alone or with a scripted person, and report its timeline.

    With --world mujoco, --video and --frames render the episode headless (MUJOCO_GL=egl by
    default on Linux; set MUJOCO_GL=osmesa for OSMesa).
    """
    from ..eval.runner import run_episode
    from ..specs import find_scenario

    if world not in ("kinematic", "mujoco"):
        raise UserError(f"unknown world {world!r}; available: kinematic, mujoco")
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
    spec = _task(task)
    sc = find_scenario(scenario) if scenario else None
    if sc is not None and sc.task != spec.name:
        raise UserError(f"scenario {sc.name!r} is written for task {sc.task!r}, not "
                        f"{spec.name!r}")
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

    def status_line(t: float) -> str:
        line = f"simulated {t:6.1f} s"
        return line + (f", {recorder.frames_written} frames" if recorder is not None else "")

    quiet = json_ or not err.is_terminal
    try:
        if quiet:
            result = run_episode(spec, sc, dt=dt, max_time=max_time, seed=seed,
                                 hand_noise=hand_noise, world=world_obj, on_tick=on_tick)
        else:
            with err.status("rendering…" if recorder is not None else "running…") as status:
                result = run_episode(spec, sc, dt=dt, max_time=max_time, seed=seed,
                                     hand_noise=hand_noise, world=world_obj, on_tick=on_tick,
                                     progress=lambda t: status.update(status_line(t)))
    finally:
        if recorder is not None:
            recorder.close()
    data = result.to_json()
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
            f"{k}={v}" for k, v in m.items() if k != "idle_time")
            + "; idle " + ", ".join(f"{a} {v:.1f} s" for a, v in m["idle_time"].items()),
            highlight=False)
        if result.failure:
            out.print(f"[red]{result.failure}[/red]")
        if png is not None:
            out.print(f"chart: {png}")
        if recorder is not None:
            how = (f"{recorder.frames_written} frames, {recorder.width}x{recorder.height} at "
                   f"{recorder.fps:.3g} fps from camera {recorder.camera}")
            if video is not None:
                out.print(f"video: {video} ({how})", highlight=False)
            if frames is not None:
                out.print(f"frames: {frames} ({how}, as PNG)", highlight=False)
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
