"""The task progress monitor, equation by equation (Eq. 1-9, 11-13).

These small functions are the paper's algebra on Booleans; the engine (:mod:`.engine`) runs the
same algebra tick by tick, with the two latches that make it executable (docs/paper-notes.md,
N1 and N2): the gate of Ω_k^i that opens a phase is remembered once it has opened, and the
active coefficient a_k^i decides which subtask *starts*, not whether a started one may finish.
"""

from __future__ import annotations

from typing import Sequence

Bits3 = tuple[int, int, int]


def heaviside(x: float, eps: float = 0.0) -> int:
    """Eq. (3), with the tolerance ε a measured distance needs: 1 if x > ε else 0."""
    return 1 if x > eps else 0


def feature_vector(d1: float, d2: float, d3: float, eps: Sequence[float] = (0.0, 0.0, 0.0)
                   ) -> Bits3:
    """r_k^i of Eq. (2) from the distances d_k^{i1}, d_k^{i2}, d_k^{i3}."""
    return (heaviside(d1, eps[0]), heaviside(d2, eps[1]), heaviside(d3, eps[2]))


def omega(r_prev3: int, rbar_prev3: int, r: Bits3, rbar: Bits3) -> Bits3:
    """diag(Ω_k^i) of Eq. (7): each phase opens once the one before it is done."""
    return (
        int(not r_prev3 and not rbar_prev3),
        int(not r[0] and not rbar[0]),
        int(not r[1] and not rbar[1]),
    )


def phase_priority(a: int, om: Bits3, r: Bits3, rbar: Bits3) -> Bits3:
    """p_k^i = a_k^i Ω_k^i (r_k^i + r̄_k^i) of Eq. (6); the sum of Booleans is read as OR."""
    return tuple(int(bool(a) and bool(om[j]) and bool(r[j] or rbar[j])) for j in range(3))  # type: ignore[return-value]


def active_coefficient(prev_pending: int, pending: int, latest_target: bool = True) -> int:
    """a_k^i of Eq. (8): the previous subtask's goal is met, this one's is not.

    ``pending`` is r_k^{i2} ∨ r̄_k^{i2} (the manipulation still has to happen, counting a
    hold that the other agents still need); ``latest_target`` is False once the object has been
    given a new target by a later subtask.
    """
    return int(latest_target and not prev_pending and bool(pending))


def monitor(priorities: Sequence[Bits3]) -> tuple[int, ...]:
    """m_k of Eq. (9): the phase priorities of all subtasks, stacked."""
    return tuple(v for p in priorities for v in p)


def monitor_at(n_subtasks: int, subtask: int | None, phase: int | None) -> tuple[int, ...]:
    """The one-hot m_k (length 3 N_k) for a robot executing ``phase`` of ``subtask``."""
    m = [0] * (3 * n_subtasks)
    if subtask and phase and 1 <= subtask <= n_subtasks:
        m[3 * (subtask - 1) + phase - 1] = 1
    return tuple(m)


def first_active(pending: Sequence[int], latest: Sequence[bool] | None = None) -> int | None:
    """i_k^* = argmax_i a_k^i of Eq. (13), 1-based; the first if several are active."""
    prev = 0
    for i, p in enumerate(pending):
        ok = True if latest is None else latest[i]
        if active_coefficient(prev, p, ok):
            return i + 1
        prev = p if ok else 0
    return None


def environmental_features(pending: int, robot_far: int, humans_far: int, interrupted: int,
                           i_star: int | None) -> tuple[int, int, int, int]:
    """f = [f1, f2, f3, f4] of Sec. IV.B for the interrupted subtask i.

    f1 = 1(d_k^{i2}), f2 = 1(d_k^{i1}), f3 = 1(d_n^{ki}) (every human), f4 = 1(i - i_k^*).
    """
    f4 = 1 if (i_star is not None and interrupted - i_star > 0) else 0
    return (int(bool(pending)), int(bool(robot_far)), int(bool(humans_far)), f4)
