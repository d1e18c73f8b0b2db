"""A scenario's ``expect:`` checked against a run: the one check the CLI's ``run`` and the
scenario tests share, so that a user's scenario can serve as a test of their cell."""

from __future__ import annotations

from typing import Any, Sequence

from ..core.types import Mode, ModeSwitch

__all__ = ["cut_points", "unmet_cuts"]

# an expectation's key -> the ModeSwitch field it is compared with ("paper" is documentation:
# what the paper prints where the run differs)
_FIELDS = {"subtask": "cut_subtask", "features": "features", "cut_phase": "cut_phase",
           "next_subtask": "next_subtask"}


def cut_points(switches: Sequence[ModeSwitch]) -> list[ModeSwitch]:
    """The switches back to AM that chose a cut-point (they carry features)."""
    return [s for s in switches if s.to is Mode.AM and s.features is not None]


def _matches(s: ModeSwitch, want: dict[str, Any]) -> bool:
    if s.agent != want["agent"]:
        return False
    for key, val in want.items():
        f = _FIELDS.get(key)
        if f is None:
            continue
        if getattr(s, f) != (tuple(val) if isinstance(val, list) else val):
            return False
    return True


def _show(want: dict[str, Any]) -> str:
    parts = [f"{k}={v}" for k, v in want.items() if k in _FIELDS]
    return f"{want['agent']} " + " ".join(parts)


def unmet_cuts(switches: Sequence[ModeSwitch], expected: Sequence[dict[str, Any]]
               ) -> list[str]:
    """The expected cut-points (a scenario's ``expect.cut``, in order) that the run's switches
    back to AM do not show, each as a line saying what was expected and what the agent's
    cut-points after the last match were; [] when all are there, in that order."""
    got = cut_points(switches)
    k = 0
    out = []
    for want in expected:
        start = k
        while k < len(got) and not _matches(got[k], want):
            k += 1
        if k == len(got):
            seen = [(s.cut_subtask, list(s.features or ()), s.cut_phase)
                    for s in got[start:] if s.agent == want["agent"]]
            out.append(f"expected cut {_show(want)}; {want['agent']}'s cut-points "
                       f"(subtask, features, phase) were {seen or 'none'}")
            k = start  # the next expectation is looked for from the same place
            continue
        k += 1
    return out
