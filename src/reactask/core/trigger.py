"""The mode trigger h = h_s + h_e of Eq. (10) and the estimators behind it.

h_s: a human is moving, from the speed of the tracked hand. h_e: a human contributes to the
robot's current subtask, from the time derivative of the features of its manipulate phase
(d_k^{i2} and the φ_l of r̄_k^{i2}). Both come from noisy poses, so both are estimated with a
fast/slow pair of exponential moving averages (the difference of two EMAs with lags τ_f, τ_s is
the slope of a ramp times τ_s - τ_f, with a fraction of a finite difference's noise) and switched
with hysteresis and a settle time.
"""

from __future__ import annotations

import math

from .task import TriggerParams


class RateEstimator:
    """d/dt of a scalar signal sampled at irregular times.

    Each EMA lags a ramp by L, with L <- (1 - α)(L + dt) at every sample (α = 1 - exp(-dt/τ));
    (fast - slow) / (L_slow - L_fast) is then exactly the slope of a ramp, whatever the sampling.
    """

    __slots__ = ("fast", "slow", "lf", "ls", "t", "tf", "ts")

    def __init__(self, value: float, t: float, tau_fast: float, tau_slow: float) -> None:
        # Also a vector (a numpy array, as the hand tracker's velocity): the two averages are
        # updated in place, so they must not be one object.
        self.fast = value
        self.slow = value + 0.0
        self.lf = 0.0
        self.ls = 0.0
        self.t = t
        self.tf = tau_fast
        self.ts = tau_slow

    def update(self, value: float, t: float) -> float:
        dt = t - self.t
        self.t = t
        if dt > 0.0:
            kf = math.exp(-dt / self.tf)
            ks = math.exp(-dt / self.ts)
            self.fast += (1.0 - kf) * (value - self.fast)
            self.slow += (1.0 - ks) * (value - self.slow)
            self.lf = kf * (self.lf + dt)
            self.ls = ks * (self.ls + dt)
        gap = self.ls - self.lf
        return (self.fast - self.slow) / gap if gap > 1e-12 else 0.0


class HumanMotion:
    """h_s for one human: is the hand moving? Fail safe: unknown counts as moving.

    A hand that is (re)acquired counts as moving until it has been slow for ``settle`` seconds,
    so that a person walking in is never taken for a static one by a filter that has not yet
    seen any motion.
    """

    __slots__ = ("p", "est", "moving", "last_fast", "speed")

    def __init__(self, params: TriggerParams) -> None:
        self.p = params
        self.est: tuple[RateEstimator, RateEstimator, RateEstimator] | None = None
        self.moving = False
        self.last_fast = -math.inf
        self.speed = 0.0

    def absent(self) -> bool:
        self.est = None
        self.moving = False
        self.speed = 0.0
        return False

    def unknown(self, t: float) -> bool:
        self.est = None
        self.moving = True
        self.last_fast = t
        self.speed = math.inf
        return True

    def update(self, pos, t: float) -> bool:
        p = self.p
        if self.est is None:
            self.est = (RateEstimator(pos[0], t, p.tau_fast, p.tau_slow),
                        RateEstimator(pos[1], t, p.tau_fast, p.tau_slow),
                        RateEstimator(pos[2], t, p.tau_fast, p.tau_slow))
            self.moving = True
            self.last_fast = t
            self.speed = 0.0
            return True
        ex, ey, ez = self.est
        v = math.sqrt(ex.update(pos[0], t) ** 2 + ey.update(pos[1], t) ** 2
                      + ez.update(pos[2], t) ** 2)
        self.speed = v
        if v > p.speed_on:
            self.moving = True
        if v >= p.speed_off:
            self.last_fast = t
        elif self.moving and t - self.last_fast >= p.settle:
            self.moving = False
        return self.moving


def human_moving_trigger(speed: float, eps: float) -> int:
    """h_s = 1(||ẋ_n||) of Eq. (10), with the tolerance eps of a real speed estimate."""
    return 1 if speed > eps else 0


def contribution_trigger(rates: list[tuple[float, bool]], eps: float) -> int:
    """h_e of Eq. (10): 1 if any manipulate-phase feature changes the way the task needs.

    ``rates`` holds (φ̇, decreasing_contributes): 1(-φ̇) for a feature entering positively, and the
    opposite change for one under a NOT (the note after Eq. 10).
    """
    for rate, decreasing in rates:
        if (rate < -eps) if decreasing else (rate > eps):
            return 1
    return 0


def mode_trigger(h_s: int, h_e: int) -> int:
    """h = h_s + h_e (Eq. 10), as a Boolean: 1 means human-aware mode."""
    return 1 if (h_s or h_e) else 0
