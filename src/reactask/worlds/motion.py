"""Straight-line motion at bounded speed, shared by the kinematic robots and the scripted hand."""

from __future__ import annotations

import math
from typing import Sequence


def step_toward(p: Sequence[float], target: Sequence[float], step: float
                ) -> tuple[list[float], bool]:
    """Move p toward target by at most ``step`` metres; also say whether it arrived."""
    d = [target[0] - p[0], target[1] - p[1], target[2] - p[2]]
    n = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    if n <= step:
        return [float(target[0]), float(target[1]), float(target[2])], True
    s = step / n
    return [p[0] + d[0] * s, p[1] + d[1] * s, p[2] + d[2] * s], False
