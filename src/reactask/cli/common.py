"""What every command shares: the consoles, the one-line user error, JSON output, task lookup,
the world option, and the quiet / progress / ``--json`` pattern (:func:`status`,
:func:`progress_bar`, :func:`finish`).

The pattern: with ``--json``, or when stderr is not a terminal (a script, a pipe, CI), a command
shows no spinner or bar and prints only its result; otherwise a spinner or bar on stderr shows
the work, and the result goes to stdout as text.
"""

from __future__ import annotations

import enum
import json
import os
import sys
from contextlib import contextmanager
from typing import Any, Callable, Iterator

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

# Piped output is read by grep and scripts: one table row a line, not wrapped at rich's 80
# columns for a non-terminal (COLUMNS, when set, still rules).
PIPE_WIDTH = 240


def console(stderr: bool = False) -> Console:
    c = Console(stderr=stderr, soft_wrap=True)
    if not c.is_terminal and "COLUMNS" not in os.environ:
        c = Console(stderr=stderr, soft_wrap=True, width=PIPE_WIDTH)
    return c


out = console()
err = console(stderr=True)


class UserError(Exception):
    """Wrong input from the user: printed as one line, exit code 1."""


class World(str, enum.Enum):
    """The ``--world`` option: an unknown world is a usage error (exit 2), like any choice."""

    kinematic = "kinematic"
    mujoco = "mujoco"


WORLD_HELP = "The world to run in: kinematic (default) or mujoco (physics; needs the sim extra)."


def world_option() -> Any:
    return typer.Option(World.kinematic, "--world", help=WORLD_HELP, case_sensitive=False)


def json_option(what: str = "Print JSON.") -> Any:
    return typer.Option(False, "--json", help=what)


def need_sim(world: World | str) -> None:
    """``--world mujoco`` without the sim extra installed: one line, exit 1."""
    if World(world) is World.mujoco:
        try:
            import mink  # noqa: F401
            import mujoco  # noqa: F401
        except ImportError as e:
            raise UserError(f"--world mujoco needs the sim extra (pip install "
                            f"'reactask[sim]'): {e}") from None


def emit(data: Any) -> None:
    sys.stdout.write(json.dumps(data, indent=2, ensure_ascii=False) + "\n")


def find_task(name_or_path: str) -> Any:
    from ..specs import find_task as find

    return find(name_or_path)


def quiet(json_: bool) -> bool:
    """No spinner or bar: the output is for a script, or stderr is not a terminal."""
    return json_ or not err.is_terminal


@contextmanager
def status(message: str, *, json_: bool) -> Iterator[Callable[[str], None]]:
    """A spinner on stderr with ``message`` while the block runs; yields ``update(text)``
    (a no-op when :func:`quiet`)."""
    if quiet(json_):
        yield lambda _text: None
        return
    with err.status(message) as s:
        yield s.update


@contextmanager
def progress_bar(label: str, total: int, unit: str = "",
                 *, json_: bool = False) -> Iterator[Callable[..., None]]:
    """A transient bar on stderr; yields ``update(completed=None, description=None,
    advance=0)``. Hidden when :func:`quiet`."""
    columns = [TextColumn("{task.description:<34}"), BarColumn(),
               TextColumn("{task.completed}/{task.total}" + (f" {unit}" if unit else "")),
               TimeElapsedColumn()]
    with Progress(*columns, console=err, transient=True, disable=quiet(json_)) as bar:
        job = bar.add_task(label, total=total)

        def update(completed: int | None = None, description: str | None = None,
                   advance: int = 0) -> None:
            kw: dict[str, Any] = {}
            if completed is not None:
                kw["completed"] = completed
            if description is not None:
                kw["description"] = description
            if advance:
                kw["advance"] = advance
            bar.update(job, **kw)

        yield update


def finish(data: Any, json_: bool, text: Callable[[], None]) -> None:
    """The result: ``data`` as JSON on stdout with ``--json``, else ``text()`` prints it."""
    if json_:
        emit(data)
    else:
        text()
