"""Speed and separation monitoring (ISO/TS 15066:2016, 5.5.4): the protective separation
distance and the robot speed it allows.

The standard's Eq. (1) for constant speeds over the reaction and stopping interval,

    S_p = v_h (T_r + T_s) + v_r T_r + S_s + C + Z_d + Z_r,

with the robot braking at a constant deceleration a (``safety.stop_decel``) from v_r:
T_s = v_r / a and S_s = v_r^2 / (2 a). A robot moving at v_r is within the limit when the
measured separation S is at least S_p. Pure functions of numbers: the evaluation measures with
them (``ssm_violation_time``), the ``ssm`` baseline and the method's own speed limit use them.
"""

from __future__ import annotations

import math

from .task import SafetyParams

__all__ = ["allowed_speed", "protective_separation"]


def protective_separation(v_h: float, v_r: float, p: SafetyParams) -> float:
    """S_p (m) for a person approaching at ``v_h`` and a robot moving at ``v_r`` (m/s)."""
    a = p.stop_decel
    t_s = v_r / a
    return (v_h * (p.reaction_time + t_s) + v_r * p.reaction_time + v_r * v_r / (2.0 * a)
            + p.intrusion + p.human_uncertainty + p.robot_uncertainty)


def allowed_speed(separation: float, v_h: float, p: SafetyParams) -> float:
    """The largest v_r with S_p(v_h, v_r) <= ``separation``; 0 where even a stopped robot is too
    close (S_p(v_h, 0) > separation). NaN separation or speed is 0: a robot that does not know
    where the person is does not move.

    S_p is a quadratic in v_r, v_r^2 / 2a + v_r (T_r + v_h / a) + (v_h T_r + C + Z_d + Z_r), so
    the limit is its positive root at S_p = ``separation``.
    """
    if not (math.isfinite(separation) and math.isfinite(v_h)):
        return 0.0
    a = p.stop_decel
    alpha = 1.0 / (2.0 * a)
    beta = p.reaction_time + v_h / a
    gamma = (v_h * p.reaction_time + p.intrusion + p.human_uncertainty
             + p.robot_uncertainty - separation)
    if gamma >= 0.0:
        return 0.0
    return (-beta + math.sqrt(beta * beta - 4.0 * alpha * gamma)) / (2.0 * alpha)
