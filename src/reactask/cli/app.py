"""The ``reactask`` application: the root command and the error boundary.

Errors in user input (a bad spec, an unknown task, a malformed feature list) print one clear
line to stderr and exit 1; they never show a traceback. A rendering option that cannot apply
(``--video`` without ``--world mujoco``, an odd ``--size``, an unknown ``--camera``) or an
unknown ``--world`` is a usage error, like an unknown option: exit 2 with the usage line.
Each command group is a module of this package that registers its commands on :data:`app`.
"""

from __future__ import annotations

import sys
from typing import Any

import typer
import typer.core
from rich.text import Text

from ..core.reaction import MatrixError
from ..core.task import SpecError
from .common import UserError, err, out

def _flags_without_type() -> None:
    """typer 0.29 prints ``<bool>`` beside every flag (``--json <bool>``), which takes no value:
    show no type for a flag, as click's own help does. Only where typer has the hook."""
    option = getattr(typer.core, "TyperOption", None)
    shown = getattr(option, "display_type_rich", None)
    if option is None or shown is None or getattr(shown, "_reactask", False):
        return

    def display_type_rich(self: Any, ctx: Any) -> str | None:
        return None if getattr(self, "is_flag", False) else shown(self, ctx)

    display_type_rich._reactask = True  # type: ignore[attr-defined]
    option.display_type_rich = display_type_rich


_flags_without_type()

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help="Human-aware reactive task planning of sequential robotic manipulation tasks.",
)


def _version(value: bool) -> None:
    if value:
        from .. import __version__

        out.print(f"reactask {__version__}", highlight=False)
        raise typer.Exit()


@app.callback()
def _root(version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                       help="Print the version and exit.")) -> None:
    """Human-aware reactive task planning of sequential robotic manipulation tasks."""


def main() -> None:
    try:
        app()
    except (SpecError, UserError, MatrixError) as e:
        # The message may quote the user's own text: never read it as markup.
        err.print(Text.assemble(("error:", "red"), " ", str(e)), highlight=False)
        sys.exit(1)
