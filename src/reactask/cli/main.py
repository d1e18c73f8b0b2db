"""The ``reactask`` command line (entry point ``reactask.cli.main:main``). ``--json`` on every
command for scripts; text otherwise. The commands live in one module per group
(:mod:`.spec`, :mod:`.run`, :mod:`.paper`, :mod:`.evaluate`, :mod:`.deploy`); what they share is
:mod:`.common`; the application and its error boundary are :mod:`.app`."""

from __future__ import annotations

from . import commands  # noqa: F401 (registers every command on app)
from . import campaign  # noqa: F401 (after commands: last in the Evaluation panel)
from .app import app, main

__all__ = ["app", "main"]

if __name__ == "__main__":
    main()
