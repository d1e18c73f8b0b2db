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
    seen any motion. Once settled, the hand is moving again as soon as the mean of its last
    three poses is more than ``onset_distance`` from where it settled, whatever its speed: the
    speed estimate needs 60-100 ms to see a fast start and never sees a creep below
    ``speed_on``; the distance sees both (issue 10). ``why`` says which: "acquired", "moving",
    "onset" or "still".

    A hand also settles as soon as the mean of its last three poses has stayed within half of
    ``onset_distance`` for ``settle`` seconds (paper-notes N27): the speed estimate's slow
    average takes a second after a hand stops to fall below ``speed_off``, and every robot
    waited for it. Until that estimate has fallen below ``speed_off`` once, it does not make the
    settled hand moving again; the onset distance does.
    """

    __slots__ = ("p", "est", "moving", "last_fast", "speed", "recent", "anchor", "why",
                 "since", "armed", "fit")

    def __init__(self, params: TriggerParams) -> None:
        self.p = params
        self.est: tuple[RateEstimator, RateEstimator, RateEstimator] | None = None
        self.moving = False
        self.last_fast = -math.inf
        self.speed = 0.0
        self.recent: list = []  # the last three poses (a mean over three ticks halves the noise)
        self.anchor: tuple[float, float, float] | None = None  # where the hand settled
        self.why = "absent"
        # the three-pose mean the hand has stayed near, and since when (None: no pose yet)
        self.since: tuple[tuple[float, float, float], float] | None = None
        # running sums for least-squares fits through the poses since then (t from its time, x
        # from its mean): n, Σt, Σt², Σt³, Σt⁴, then per axis Σx, Σtx, Σt²x, Σx² (x, y, z each)
        self.fit = [0.0] * 17
        self.armed = True  # the speed estimate may make the hand moving

    def _forget(self) -> None:
        self.est = None
        self.recent = []
        self.anchor = None
        self.since = None
        self.armed = True

    def _fit_still(self, p: TriggerParams, span: float) -> bool:  # span: the window, s
        """Is the hand still, read from a line and a parabola through the window's poses?

        The window's distance test alone let noise settle a hand moving at 3-4 cm/s: its two
        ends are single three-pose means (1.7 mm of noise per axis on 3 mm poses). The
        least-squares slope through every pose of the window has a tenth of that noise at 100 Hz,
        and the hand is still only if that slope plus twice its standard error (from the
        residuals, so a noisier or sparser tracker waits longer) is below ``speed_off``.

        A hand that turns back stays within the window for half a second at its turning point
        (3 cm either way at 0.5 Hz, 9 cm/s at its fastest), and a line through the turn is flat.
        A parabola through the same poses sees the turn: the speed at the window's ends, the
        slope plus half the span times the fitted acceleration, must be below ``speed_off`` too.
        (Below ``speed_on`` let one swing in 300 of 2 cm at 0.7 Hz through; ``speed_off`` costs
        a still hand 0.03 s of median settle, 0.11 s at the 90th percentile, 3 mm of noise.)
        Too few poses, or a NaN: moving.
        """
        f = self.fit
        n, st, stt, s3, s4 = f[0], f[1], f[2], f[3], f[4]
        if n < 5.0:
            return False
        ctt = stt - st * st / n
        # the parabola: t² with its projection on 1 and t removed (Gram-Schmidt on the sums)
        ct2 = s3 - st * stt / n  # Σ (t - t̄) t²
        q = s4 - stt * stt / n - ct2 * ct2 / ctt if ctt > 1e-12 else 0.0
        if not (ctt > 1e-12 and q > 1e-18):
            return False
        slope2 = 0.0
        acc2 = 0.0
        rss = 0.0
        for k in range(3):
            sx, stx, st2x, sxx = f[5 + k], f[8 + k], f[11 + k], f[14 + k]
            cx = stx - st * sx / n  # Σ (t - t̄) x
            b = cx / ctt
            c2x = st2x - stt * sx / n - ct2 * b  # Σ (t² residual) x
            c = c2x / q
            slope2 += b * b
            acc2 += 4.0 * c * c
            rss += sxx - sx * sx / n - b * cx - c * c2x
        slope = math.sqrt(slope2)
        se = math.sqrt(max(rss, 0.0) / (3.0 * (n - 3.0)) / ctt)
        return (slope + 2.0 * se < p.speed_off
                and slope + 0.5 * span * math.sqrt(acc2) < p.speed_off)  # NaN: False

    def _restart(self, origin, t: float, pos) -> tuple[tuple[float, float, float], float]:
        """The window starts again at ``origin`` (a three-pose mean) at ``t``, with ``pos``."""
        since = self.since = (tuple(origin), t)
        self.fit = [0.0] * 17
        self._fit_add(pos, origin, 0.0)
        return since

    def _fit_add(self, pos, origin, dt: float) -> None:
        f = self.fit
        t2 = dt * dt
        f[0] += 1.0
        f[1] += dt
        f[2] += t2
        f[3] += t2 * dt
        f[4] += t2 * t2
        for k in range(3):
            x = pos[k] - origin[k]
            f[5 + k] += x
            f[8 + k] += dt * x
            f[11 + k] += t2 * x
            f[14 + k] += x * x

    def absent(self) -> bool:
        self._forget()
        self.moving = False
        self.speed = 0.0
        self.why = "absent"
        return False

    def unknown(self, t: float) -> bool:
        self._forget()
        self.moving = True
        self.last_fast = t
        self.speed = math.inf
        self.why = "unknown"
        return True

    def update(self, pos, t: float) -> bool:
        p = self.p
        rec = self.recent
        rec.append(pos)
        if len(rec) > 3:
            del rec[0]
        if self.est is None:
            self.est = (RateEstimator(pos[0], t, p.tau_fast, p.tau_slow),
                        RateEstimator(pos[1], t, p.tau_fast, p.tau_slow),
                        RateEstimator(pos[2], t, p.tau_fast, p.tau_slow))
            self.moving = True
            self.last_fast = t
            self.speed = 0.0
            self.anchor = None
            self._restart(pos, t, pos)
            self.armed = True
            self.why = "acquired"
            return True
        ex, ey, ez = self.est
        v = math.sqrt(ex.update(pos[0], t) ** 2 + ey.update(pos[1], t) ** 2
                      + ez.update(pos[2], t) ** 2)
        self.speed = v
        n = len(rec)
        mean = (sum(q[0] for q in rec) / n, sum(q[1] for q in rec) / n,
                sum(q[2] for q in rec) / n)
        near = 0.5 * p.onset_distance
        ref = self.since
        if ref is None or not math.dist(mean, ref[0]) <= near:  # NaN: never near
            ref = self._restart(mean, t, pos)
        else:
            self._fit_add(pos, ref[0], t - ref[1])
        if v < p.speed_off:
            self.armed = True
        if v > p.speed_on and self.armed:
            self.moving = True
            self.anchor = None
            self.why = "moving"
        if v >= p.speed_off:
            self.last_fast = t
        if self.moving and (t - self.last_fast >= p.settle
                            or (t - ref[1] >= p.settle and self._fit_still(p, t - ref[1]))):
            self.moving = False
            if t - self.last_fast >= p.settle:
                # The fast average, not the last pose: it has a quarter of a pose's noise.
                self.anchor = (ex.fast, ey.fast, ez.fast)
            else:
                self.anchor = mean
                self.armed = False
            self.why = "still"
        if not self.moving and self.anchor is not None:
            a = self.anchor
            mx, my, mz = mean[0] - a[0], mean[1] - a[1], mean[2] - a[2]
            if not mx * mx + my * my + mz * mz <= p.onset_distance * p.onset_distance:
                self.moving = True
                self.last_fast = t
                self.anchor = None
                self._restart(mean, t, pos)
                self.armed = True
                self.why = "onset"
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
