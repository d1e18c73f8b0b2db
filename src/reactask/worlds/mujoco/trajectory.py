"""Jerk-limited TCP reference motion for one arm (Ruckig, online: re-targeted every tick).

The engine gives a new TCP target every tick, and the target moves (it follows an object, or
the motion layer's way-points over obstacles). :class:`TcpProfile` turns that stream into a
smooth reference with bounded speed, acceleration and jerk: each :meth:`TcpProfile.step` is one
Ruckig update of ``dt`` from the current reference state (position, velocity, acceleration)
toward the target at rest, each axis on its own time-optimal profile. Ruckig's limits are per axis; to bound the *norm* of the velocity
(a robot's ``speed`` in the spec is a TCP speed), each axis gets the limits scaled by its share
of the direction to the target (velocity limits only: acceleration and jerk are the full ones on
every axis), so that a motion from rest is close to a straight line at no more than ``speed``
and a re-targeted one bends smoothly.

:meth:`TcpProfile.stop` brakes to rest with Ruckig's velocity interface (no coming back to a
point already passed) at the higher braking limits: this is the human-aware stop.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from ruckig import (ControlInterface, InputParameter, OutputParameter, Result, Ruckig,
                    RuckigError, Synchronization)

MAX_ACCEL = 1.5  # m/s^2, TCP, normal motion (UR-class arms: 1-2.5)
MAX_JERK = 15.0  # m/s^3
STOP_ACCEL = 3.0  # m/s^2, braking for a human-aware stop
STOP_JERK = 60.0
# Relative floor of an axis's limits: tiny limits on an axis that still moves make Ruckig's
# time synchronisation fail (seen: a 0.002 m/s limit while braking 0.02 m/s). With 0.2 the
# speed norm can exceed ``speed`` by at most 4 % (a move along one axis).
_FLOOR = 0.2


class TcpProfile:
    """Online jerk-limited reference of a TCP position (see the module docstring)."""

    def __init__(self, dt: float, max_speed: float, *, max_accel: float = MAX_ACCEL,
                 max_jerk: float = MAX_JERK) -> None:
        self.dt = float(dt)
        self.max_speed = float(max_speed)
        self.max_accel = float(max_accel)
        self.max_jerk = float(max_jerk)
        self._otg = Ruckig(3, self.dt)
        self._in = InputParameter(3)
        self._out = OutputParameter(3)
        # Each axis on its own time-optimal profile. Time synchronisation (Ruckig's default)
        # stretches an axis that is nearly there to the duration of the longest one, and may
        # send it away and back on the way (seen: 6 cm down on a move across at constant height).
        # With the speed limits scaled by the direction, a move from rest stays near the line.
        self._in.synchronization = Synchronization.No
        self.reset((0.0, 0.0, 0.0))

    @property
    def position(self) -> np.ndarray:
        return np.array(self._in.current_position, dtype=float)

    @property
    def velocity(self) -> np.ndarray:
        return np.array(self._in.current_velocity, dtype=float)

    def reset(self, position: Sequence[float]) -> None:
        """Put the reference at ``position``, at rest."""
        self._in.current_position = [float(v) for v in position]
        self._in.current_velocity = [0.0, 0.0, 0.0]
        self._in.current_acceleration = [0.0, 0.0, 0.0]

    def _limits(self, direction: np.ndarray, speed: float, accel: float, jerk: float) -> None:
        n = float(np.linalg.norm(direction))
        share = (np.abs(direction) / n) if n > 1e-9 else np.ones(3)
        self._in.max_velocity = list(speed * np.maximum(share, _FLOOR))
        # Acceleration and jerk are not scaled: a re-targeted axis that is still moving must
        # brake at the full limit (scaled, a 0.17 m/s axis braked at 0.3 m/s^2 and overshot the
        # new target by 5 cm).
        a_now = np.abs(np.asarray(self._in.current_acceleration, dtype=float))
        self._in.max_acceleration = list(np.maximum(accel, a_now * (1 + 1e-6)))
        self._in.max_jerk = [jerk] * 3

    def _update(self) -> np.ndarray:
        try:
            res = self._otg.update(self._in, self._out)
        except (RuckigError, ValueError):
            # Retry without the per-axis scaling (the norm may then reach sqrt(3) x speed for
            # one tick; seen only while re-targeting mid-brake).
            v = max(self._in.max_velocity)
            a = max(self._in.max_acceleration)
            j = max(self._in.max_jerk)
            self._in.max_velocity, self._in.max_acceleration, self._in.max_jerk = \
                [v] * 3, [a] * 3, [j] * 3
            try:
                res = self._otg.update(self._in, self._out)
            except (RuckigError, ValueError):
                res = None
        if res not in (Result.Working, Result.Finished):
            # Not expected with finite inputs; hold the reference rather than jump.
            self.reset(self._in.current_position)
            return self.position
        self._out.pass_to_input(self._in)
        return self.position

    def step(self, target: Sequence[float], speed: float | None = None) -> np.ndarray:
        """One ``dt`` toward ``target`` (reached at rest); the new reference position."""
        tgt = np.asarray(target, dtype=float)
        speed = self.max_speed if speed is None else min(float(speed), self.max_speed)
        self._in.control_interface = ControlInterface.Position
        self._limits(tgt - self.position, speed, self.max_accel, self.max_jerk)
        self._in.target_position = list(tgt)
        self._in.target_velocity = [0.0, 0.0, 0.0]
        self._in.target_acceleration = [0.0, 0.0, 0.0]
        return self._update()

    def stop(self) -> np.ndarray:
        """One ``dt`` of braking to rest where the reference is going; the new position."""
        v = self.velocity
        if not np.any(v) and not np.any(self._in.current_acceleration):
            return self.position
        self._in.control_interface = ControlInterface.Velocity
        self._limits(v, max(self.max_speed, float(np.linalg.norm(v))), STOP_ACCEL, STOP_JERK)
        self._in.target_velocity = [0.0, 0.0, 0.0]
        self._in.target_acceleration = [0.0, 0.0, 0.0]
        return self._update()
