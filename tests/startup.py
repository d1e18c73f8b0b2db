"""Test helper: get an engine past its start-up stop.

Every robot starts stopped (HM) until the people have been reported absent, with no pose in the
cell, for ``trigger.absent_hold`` (reactask.core.presence). Tests of what comes after use this.
"""

from __future__ import annotations

from reactask.core import Engine, Mode


def clear_start(engine: Engine, positions: dict, t: float = 0.0, dt: float = 0.01) -> float:
    """Step ``engine`` with ``positions`` and every person absent until every robot is in AM;
    return the time of the last step (step the next observation after it)."""
    humans = {h: "absent" for h in engine.model.human_names}
    pos = {k: v for k, v in positions.items() if k not in humans}
    hold = engine.spec.trigger.absent_hold
    for _ in range(int(hold / dt) + 3):
        tick = engine.step(engine.observation(t, pos, humans=humans))
        if all(d.mode is Mode.AM for d in tick.decisions):
            return t
        t = round(t + dt, 9)
    raise AssertionError(f"the robots did not start within {hold} s of a clear cell")
