"""The cell as a Foxglove ``SceneUpdate`` (the 3D panel), in frame ``cell``.

Each tick's update first deletes everything and then draws the whole cell again: any message
then shows the complete scene, so seeking in a recording shows what was there at that time,
and a person or an object that is gone is not left behind. Drawn:

* ``robot/<A>``: the end effector (a sphere, green in AM, red in HM, gray when idle), a line
  from the arm's base, and a label ``A1 AM S3 manipulate``;
* ``target/<A>``: the decision's target (a small translucent sphere, a thin line to it);
* ``object/<O>``: a box of the spec's size and colour, at its observed pose and orientation
  (not drawn while invalid, e.g. not yet added);
* ``human/<H>``: the tracked hand (a sphere; gray when unknown; not drawn when absent);
* ``table`` and ``fixture/<name>`` from the spec's ``workspace``.
"""

from __future__ import annotations

import math
from typing import Any, Sequence

from ..core.task import TaskSpec
from ..core.types import Decision, Observation, Presence
from ..specs.colors import COLORS

FRAME = "cell"

MODE_COLORS = {"AM": (0.1, 0.75, 0.3, 1.0), "HM": (0.9, 0.15, 0.1, 1.0),
               "idle": (0.6, 0.6, 0.6, 1.0)}
SKIN = (0.92, 0.72, 0.6, 1.0)
EE_SIZE = 0.05
TARGET_SIZE = 0.025
HAND_SIZE = 0.06


def _finite(p: Sequence[float]) -> bool:
    return all(math.isfinite(v) for v in p)


class SceneBuilder:
    """Builds one ``foxglove.messages.SceneUpdate`` per tick for a task."""

    def __init__(self, spec: TaskSpec, entities: Sequence[str]) -> None:
        from foxglove import messages as fm

        self.fm = fm
        self.spec = spec
        self.index = {n: k for k, n in enumerate(entities)}
        self.robots = list(spec.robots)
        self.humans = [h.name for h in spec.humans]
        self.objects = list(spec.objects)
        self._static = self._static_parts()

    # -- primitives ---------------------------------------------------------------------------

    def _color(self, rgba: Sequence[float], alpha: float | None = None) -> Any:
        r, g, b, a = rgba
        return self.fm.Color(r=r, g=g, b=b, a=a if alpha is None else alpha)

    def _pose(self, p: Sequence[float], q: Sequence[float] | None = None) -> Any:
        fm = self.fm
        w, x, y, z = q if q is not None else (1.0, 0.0, 0.0, 0.0)
        return fm.Pose(position=fm.Vector3(x=p[0], y=p[1], z=p[2]),
                       orientation=fm.Quaternion(x=x, y=y, z=z, w=w))

    def _vec(self, v: Sequence[float]) -> Any:
        return self.fm.Vector3(x=v[0], y=v[1], z=v[2])

    def _sphere(self, p: Sequence[float], d: float, rgba: Sequence[float],
                alpha: float | None = None) -> Any:
        return self.fm.SpherePrimitive(pose=self._pose(p), size=self._vec((d, d, d)),
                                       color=self._color(rgba, alpha))

    def _cube(self, p: Sequence[float], size: Sequence[float], rgba: Sequence[float],
              q: Sequence[float] | None = None) -> Any:
        return self.fm.CubePrimitive(pose=self._pose(p, q), size=self._vec(size),
                                     color=self._color(rgba))

    def _line(self, a: Sequence[float], b: Sequence[float], rgba: Sequence[float],
              thickness: float, alpha: float | None = None) -> Any:
        fm = self.fm
        return fm.LinePrimitive(type=fm.LinePrimitiveLineType.LineStrip, thickness=thickness,
                                points=[fm.Point3(x=a[0], y=a[1], z=a[2]),
                                        fm.Point3(x=b[0], y=b[1], z=b[2])],
                                color=self._color(rgba, alpha))

    def _text(self, p: Sequence[float], text: str, size: float = 0.03) -> Any:
        return self.fm.TextPrimitive(pose=self._pose(p), billboard=True, font_size=size,
                                     scale_invariant=False,
                                     color=self._color((1.0, 1.0, 1.0, 1.0)), text=text)

    def _static_parts(self) -> list[tuple[str, dict[str, Any]]]:
        ws = self.spec.workspace or {}
        out: list[tuple[str, dict[str, Any]]] = []
        table = ws.get("table") if isinstance(ws, dict) else None
        if isinstance(table, dict) and "center" in table and "size" in table:
            out.append(("table", {"cubes": [self._cube(table["center"], table["size"],
                                                       (0.72, 0.6, 0.45, 1.0))]}))
        fixtures = ws.get("fixtures") if isinstance(ws, dict) else None
        if isinstance(fixtures, dict):
            for name, fx in fixtures.items():
                if isinstance(fx, dict) and "position" in fx:
                    rgba = COLORS.get(str(fx.get("color", "gray")).lower(), COLORS["gray"])
                    out.append((f"fixture/{name}", {"cubes": [self._cube(
                        fx["position"], fx.get("size", (0.1, 0.1, 0.1)), rgba)]}))
        return out

    # -- one tick -----------------------------------------------------------------------------

    def update(self, obs: Observation, decisions: Sequence[Decision]) -> Any:
        fm = self.fm
        t = max(0.0, obs.time)
        sec = int(t)
        stamp = fm.Timestamp(sec, min(int(round((t - sec) * 1e9)), 999_999_999))
        P = obs.positions.tolist()
        valid = obs.valid.tolist() if obs.valid is not None else None
        Q = obs.orientations.tolist() if obs.orientations is not None else None

        def ok(k: int) -> bool:
            return _finite(P[k]) and (valid is None or bool(valid[k]))

        parts: list[tuple[str, dict[str, Any]]] = list(self._static)
        for k, (r, d) in enumerate(zip(self.robots, decisions)):
            if d.phase is None:
                color = MODE_COLORS["idle"]
            else:
                color = MODE_COLORS[d.mode.value]
            where = f" S{d.subtask}" if d.subtask else ""
            label = f"{r.name} {d.mode.value}{where} {d.phase_label}"
            if d.reason and d.reason != "done":
                label += f" ({d.reason})"
            if ok(k):
                x = P[k]
                prims: dict[str, Any] = {"spheres": [self._sphere(x, EE_SIZE, color)],
                                         "texts": [self._text((x[0], x[1], x[2] + 0.06),
                                                              label)]}
                if r.base is not None:
                    prims["lines"] = [self._line(r.base, x, (0.4, 0.4, 0.45, 1.0), 0.02)]
                parts.append((f"robot/{r.name}", prims))
            if d.target is not None and _finite(d.target):
                prims = {"spheres": [self._sphere(d.target, TARGET_SIZE, color, 0.35)]}
                if ok(k):
                    prims["lines"] = [self._line(P[k], d.target, color, 0.004, 0.5)]
                parts.append((f"target/{r.name}", prims))
        for h, name in enumerate(self.humans):
            k = self.index[name]
            pr = obs.humans[h] if obs.humans is not None else Presence.TRACKED
            if pr is Presence.ABSENT or not ok(k):
                continue
            x = P[k]
            rgba = SKIN if pr is Presence.TRACKED else COLORS["gray"]
            parts.append((f"human/{name}", {
                "spheres": [self._sphere(x, HAND_SIZE, rgba, 0.9)],
                "texts": [self._text((x[0], x[1], x[2] + 0.06), name)]}))
        for o in self.objects:
            k = self.index[o.name]
            if not ok(k):
                continue
            q = Q[k] if Q is not None else o.orientation
            rgba = COLORS.get(str(o.color).lower(), COLORS["gray"])
            x = P[k]
            parts.append((f"object/{o.name}", {
                "cubes": [self._cube(x, o.size, rgba, q)],
                "texts": [self._text((x[0], x[1], x[2] + o.size[2] / 2 + 0.02), o.name,
                                     0.02)]}))
        entities = [fm.SceneEntity(timestamp=stamp, frame_id=FRAME, id=eid, **prims)
                    for eid, prims in parts]
        return fm.SceneUpdate(
            deletions=[fm.SceneEntityDeletion(timestamp=stamp,
                                              type=fm.SceneEntityDeletionType.All)],
            entities=entities)


__all__ = ["FRAME", "MODE_COLORS", "SceneBuilder"]
