"""Visualisation of reactask run results: Gantt-like charts (matplotlib) and text summaries.

Depends only on the run-result dict shape of ``reactask run --json``. ``text_summary`` needs no
plotting library; ``gantt`` and ``save`` need the ``viz`` extra (matplotlib).
"""

from typing import Any

from .summary import text_summary

__all__ = ["gantt", "save", "text_summary"]


def __getattr__(name: str) -> Any:
    if name in ("gantt", "save"):
        import importlib

        return getattr(importlib.import_module(".chart", __name__), name)
    raise AttributeError(name)
