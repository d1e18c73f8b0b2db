"""What a world knows of itself at one instant, for the evaluation: the ground truth.

The engine sees an :class:`~reactask.core.types.Observation` (a tracked hand with noise, latency
and dropouts; robots' TCPs; objects). The evaluation (:mod:`reactask.eval.hazards`) sees this
instead: every robot's and every person's body as capsules (:mod:`.bodies`), who holds which
object, and how fast everything moves — the same record from every world, so that a metric has
one definition.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Callable, Mapping

from .bodies import Body

__all__ = ["PersonTruth", "RobotTruth", "Truth"]


@dataclass(frozen=True)
class RobotTruth:
    """One robot. ``body`` is built on first use from ``shape`` (a world passes a function):
    a tick with nobody in the cell never needs it."""

    name: str
    shape: Callable[[], Body] = field(repr=False, compare=False)
    tcp: tuple[float, float, float] = (0.0, 0.0, 0.0)
    tcp_speed: float = 0.0  # m/s over the last tick
    closed: bool = False  # the gripper is commanded closed (or pressing: a push, a fix)
    holding: str | None = None  # the object the gripper holds, if any

    @cached_property
    def body(self) -> Body:
        return self.shape()


@dataclass(frozen=True)
class PersonTruth:
    name: str
    inside: bool  # in the cell (a person outside has no body here)
    shape: Callable[[], Body | None] = field(repr=False, compare=False)
    hand: tuple[float, float, float] = (0.0, 0.0, 0.0)  # the palm
    speed: float = 0.0  # m/s of the hand over the last tick
    holding: str | None = None

    @cached_property
    def body(self) -> Body | None:
        return self.shape() if self.inside else None


@dataclass(frozen=True)
class Truth:
    time: float
    robots: tuple[RobotTruth, ...]
    people: tuple[PersonTruth, ...]
    objects: Mapping[str, tuple[float, float, float] | None]  # None: not in the world
    toppled: tuple[str, ...] = ()
