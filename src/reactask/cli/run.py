"""``reactask run``: one episode of a task in a world, alone or with a scripted person; its
timeline, hazards and metrics, and optionally a chart, a Foxglove log or live view, a video."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any, Optional

import typer

from ..eval.methods import METHODS as _METHODS
from .app import app
from .common import UserError, World, emit, err, find_task, out, status, world_option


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


@app.command(rich_help_panel="Run")
def run(
    task: str = typer.Argument(..., help="A shipped task name or a spec file."),
    scenario: Optional[str] = typer.Option(None, "--scenario", "-s",
                                           help="A shipped scenario name or a scenario file."),
    world: World = world_option(),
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

    try:
        check_method(method)
    except MethodError as e:
        raise UserError(str(e)) from None
    rendering = video is not None or frames is not None
    width = height = 0
    if rendering:
        if world is not World.mujoco:
            given = [o for o, v in (("--video", video), ("--frames", frames)) if v]
            raise typer.BadParameter(f"rendering needs --world mujoco (the {world.value} world has "
                                     f"no 3-D scene to render)", param_hint=given)
        width, height = _size(size)
        if not fps > 0:
            raise typer.BadParameter(f"must be positive, got {fps:g}", param_hint="'--fps'")
        if video is not None and (width % 2 or height % 2):
            raise typer.BadParameter(f"an H.264 video needs an even width and height, got "
                                     f"{width}x{height}", param_hint="'--size'")
    base_spec = find_task(task)
    sc = find_scenario(scenario) if scenario else None
    if sc is not None and not same_task(sc, base_spec):
        raise UserError(f"scenario {sc.name!r} is written for task {sc.task!r}, not "
                        f"{base_spec.name!r}")
    spec = method_spec(base_spec, method)  # the spec as it runs (omega1: its own Ω_H)
    engine = engine_for(base_spec, method)
    world_obj = None
    if world is World.mujoco:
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
                              "world": world.value, "dt": dt, "seed": seed,
                              "hand_noise": hand_noise})

    def status_line(t: float) -> str:
        line = f"simulated {t:6.1f} s"
        return line + (f", {recorder.frames_written} frames" if recorder is not None else "")

    try:
        with status("rendering…" if recorder is not None else "running…",
                    json_=json_) as update:
            result = run_episode(spec, sc, dt=dt, max_time=max_time, seed=seed,
                                 hand_noise=hand_noise, world=world_obj, on_tick=on_tick,
                                 on_step=on_step, engine=engine,
                                 progress=lambda t: update(status_line(t)))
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
        emit(data)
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
