"""Baseline planners the engine is compared against (:mod:`reactask.eval.bench`).

``pytrees_tree``: the same reactive logic as a py_trees behaviour tree. py_trees is only needed
when that baseline is used, so it is imported lazily.
"""

from __future__ import annotations

from typing import Any

__all__ = ["PyTreesPlanner", "build_tree"]


def __getattr__(name: str) -> Any:
    if name in __all__:
        from . import pytrees_tree

        return getattr(pytrees_tree, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
