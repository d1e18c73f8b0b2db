"""``reactask campaign``: a Monte-Carlo run on Ray whose episodes are stored as they finish, so
that a killed campaign resumes where it was, and ``reactask campaign --out DIR`` reads a store
back as the Monte-Carlo's table (:mod:`reactask.eval.campaign`)."""

from __future__ import annotations

import signal
import sys
from pathlib import Path
from typing import Any, Optional

import typer
from rich.text import Text

from ..eval.methods import DEFAULT_METHODS
from ..eval.methods import METHODS as _METHODS
from .app import app
from .evaluate import check_runs, print_montecarlo
from .common import (
    WORLD_HELP,
    UserError,
    World,
    emit,
    err,
    find_task,
    json_option,
    need_sim,
    progress_bar,
)

EPISODES, SEED, MAX_TIME = 100, 0, 120.0  # montecarlo's defaults, for a new campaign


@app.command(rich_help_panel="Evaluation")
def campaign(
    task: Optional[str] = typer.Argument(
        None, help="A shipped task name or a spec file; may be left out to resume or show "
                   "the store of --out."),
    out_dir: Optional[Path] = typer.Option(
        None, "--out", help="The campaign's store: a new or empty directory, or one to "
                            "resume or show. Required."),
    episodes: Optional[int] = typer.Option(
        None, "--episodes", "-n", help=f"Randomized episodes (a new campaign: {EPISODES}; a "
                                       f"stored one: its own; more grows it)."),
    seed: Optional[int] = typer.Option(
        None, "--seed", help=f"Seed: episode e draws from (seed, e) only (new: {SEED})."),
    world: Optional[World] = typer.Option(None, "--world", help=WORLD_HELP,
                                          case_sensitive=False),
    methods: Optional[str] = typer.Option(
        None, "--methods", help="Comma-separated, of: " + ", ".join(_METHODS)
                                + f" (new: {','.join(DEFAULT_METHODS)})."),
    max_time: Optional[float] = typer.Option(
        None, "--max-time", help=f"Simulated seconds before an episode fails (new: "
                                 f"{MAX_TIME:g})."),
    address: Optional[str] = typer.Option(
        None, "--address", help="Join the Ray cluster there (HOST:6379, or auto) instead of "
                                "starting Ray on this machine."),
    workers: Optional[int] = typer.Option(
        None, "--workers", "-j", help="Episodes at a time (default: every core, or the "
                                      "cluster's CPUs); 1 without --address runs inline, "
                                      "without Ray. The rows do not depend on it."),
    json_: bool = json_option("Print montecarlo's JSON, plus \"store\"."),
) -> None:
    """A Monte-Carlo campaign on Ray, stored as it runs, resumable.

    Runs the episodes of `reactask montecarlo` (the same draws, methods and
    metrics) on Ray and writes each to --out as it finishes: DIR/campaign.json
    and one Parquet file an episode in DIR/rows, one row per method. Run the
    same command again after a kill or Ctrl-C and it runs only the missing
    episodes; the table is the one an uninterrupted run gives, whatever the
    number of workers. A store refuses to resume with another spec, seed,
    world, methods or --max-time. `reactask campaign --out DIR` resumes, or
    prints the stored table when every episode is there.

    On several machines: `ray start --head` on one (it prints its address,
    HOST:6379), `ray start --address HOST:6379` on each of the others, each
    with the same reactask installed; then run
    `reactask campaign TASK --out DIR --address HOST:6379` on one of them
    (the store is written where the command runs). Needs the campaign extra:
    pip install 'reactask\\[campaign]'."""
    from ..eval.campaign import MANIFEST as manifest_name
    from ..eval.campaign import (
        CampaignError,
        load_manifest,
        load_result,
        run_campaign,
        stored_episodes,
    )
    from ..eval.methods import MethodError, parse_methods

    if out_dir is None:
        raise UserError("--out DIR is required: the directory of the campaign's store (new, "
                        "empty, or one to resume)")
    stored = None
    if (out_dir / manifest_name).is_file():
        try:
            stored = load_manifest(out_dir)
        except CampaignError as e:
            raise UserError(str(e)) from None
    elif task is None:
        raise UserError(f"{out_dir} holds no campaign ({manifest_name}): give the TASK to "
                        f"start one there")
    try:
        chosen = parse_methods(methods) if methods is not None else (
            stored.methods if stored else DEFAULT_METHODS)
    except MethodError as e:
        raise UserError(str(e)) from None
    n = episodes if episodes is not None else (stored.episodes if stored else EPISODES)
    s = seed if seed is not None else (stored.seed if stored else SEED)
    w = world.value if world is not None else (stored.world if stored else "kinematic")
    mt = max_time if max_time is not None else (stored.max_time if stored else MAX_TIME)
    check_runs(n, s, workers)
    if not mt > 0:
        raise UserError(f"--max-time must be more than 0, got {mt}")

    show_only = (stored is not None and task is None and n == stored.episodes
                 and (s, w, mt) == (stored.seed, stored.world, stored.max_time)
                 and set(chosen) == set(stored.methods)
                 and set(range(n)) <= stored_episodes(out_dir))
    run_info: dict[str, Any] = {"ran": 0, "skipped": n, "backend": None, "workers": 0}
    if not show_only:
        ref = task if task is not None else stored.task  # type: ignore[union-attr]
        spec = find_task(ref)  # an unknown task is a SpecError: exit 1
        need_sim(w)
        done = 0

        def progress(k: int, total: int) -> None:
            nonlocal done
            done = k
            update(completed=k)

        def on_term(signum: int, frame: Any) -> None:
            raise KeyboardInterrupt

        # `kill PID` as Ctrl-C: the episodes in flight are cancelled, the Ray instance this
        # command started is shut down, and the message says what is stored
        previous = signal.signal(signal.SIGTERM, on_term)
        try:
            with progress_bar(f"campaign {spec.name}", n, "episodes", json_=json_) as update:
                run = run_campaign(ref, n, s, out_dir, world=w, methods=chosen, max_time=mt,
                                   address=address, workers=workers, progress=progress)
        except KeyboardInterrupt:
            err.print(Text(f"interrupted: {done} of {n} episodes are stored in {out_dir}; "
                           f"the same command resumes", style="yellow"), highlight=False)
            raise typer.Exit(130) from None
        except ValueError as e:  # CampaignError; an intervention that cannot be drawn
            raise UserError(str(e)) from None
        finally:
            signal.signal(signal.SIGTERM, previous)
        run_info = run.to_dict()
    try:
        data = load_result(out_dir)
    except CampaignError as e:
        raise UserError(str(e)) from None
    data["store"].update({k: v for k, v in run_info.items() if k != "path"})
    if json_:
        emit(data)
        return
    print_montecarlo(data)
    st = data["store"]
    how = (f"ran {st['ran']} now ({st['backend']}, {st['workers']} at a time, "
           f"{st['seconds']:.0f} s)" if st["ran"] else "nothing to run")
    sys.stdout.write(f"store {out_dir}: {st['episodes_stored']} of {st['episodes_requested']} "
                     f"episodes; {how}\n")
