"""The methods a run can be made with: the paper's, and the baselines a cell would use instead.

    method            the paper's method: the spec as it is (its Ω_H), EngineOptions(), with
                      the physical safety of paper-notes N22 (speed and separation
                      monitoring, no release in mid-air, no tug)
    paper             the paper's method as printed: the method without N22
    stop_on_human     usual industrial practice: every robot stops while a person is in the
                      cell and resumes the interrupted motion when they leave
    no_collaboration  the method without the collaboration vectors r̄ in the progress tracking
    omega1            the method with Ω_H^1 (Eq. 14) instead of the spec's matrix
    ssm               ISO/TS 15066 speed and separation monitoring as a protective stop: a
                      robot stops while a person is closer than the standard's protective
                      separation distance (spec ``safety:``) and resumes the interrupted
                      motion; no cut-points
    no_trigger        never stops for a person (Fig. 13's "without"): what a cell without the
                      method's mode trigger does; not a safe configuration, a reference

``reactask run --method NAME`` and ``reactask montecarlo --methods A,B`` take these names.
"""

from __future__ import annotations

import dataclasses

from ..core.engine import Engine, EngineOptions
from ..core.reaction import CoefficientMatrix, builtin_matrix
from ..core.task import TaskSpec

__all__ = ["DEFAULT_METHODS", "METHODS", "MethodError", "check_method", "engine_for",
           "method_spec", "parse_methods"]

METHODS: dict[str, tuple[EngineOptions, CoefficientMatrix | None]] = {
    "method": (EngineOptions(), None),
    "paper": (EngineOptions(separation=False), None),
    "stop_on_human": (EngineOptions(trigger="presence", cut_points=False, separation=False),
                      None),
    "no_collaboration": (EngineOptions(collaboration=False), None),
    "omega1": (EngineOptions(), builtin_matrix(1)),
    "ssm": (EngineOptions(trigger="ssm", cut_points=False, separation=False), None),
    "no_trigger": (EngineOptions(trigger="none", separation=False), None),
}

# What a Monte-Carlo compares when not told otherwise (the README's tables).
DEFAULT_METHODS = ("method", "paper", "stop_on_human", "ssm", "no_collaboration", "omega1",
                   "no_trigger")


class MethodError(ValueError):
    """A method name that is not one of :data:`METHODS`."""


def check_method(name: str) -> str:
    """``name``, or :class:`MethodError` naming the methods there are."""
    if name not in METHODS:
        raise MethodError(f"unknown method {name!r}; methods are {', '.join(METHODS)}")
    return name


def method_spec(spec: TaskSpec, name: str) -> TaskSpec:
    """The spec a method runs: the same, or with its own Ω_H (omega1)."""
    matrix = METHODS[check_method(name)][1]
    return spec if matrix is None else dataclasses.replace(spec, reaction=matrix)


def engine_for(spec: TaskSpec, name: str) -> Engine:
    """An engine running ``spec`` with method ``name`` (on :func:`method_spec`'s spec)."""
    return Engine(method_spec(spec, name), METHODS[check_method(name)][0])


def parse_methods(text: str) -> tuple[str, ...]:
    """``"method,stop_on_human"`` -> the names, checked, in order, without repeats."""
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise MethodError("give at least one method")
    return tuple(dict.fromkeys(check_method(n) for n in names))
