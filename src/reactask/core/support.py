"""What holds an object up when a gripper lets go of it: the rule behind "never a release in
mid-air" (issue 12), from the observation alone.

An object is *supported* when it is at one of its subtasks' targets (within twice
``tolerances.target``: a placement ends within one, and a threaded block slides a little), or
when its bottom rests on a surface under its footprint: the table, a fixture
(``workspace.fixtures``), or the top of another object. Objects are their boxes (``size``,
upright: the tasks' objects are placed upright and a tilted one is not resting anyway).

The evaluation measures the same hazard on the world's ground truth with its own definition
(:mod:`reactask.eval.hazards`): the rule here may refuse a release the metric would pass, never
the other way round, so its gap is the tighter one.
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

from .task import table_of

__all__ = ["REST_GAP", "SupportModel", "table_box"]

# m: an object whose bottom is this close to a surface's top rests on it. Tighter than the
# evaluation's 1.5 cm (eval.hazards.SUPPORT_GAP), so that a release this rule allows is never one
# the evaluation calls mid-air.
REST_GAP = 0.01

def table_box(workspace: Mapping[str, Any] | None) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(centre, size) of ``workspace.table`` (the default table where the spec gives none)."""
    return table_of(workspace)


def _surfaces(workspace: Mapping[str, Any] | None) -> list[tuple[float, float, float, float,
                                                                  float]]:
    """(top, x lo, x hi, y lo, y hi) of the table and every fixture."""
    boxes = [table_box(workspace)]
    fixtures = (workspace or {}).get("fixtures") or {}
    if isinstance(fixtures, Mapping):
        for f in fixtures.values():
            if isinstance(f, Mapping):
                try:
                    boxes.append((tuple(float(v) for v in f.get("position", (0, 0, 0))),
                                  tuple(float(v) for v in f.get("size", (0, 0, 0)))))
                except (TypeError, ValueError):
                    continue
    return [(c[2] + s[2] / 2, c[0] - s[0] / 2, c[0] + s[0] / 2, c[1] - s[1] / 2,
             c[1] + s[1] / 2) for c, s in boxes if len(c) == 3 and len(s) == 3]


class SupportModel:
    """:meth:`supported` for every object of a compiled task (``TaskModel``)."""

    def __init__(self, model: Any) -> None:
        spec = model.spec
        self._surfaces = _surfaces(spec.workspace)
        self._size = {model.index[o.name]: o.size for o in spec.objects}
        self._targets: dict[int, list[Any]] = {}
        for cr in model.robots:
            for st in cr.subtasks:
                self._targets.setdefault(st.obj, []).append(st)
        self._near = 2.0 * spec.tolerances.target

    def supported(self, o: int, ctx: Any) -> bool:
        """Whether object row ``o`` would stay where it is if let go (module docstring). A
        pose that is not finite is not supported."""
        P = ctx.P
        p = P[o]
        if not all(math.isfinite(v) for v in p):
            return False
        for st in self._targets.get(o, ()):
            if math.dist(p, st.target_now(ctx)) <= self._near:
                return True
        # resting: the highest surface under it (up to REST_GAP above its bottom) is at most
        # REST_GAP below it
        h = self.drop(o, ctx)
        return h is not None and h <= REST_GAP

    def drop(self, o: int, ctx: Any) -> float | None:
        """How far object row ``o``'s bottom is above the highest surface under it — the
        table, a fixture or another object's top, under its footprint (m) — or None where
        nothing is under it or its pose is not finite. What a robot lowers an object by to set
        it down (paper-notes N28)."""
        P = ctx.P
        p = P[o]
        if not all(math.isfinite(v) for v in p):
            return None
        sx, sy, sz = self._size[o]
        bottom = p[2] - sz / 2
        best = None
        for top, x0, x1, y0, y1 in self._surfaces:
            if (top <= bottom + REST_GAP and x0 - sx / 2 < p[0] < x1 + sx / 2
                    and y0 - sy / 2 < p[1] < y1 + sy / 2 and (best is None or top > best)):
                best = top
        for q, size in self._size.items():
            r = P[q]
            if q == o or not all(math.isfinite(v) for v in r):
                continue
            top = r[2] + size[2] / 2
            if (top <= bottom + REST_GAP and abs(p[0] - r[0]) < (sx + size[0]) / 2
                    and abs(p[1] - r[1]) < (sy + size[1]) / 2 and (best is None or top > best)):
                best = top
        return None if best is None else max(0.0, bottom - best)

    def size(self, o: int) -> Sequence[float]:
        return self._size[o]
