"""The force of a contact between a robot and a person, by ISO/TS 15066:2016 Annex A.

The simulated people are kinematic (a scripted hand cannot be pushed), so no world measures a
force on them. The standard's own model of a transient contact gives one from what the world
does measure, the relative speed at first contact: the energy of the two effective masses goes
into the body region's spring, F = v_rel sqrt(μ k), μ = (1/m_H + 1/m_R)^-1 (Annex A.3, Eq. A.6
with E = F^2 / 2k), with the robot's effective mass m_R = M/2 + m_L (A.3.3; M the moving mass
of the arm, m_L the payload). Each region's effective spring constant k (Table A.2), effective
mass m_H (Table A.3) and transient force limit (twice the quasi-static limit of Table A.2, as
A.3.2 allows for these regions) are below. The report puts the estimate beside the limit; it is
an estimate, not a measurement.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["REGIONS", "Region", "transient_force"]


@dataclass(frozen=True)
class Region:
    name: str  # the standard's body region
    spring: float  # N/m, effective spring constant (Table A.2)
    mass: float  # kg, effective mass (Table A.3)
    limit: float  # N, transient contact limit (2 x the quasi-static limit of Table A.2)


# person body part (reactask.worlds.bodies) -> the standard's body region
REGIONS: dict[str, Region] = {
    "hand": Region("hands and fingers", 75e3, 0.6, 280.0),
    "forearm": Region("lower arms and wrist joints", 40e3, 2.0, 320.0),
    "upper_arm": Region("upper arms and elbow joints", 30e3, 3.0, 300.0),
    "torso": Region("chest", 25e3, 40.0, 280.0),
}


def transient_force(part: str, v_rel: float, robot_mass: float, payload: float = 0.0
                    ) -> tuple[float, float]:
    """(estimated peak force, transient limit) in N for a contact of the person's ``part`` at
    relative speed ``v_rel`` (m/s) with an arm of moving mass ``robot_mass`` carrying
    ``payload`` (kg)."""
    reg = REGIONS[part]
    m_r = robot_mass / 2.0 + payload
    mu = 1.0 / (1.0 / reg.mass + 1.0 / m_r)
    return abs(v_rel) * math.sqrt(mu * reg.spring), reg.limit
