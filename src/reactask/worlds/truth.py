"""What a world knows of itself at one instant, for the evaluation: the ground truth.

The engine sees an :class:`~reactask.core.types.Observation` (a tracked hand with noise, latency
and dropouts; robots' TCPs; objects). The evaluation (:mod:`reactask.eval.hazards`) sees this
instead: every robot's and every person's body as capsules (:mod:`.bodies`), who holds which
object, and how fast everything moves — the same record from every world, so that a metric has
one definition.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from .bodies import Body

__all__ = ["PersonTruth", "RobotTruth", "Truth"]


@dataclass(frozen=True)
class RobotTruth:
    name: str
    body: Body
    tcp: np.ndarray  # (3,)
    tcp_speed: float  # m/s over the last tick
    closed: bool  # the gripper is commanded closed (or pressing: a push, a fix)
    holding: str | None  # the object the gripper holds, if any


@dataclass(frozen=True)
class PersonTruth:
    name: str
    inside: bool  # in the cell (a person outside has no body here)
    body: Body | None
    hand: np.ndarray  # (3,) the palm
    speed: float  # m/s of the hand over the last tick
    holding: str | None


@dataclass(frozen=True)
class Truth:
    time: float
    robots: tuple[RobotTruth, ...]
    people: tuple[PersonTruth, ...]
    objects: Mapping[str, tuple[float, float, float] | None]  # None: not in the world
    toppled: tuple[str, ...] = ()
