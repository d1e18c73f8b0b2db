"""Deployment: serve a task's engine to a real cell over Zenoh, and replay a recorded log
through the engine to check that it decides the same."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any, Optional

import typer

from ..deploy.session import DEFAULT_MAX_AGE
from .app import app
from .common import UserError, emit, find_task, json_option, out


@app.command(rich_help_panel="Deployment")
def replay(
    file: Path = typer.Argument(..., help="An MCAP log written by reactask run --mcap."),
    json_: bool = json_option("Print the result as JSON."),
) -> None:
    """Re-run the engine on a log's observations and list differing decisions.

    The task and engine options come from the log; every decision is compared with the
    recorded one. Exit 0 when all agree, 2 when some differ. A log whose writer died (never
    closed) is read up to its last complete chunk, and says so."""
    from ..record.replay import ReplayError
    from ..record.replay import replay as replay_log

    try:
        result = replay_log(file)
    except ReplayError as e:
        raise UserError(str(e)) from None
    diffs = result["differences"]
    if json_:
        emit(result)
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


@app.command(rich_help_panel="Deployment")
def serve(
    spec: str = typer.Argument(..., help="A shipped task name or a spec file."),
    cell: str = typer.Option(..., "--cell", help="The cell's name: its keys are "
                                                 "reactask/<cell>/..."),
    config: Optional[Path] = typer.Option(
        None, "--config", help="A Zenoh JSON5 configuration file (default: router mode, "
                               "listening on tcp/127.0.0.1:PORT only, multicast scouting off)."),
    port: int = typer.Option(7447, "--port", help="Loopback port to listen on (without "
                                                  "--config)."),
    max_age: float = typer.Option(DEFAULT_MAX_AGE, "--max-age", help="Seconds without a fresh "
                                  "observation before every robot is stopped (HM)."),
    mcap: Optional[Path] = typer.Option(None, "--mcap", help="Record every tick to this MCAP "
                                        "file."),
    foxglove: bool = typer.Option(False, "--foxglove", help="Serve a Foxglove live view "
                                  "(ws://127.0.0.1:8765)."),
    duration: float = typer.Option(0.0, "--duration", help="Seconds to serve (0: until "
                                   "Ctrl-C)."),
    json_: bool = json_option("Print the final status as JSON."),
) -> None:
    """Serve a task's engine for one cell over Zenoh (docs/deploy.md).

    Observations in, one decision per robot out, a watchdog that stops every robot when the
    observations stop."""
    import signal

    try:
        from ..deploy.node import ReactaskNode
        from ..deploy.session import DeployError, listen_endpoints, loopback_config
    except ImportError as e:
        raise UserError(f"serve needs the deploy extra (pip install 'reactask[deploy]'): {e}"
                        ) from None
    task_spec = find_task(spec)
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
        emit(status)
        return
    sys.stdout.write(f"served {status['ticks']} ticks in {status['uptime_s']:.1f} s: "
                     f"{status['received']} observations received, {status['rejected']} "
                     f"rejected, {status['stale_stops']} watchdog stop rounds, "
                     f"{status['restarts']} publisher restarts\n")
    for why, n in status["reasons"].items():
        sys.stdout.write(f"  rejected {n}: {why}\n")
    if status["recorder_errors"]:
        sys.stdout.write(f"  recorder errors: {status['recorder_errors']}\n")


