"""The task drawn as a graph: one lane per robot, its phases in sequence, who waits on whom.

The functions here depend only on the shape of the dict of
``reactask.analysis.structure.TaskGraph.to_dict()`` (``reactask graph --json``)::

    {"task": str, "description": str,
     "lanes": [{"robot", "start": id | None, "phases": [id, ...], "subtasks": [label, ...],
                "zone": {"min", "max"} | None}, ...],
     "humans": [name, ...],
     "nodes": [{"id", "kind", "robot", "subtask", "phase", "label", "pattern", "object",
                "handle", "present"}, ...],
     "conditions": [{"number", "target", "text", "mode", "reads"}, ...],
     "edges": [{"source", "target", "text", "mode", "predicates", "condition"}, ...],
     "matrix": {"name", "n_features", "builtin", "features", "rows": [{"pattern", "phase",
                "phase_label"}, ...]}}

:func:`graph_text` needs no plotting library; :func:`task_graph_figure` and
:func:`draw_task_graph` need matplotlib (the ``viz`` extra), imported when they are called.
"""

from __future__ import annotations

import math
import re
import textwrap
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

__all__ = ["draw_task_graph", "graph_text", "short", "task_graph_figure"]

# -- layout, in inches (the axes span the whole figure and one data unit is one inch) -----------
MARGIN = 0.25
NAME_W = 0.85  # the robot's name tag at the left of its lane
GATE_W = 0.55  # room for the start gate's diamond before S1
BOX_W = 0.74
BOX_H = 0.30
PHASE_GAP = 0.05
SUB_GAP = 0.40
TITLE_H = 0.45
LABEL_H = 0.42  # the two lines of a subtask's label (label; pattern and object)
GAP_MIN = 1.25  # between two lanes' boxes: room for the arrows and their labels
GAP_PER_EDGE = 0.09
GAP_MAX = 2.6
LINE_H = 0.16  # a line of the notes under the lanes
SHORT_LEN = 30  # an arrow's label is at most this long; the notes hold the whole text
GLYPH = 0.60  # approximate glyph width, in units of the font size
EDGE_FONT = 6.5
BOX_FONT = 6.5
LABEL_FONT = 8.0
NOTE_FONT = 7.0
EDGE_COLORS = ("#1F77B4", "#D62728", "#9467BD", "#8C564B", "#E377C2", "#17BECF",
               "#8C8C1E", "#2CA02C", "#FF7F0E", "#7F7F7F")
PEOPLE_COLOR = "#6A3D9A"
GATE_COLOR = "#FFD92F"
PHASES = ("approach", "manipulate", "leave")
FORMATS = {".svg": "svg", ".png": "png", ".pdf": "pdf"}


def short(text: str, n: int = SHORT_LEN) -> str:
    """``text`` on one line, cut to at most ``n`` characters (ending in "…" when cut)."""
    one = " ".join(str(text).split())
    return one if len(one) <= n else one[: max(n - 1, 1)].rstrip() + "…"


_SYMBOL = re.compile(r"\b([A-Z])_(\w)(?:\^(\w))?")


def _tex_safe(text: str) -> str:
    """``text`` with the characters matplotlib's mathtext would read escaped."""
    return text.replace("$", r"\$")


def _math(text: str) -> str:
    """``S_k^i`` in a note as mathtext, $S_k^i$ (the rest escaped)."""
    text = _tex_safe(text)
    return _SYMBOL.sub(lambda m: f"${m[1]}_{m[2]}" + (f"^{m[3]}" if m[3] else "") + "$", text)


def _text_w(text: str, fontsize: float) -> float:
    """Approximate width of ``text`` in inches."""
    return len(text) * fontsize * GLYPH / 72.0


def _nodes(graph: Mapping[str, Any]) -> dict[str, Mapping[str, Any]]:
    return {str(n["id"]): n for n in graph.get("nodes", [])}


def _edge_label(edge: Mapping[str, Any]) -> str:
    preds = edge.get("predicates") or [edge.get("text", "")]
    return short(f"[{edge['condition']}] " + " ∧ ".join(map(str, preds)))


def _subtask_detail(node: Mapping[str, Any]) -> str:
    obj = str(node.get("object") or "")
    if node.get("handle"):
        obj += f".{node['handle']}"
    text = f"{node.get('pattern') or ''} · {obj}"
    if node.get("present") is False:
        text += " (added by a person)"
    return text


def _zone_text(zone: Mapping[str, Any]) -> str:
    def v(p: Sequence[float]) -> str:
        return "(" + ", ".join(f"{float(x):g}" for x in p) + ")"

    return f"min {v(zone['min'])} max {v(zone['max'])}"


# -- text -------------------------------------------------------------------------------------


def graph_text(graph: Mapping[str, Any]) -> str:
    """The graph as plain text for a terminal: each robot's lane (start gate, then its subtasks
    with their phases, a waiting phase marked ``[n]``), every condition with its edges
    (``<- source  predicates``), the zones and the human agent matrix."""
    nodes = _nodes(graph)
    waits: dict[str, list[int]] = {}
    for c in graph.get("conditions", []):
        waits.setdefault(str(c["target"]), []).append(int(c["number"]))

    def mark(nid: str) -> str:
        return "".join(f"[{n}]" for n in waits.get(nid, []))

    lines = [f"task {graph.get('task', '?')}: {len(graph.get('lanes', []))} robot(s), "
             f"human(s) {', '.join(graph.get('humans', [])) or 'none'}"]
    for lane in graph.get("lanes", []):
        lines.append("")
        zone = " (zone)" if lane.get("zone") else ""
        lines.append(f"{lane['robot']}{zone}")
        if lane.get("start"):
            lines.append(f"  start{mark(lane['start'])}")
        phases = list(lane.get("phases", []))
        for i, label in enumerate(lane.get("subtasks", []), start=1):
            ids = phases[3 * (i - 1): 3 * i]
            detail = _subtask_detail(nodes[ids[0]]) if ids else ""
            steps = " -> ".join(f"{nodes[p]['phase']}{mark(p)}" for p in ids)
            lines.append(f"  {label} ({detail}): {steps}")
    lines.append("")
    conds = list(graph.get("conditions", []))
    if not conds:
        lines.append("conditions: none (r̄ = 0: no phase waits on another agent)")
    else:
        lines.append("conditions (the phase waits until/while the expression holds):")
    edges = list(graph.get("edges", []))
    for c in conds:
        lines.append(f"  [{c['number']}] {c['target']} {c['mode']} {c['text']}")
        mine = [e for e in edges if int(e["condition"]) == int(c["number"])]
        width = max((len(str(e["source"])) for e in mine), default=0)
        for e in mine:
            lines.append(f"        <- {str(e['source']):<{width}}  "
                         f"{' and '.join(map(str, e['predicates']))}")
        if not mine:
            lines.append("        (reads only its own robot)" if c.get("reads")
                         else "        (reads no agent)")
    zones = [(lane["robot"], lane["zone"]) for lane in graph.get("lanes", []) if lane.get("zone")]
    if zones:
        lines.append("")
        lines.append("zones (no other arm is sent into them):")
        for robot, zone in zones:
            lines.append(f"  {robot}: {_zone_text(zone)}")
    m = graph.get("matrix") or {}
    if m:
        lines.append("")
        k = m.get("builtin")
        which = f"Ω_H^{k}, Table I" if k else "custom truth table"
        lines.append(f"human agent matrix {m.get('name')} ({which}):")
        n = int(m.get("n_features", 0))
        head = ", ".join(f"f{j}" for j in range(1, n + 1))
        lines.append(f"  [{head}] -> j*")
        for row in m.get("rows", []):
            lines.append(f"  [{row['pattern']}] -> {row['phase']} {row['phase_label']}")
        for j, meaning in enumerate(m.get("features", []), start=1):
            lines.append(f"  f{j} = 1: {meaning}")
    return "\n".join(lines) + "\n"


# -- drawing ----------------------------------------------------------------------------------


class _Layout:
    """Where everything goes, in inches from the figure's bottom-left corner."""

    def __init__(self, graph: Mapping[str, Any]) -> None:
        self.graph = graph
        self.nodes = _nodes(graph)
        self.lanes = list(graph.get("lanes", []))
        self.edges = list(graph.get("edges", []))
        self.conditions = list(graph.get("conditions", []))
        n_sub = max((len(ln.get("subtasks", [])) for ln in self.lanes), default=1)
        self.has_gate = any(ln.get("start") for ln in self.lanes)
        self.x_first = MARGIN + NAME_W + (GATE_W if self.has_gate else 0.15)
        self.triple_w = 3 * BOX_W + 2 * PHASE_GAP
        self.pitch = self.triple_w + SUB_GAP
        lane_index = {str(ln["robot"]): k for k, ln in enumerate(self.lanes)}
        people = [str(n["id"]) for n in graph.get("nodes", [])
                  if n.get("kind") in ("human", "any")
                  and any(str(e["source"]) == str(n["id"]) for e in self.edges)]
        self.people = people
        n_lanes = len(self.lanes) + (1 if people else 0)
        # the gap below each lane: taller where more arrows cross it
        crossing = [0] * max(n_lanes - 1, 0)
        for e in self.edges:
            a = self._lane_of(str(e["source"]), lane_index, len(self.lanes))
            b = self._lane_of(str(e["target"]), lane_index, len(self.lanes))
            for g in range(min(a, b), max(a, b)):
                if g < len(crossing):
                    crossing[g] += 1
        gaps = [min(GAP_MAX, GAP_MIN + GAP_PER_EDGE * c) for c in crossing]
        # labels above the boxes in the first lane, below them in the last, above elsewhere
        self.label_above = [k == 0 or k < len(self.lanes) - 1 for k in range(len(self.lanes))]
        self.width = max(self.x_first + n_sub * self.pitch - SUB_GAP + MARGIN, 7.5)
        # top-down: title, then each lane
        depth = MARGIN + TITLE_H
        self.lane_y: list[float] = []  # depth of each lane's box centres
        for k in range(n_lanes):
            above = k < len(self.lanes) and self.label_above[k]
            depth += (LABEL_H if above else 0.1) + BOX_H / 2
            self.lane_y.append(depth)
            below = k < len(self.lanes) and not self.label_above[k]
            depth += BOX_H / 2 + (LABEL_H if below else 0.1)
            if k < len(gaps):
                depth += gaps[k] - 0.2
        depth += 0.35
        self.notes_top = depth
        self.note_lines, self.matrix_lines = self._notes()
        depth += LINE_H * max(len(self.note_lines), self.matrix_lines) + MARGIN
        self.height = depth
        # node centres
        self.pos: dict[str, tuple[float, float]] = {}
        for k, ln in enumerate(self.lanes):
            y = self.y(self.lane_y[k])
            if ln.get("start"):
                self.pos[str(ln["start"])] = (self.x_first - GATE_W / 2, y)
            for n, pid in enumerate(ln.get("phases", [])):
                i, j = divmod(n, 3)
                x = self.x_first + i * self.pitch + j * (BOX_W + PHASE_GAP) + BOX_W / 2
                self.pos[str(pid)] = (x, y)
            self.pos[str(ln["robot"])] = (MARGIN + NAME_W / 2 - 0.05, y)
        if people:
            y = self.y(self.lane_y[-1])
            for n, pid in enumerate(people):
                self.pos[pid] = (self.x_first + n * (BOX_W + 0.3) + BOX_W / 2, y)

    @staticmethod
    def _lane_of(nid: str, lane_index: Mapping[str, int], n: int) -> int:
        head = nid.split(".")[0]
        return lane_index.get(head, n)

    def y(self, depth: float) -> float:
        """A depth from the top as a y coordinate."""
        return self.height - depth

    def lane_of(self, nid: str) -> int:
        lane_index = {str(ln["robot"]): k for k, ln in enumerate(self.lanes)}
        return self._lane_of(nid, lane_index, len(self.lanes))

    def _notes(self) -> tuple[list[str], int]:
        """The lines of the notes column (conditions, zones) and how many lines the matrix
        table takes."""
        lines: list[str] = []
        width = max(int((self.width * 0.62) / (NOTE_FONT * GLYPH / 72.0)), 40)
        if self.conditions:
            for c in self.conditions:
                head = f"[{c['number']}] {c['target']} {c['mode']} "
                body = textwrap.wrap(head + str(c["text"]), width,
                                     subsequent_indent=" " * (len(str(c["number"])) + 3))
                lines.extend(body)
        else:
            lines.append("no collaboration conditions: r̄ = 0 (no phase waits on another agent)")
        for ln in self.lanes:
            if ln.get("zone"):
                lines.append(f"zone of {ln['robot']}: {_zone_text(ln['zone'])}")
        m = self.graph.get("matrix") or {}
        n_matrix = 2 + len(m.get("rows", [])) + len(m.get("features", [])) + 1 if m else 0
        return lines, n_matrix


def _bezier(p0: tuple[float, float], c: tuple[float, float], p2: tuple[float, float],
            t: float) -> tuple[float, float]:
    u = 1 - t
    return (u * u * p0[0] + 2 * u * t * c[0] + t * t * p2[0],
            u * u * p0[1] + 2 * u * t * c[1] + t * t * p2[1])


def _overlap(a: tuple[float, float, float, float], b: tuple[float, float, float, float]
             ) -> float:
    """Overlap area of two boxes (x0, y0, x1, y1)."""
    w = min(a[2], b[2]) - max(a[0], b[0])
    h = min(a[3], b[3]) - max(a[1], b[1])
    return w * h if w > 0 and h > 0 else 0.0


def task_graph_figure(graph: Mapping[str, Any], *, title: str | None = None) -> Any:
    """Draw the task graph (see the module docstring for ``graph``) as a matplotlib Figure.

    One lane per robot (its name at the left), its start gate as a diamond before S1, a box
    per phase coloured as in the Gantt chart, the subtask's label over (first lane) or under
    (last lane) each triple; every edge a curved arrow from the phase read to the phase that
    waits, labelled ``[n] predicates`` (at most 30 characters; note [n] under the lanes holds
    the whole condition); humans and "any agent" in a lane of their own when an edge starts
    there; the human agent matrix as a table under the lanes.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import FancyArrowPatch, FancyBboxPatch, Polygon, Rectangle

    from .chart import PHASE_COLOR

    L = _Layout(graph)
    fig = Figure(figsize=(L.width, L.height))
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    ax.set_xlim(0, L.width)
    ax.set_ylim(0, L.height)
    ax.set_axis_off()
    nodes = L.nodes
    color_of = {int(c["number"]): EDGE_COLORS[(int(c["number"]) - 1) % len(EDGE_COLORS)]
                for c in L.conditions}
    waits: dict[str, list[int]] = {}  # node -> the conditions that hold it
    for c in L.conditions:
        waits.setdefault(str(c["target"]), []).append(int(c["number"]))
    with_edges = {int(e["condition"]) for e in L.edges}
    # a badge [n] only where no arrow carries the number (a condition that reads its own robot)
    badges = {nid: [n for n in ns if n not in with_edges] for nid, ns in waits.items()}

    ax.text(MARGIN, L.y(MARGIN + 0.12),
            _tex_safe(title or f"task graph: {graph.get('task', '')}"),
            fontsize=11, fontweight="bold", va="center")
    sub = short(str(graph.get("description") or ""), 160)
    if sub:
        ax.text(MARGIN, L.y(MARGIN + 0.34), _tex_safe(sub), fontsize=7, color="#555555",
                va="center")
    # phase legend, top right
    lx = L.width - MARGIN
    for name in reversed((("start gate",) if L.has_gate else ()) + PHASES):
        w = _text_w(name, 7) + 0.25
        lx -= w
        if name == "start gate":
            ax.add_patch(Polygon(_diamond(lx + 0.07, L.y(MARGIN + 0.12), 0.07), closed=True,
                                 fc=GATE_COLOR, ec="#444444", lw=0.6))
        else:
            ax.add_patch(Rectangle((lx, L.y(MARGIN + 0.12) - 0.05), 0.14, 0.1,
                                   fc=PHASE_COLOR[name], ec="none"))
        ax.text(lx + 0.18, L.y(MARGIN + 0.12), name, fontsize=7, va="center")

    boxes: list[tuple[float, float, float, float]] = []  # obstacles for the arrow labels
    for k, lane in enumerate(L.lanes):
        robot = str(lane["robot"])
        x, y = L.pos[robot]
        ax.add_patch(FancyBboxPatch((MARGIN, y - 0.17), NAME_W - 0.2, 0.34,
                                    boxstyle="round,pad=0.02", fc="#EEEEEE", ec="#888888",
                                    lw=0.6))
        ax.text(MARGIN + (NAME_W - 0.2) / 2, y + (0.03 if lane.get("zone") else 0), robot,
                ha="center", va="center", fontsize=10, fontweight="bold")
        if lane.get("zone"):
            ax.text(MARGIN + (NAME_W - 0.2) / 2, y - 0.11, "zone", ha="center", va="center",
                    fontsize=5.5, color="#555555")
        boxes.append((MARGIN, y - 0.2, MARGIN + NAME_W, y + 0.2))
        phases = [str(p) for p in lane.get("phases", [])]
        # the lane's line, behind the boxes
        x_end = L.pos[phases[-1]][0] + BOX_W / 2 if phases else L.x_first
        ax.plot([MARGIN + NAME_W - 0.2, x_end], [y, y], color="#CCCCCC", lw=0.8, zorder=0)
        if lane.get("start"):
            gid = str(lane["start"])
            gx, gy = L.pos[gid]
            ax.add_patch(Polygon(_diamond(gx, gy, 0.17), closed=True, fc=GATE_COLOR,
                                 ec="#444444", lw=0.8, zorder=3))
            ax.text(gx, gy, "start", ha="center", va="center", fontsize=5, zorder=4)
            boxes.append((gx - 0.2, gy - 0.2, gx + 0.2, gy + 0.2))
            _badge(ax, gid, gx + 0.12, gy + 0.16, badges, color_of)
        for i, label in enumerate(lane.get("subtasks", []), start=1):
            ids = phases[3 * (i - 1): 3 * i]
            if not ids:
                continue
            cx = (L.pos[ids[0]][0] + L.pos[ids[-1]][0]) / 2
            fit = int(L.triple_w / (LABEL_FONT * GLYPH / 72.0))
            detail = short(_subtask_detail(nodes[ids[0]]), int(L.triple_w / (6.5 * GLYPH / 72)))
            if L.label_above[k]:
                y1, y2 = y + BOX_H / 2 + 0.28, y + BOX_H / 2 + 0.12
            else:
                y1, y2 = y - BOX_H / 2 - 0.14, y - BOX_H / 2 - 0.30
            ax.text(cx, y1, _tex_safe(short(str(label), fit)), ha="center", va="center",
                    fontsize=LABEL_FONT, fontweight="bold")
            ax.text(cx, y2, _tex_safe(detail), ha="center", va="center", fontsize=6.5,
                    color="#555555")
            lo, hi = min(y1, y2) - 0.08, max(y1, y2) + 0.08
            boxes.append((cx - L.triple_w / 2, lo, cx + L.triple_w / 2, hi))
            for pid in ids:
                px, py = L.pos[pid]
                phase = str(nodes[pid].get("phase"))
                held = pid in waits
                fill = PHASE_COLOR.get(phase, "#808080")
                later = nodes[pid].get("present") is False  # its object comes at run time
                ax.add_patch(FancyBboxPatch(
                    (px - BOX_W / 2, py - BOX_H / 2), BOX_W, BOX_H,
                    boxstyle="round,pad=0,rounding_size=0.04",
                    fc=_lighten(fill, 0.6) if later else fill,
                    ec=color_of[waits[pid][0]] if held else (fill if later else "white"),
                    lw=1.6 if held else (1.0 if later else 0.6), zorder=3,
                    ls="--" if later and not held else "-"))
                ax.text(px, py, phase, ha="center", va="center", fontsize=BOX_FONT,
                        color="#222222" if later else "white", fontweight="bold", zorder=4)
                boxes.append((px - BOX_W / 2, py - BOX_H / 2, px + BOX_W / 2, py + BOX_H / 2))
                _badge(ax, pid, px + BOX_W / 2 - 0.02, py + BOX_H / 2 + 0.01, badges, color_of)
    if L.people:
        y = L.y(L.lane_y[-1])
        ax.text(MARGIN + (NAME_W - 0.2) / 2, y, "others", ha="center", va="center",
                fontsize=9, fontstyle="italic")
        for pid in L.people:
            px, py = L.pos[pid]
            ax.add_patch(FancyBboxPatch((px - BOX_W / 2, py - BOX_H / 2), BOX_W, BOX_H,
                                        boxstyle="round,pad=0,rounding_size=0.1",
                                        fc="white", ec=PEOPLE_COLOR, lw=1.2, zorder=3))
            ax.text(px, py, _tex_safe(short(str(nodes[pid].get("label") or pid), 12)), ha="center",
                    va="center", fontsize=BOX_FONT, color=PEOPLE_COLOR, zorder=4)
            boxes.append((px - BOX_W / 2, py - BOX_H / 2, px + BOX_W / 2, py + BOX_H / 2))
    _draw_edges(ax, L, color_of, boxes, FancyArrowPatch)
    _draw_notes(ax, L, color_of, PHASE_COLOR, Rectangle)
    return fig


def _lighten(color: str, amount: float) -> str:
    """``#RRGGBB`` mixed with white (``amount`` 1: white), opaque."""
    rgb = [int(color[k:k + 2], 16) for k in (1, 3, 5)]
    return "#" + "".join(f"{round(v + (255 - v) * amount):02X}" for v in rgb)


def _diamond(x: float, y: float, r: float) -> list[tuple[float, float]]:
    return [(x - r, y), (x, y + r), (x + r, y), (x, y - r)]


def _badge(ax: Any, nid: str, x: float, y: float, waits: Mapping[str, list[int]],
           color_of: Mapping[int, str]) -> None:
    """``[n]`` at the top right of a node held by condition n."""
    for n in waits.get(nid, []):
        t = f"[{n}]"
        ax.text(x, y, t, ha="right", va="bottom", fontsize=6, color=color_of[n],
                fontweight="bold", zorder=5)
        x -= _text_w(t, 6) + 0.02


def _ports(L: _Layout) -> dict[tuple[int, str], tuple[float, float]]:
    """Where each edge leaves its source and reaches its target: on the side of the node that
    faces the other end, spread along that side so that arrows at one node do not meet."""
    sides: dict[tuple[str, str], list[tuple[float, int, str]]] = {}
    for n, e in enumerate(L.edges):
        s, t = str(e["source"]), str(e["target"])
        (sx, sy), (tx, ty) = L.pos[s], L.pos[t]
        up = ty > sy + 1e-9
        side_s = "top" if up else "bottom"
        side_t = "bottom" if up else "top"
        if abs(ty - sy) < 1e-9:  # the same lane (people, or a whole robot): over the top
            side_s = side_t = "top"
        sides.setdefault((s, side_s), []).append((tx, n, "s"))
        sides.setdefault((t, side_t), []).append((sx, n, "t"))
    out: dict[tuple[int, str], tuple[float, float]] = {}
    for (nid, side), items in sides.items():
        x, y = L.pos[nid]
        node = L.nodes.get(nid, {})
        if node.get("kind") == "start":
            half_w, half_h = 0.06, 0.12
        elif node.get("kind") == "robot":
            half_w, half_h = (NAME_W - 0.3) / 2, 0.17
        else:
            half_w, half_h = BOX_W * 0.36, BOX_H / 2
        items.sort()
        m = len(items)
        for q, (_ox, n, role) in enumerate(items):
            dx = 0.0 if m == 1 else -half_w + 2 * half_w * q / (m - 1)
            dy = half_h if side == "top" else -half_h
            out[(n, role)] = (x + dx, y + dy)
    return out


def _draw_edges(ax: Any, L: _Layout, color_of: Mapping[int, str],
                boxes: list[tuple[float, float, float, float]], FancyArrowPatch: Any) -> None:
    ports = _ports(L)
    placed: list[tuple[float, float, float, float]] = []
    # long arrows first: their labels have the fewest good places
    order = sorted(range(len(L.edges)), key=lambda n: -math.dist(ports[(n, "s")],
                                                                  ports[(n, "t")]))
    for n in order:
        e = L.edges[n]
        p0, p2 = ports[(n, "s")], ports[(n, "t")]
        dx, dy = p2[0] - p0[0], p2[1] - p0[1]
        same_lane = abs(L.pos[str(e["source"])][1] - L.pos[str(e["target"])][1]) < 1e-9
        if same_lane:
            rad = -0.35 if dx > 0 else 0.35
        elif abs(dx) < 0.3:
            rad = 0.0
        else:
            rad = 0.18 if (dx > 0) == (dy > 0) else -0.18
        color = color_of[int(e["condition"])]
        people = L.nodes.get(str(e["source"]), {}).get("kind") in ("human", "any", "robot")
        ax.add_patch(FancyArrowPatch(
            p0, p2, connectionstyle=f"arc3,rad={rad}", arrowstyle="-|>,head_length=4,"
            "head_width=2.2", mutation_scale=1.0, color=color, lw=1.1,
            ls="--" if e.get("mode") == "while" or people else "-", zorder=2,
            shrinkA=1.0, shrinkB=1.0))
        # arc3's control point (matplotlib's ConnectionStyle.Arc3; one unit is one inch)
        c = ((p0[0] + p2[0]) / 2 + rad * dy, (p0[1] + p2[1]) / 2 - rad * dx)
        label = _edge_label(e)
        w, h = _text_w(label, EDGE_FONT) + 0.06, EDGE_FONT / 72 + 0.06
        best, best_cost = None, math.inf
        for t in (0.5, 0.4, 0.6, 0.3, 0.7, 0.22, 0.78, 0.15, 0.85):
            x, y = _bezier(p0, c, p2, t)
            x = min(max(x, w / 2 + 0.05), L.width - w / 2 - 0.05)
            rect = (x - w / 2, y - h / 2, x + w / 2, y + h / 2)
            cost = sum(_overlap(rect, b) for b in placed) * 4 + \
                sum(_overlap(rect, b) for b in boxes)
            if cost < best_cost - 1e-9:
                best, best_cost = (x, y, rect), cost
            if cost == 0:
                break
        assert best is not None
        x, y, rect = best
        placed.append(rect)
        ax.text(x, y, label, ha="center", va="center", fontsize=EDGE_FONT, color=color,
                zorder=6, bbox={"boxstyle": "round,pad=0.12", "fc": "white", "ec": color,
                                "lw": 0.4, "alpha": 0.9})


def _draw_notes(ax: Any, L: _Layout, color_of: Mapping[int, str],
                phase_color: Mapping[str, str], Rectangle: Any) -> None:
    """The human agent matrix (left) and the conditions and zones (right), under the lanes."""
    top = L.y(L.notes_top)
    ax.plot([MARGIN, L.width - MARGIN], [top + 0.18, top + 0.18], color="#DDDDDD", lw=0.6)
    m = L.graph.get("matrix") or {}
    x0 = MARGIN
    notes_x = MARGIN
    if m:
        n = int(m.get("n_features", 0))
        k = m.get("builtin")
        name = _tex_safe(str(m.get("name")))
        title = (rf"human agent matrix $\Omega_H^{k}$ ({name}, Table I)" if k
                 else f"human agent matrix {name} (custom)")
        ax.text(x0, top, title, fontsize=NOTE_FONT, fontweight="bold", va="center")
        cw = 0.32
        y = top - LINE_H
        for j in range(n):
            ax.text(x0 + cw * (j + 0.5), y, f"f{j + 1}", ha="center", va="center",
                    fontsize=NOTE_FONT, fontweight="bold")
        ax.text(x0 + cw * n + 0.55, y, "j*", ha="center", va="center", fontsize=NOTE_FONT,
                fontweight="bold")
        ax.plot([x0, x0 + cw * n + 1.1], [y - LINE_H / 2, y - LINE_H / 2], color="#888888",
                lw=0.5)
        for row in m.get("rows", []):
            y -= LINE_H
            for j, cell in enumerate(str(row["pattern"]).split(",")):
                ax.text(x0 + cw * (j + 0.5), y, cell.strip(), ha="center", va="center",
                        fontsize=NOTE_FONT, family="monospace")
            label = str(row.get("phase_label"))
            ax.add_patch(Rectangle((x0 + cw * n + 0.05, y - LINE_H / 2 + 0.015), 1.0,
                                   LINE_H - 0.03, fc=phase_color.get(label, "#DDDDDD"),
                                   ec="none"))
            ax.text(x0 + cw * n + 0.55, y, f"{row['phase']} {label}", ha="center",
                    va="center", fontsize=6.5, color="white" if label in phase_color
                    else "black", fontweight="bold")
        y -= LINE_H
        width = cw * n + 1.1
        for j, meaning in enumerate(m.get("features", []), start=1):
            y -= LINE_H
            text = f"f{j} = 1: {meaning}"
            ax.text(x0, y, _math(text), fontsize=6.5, va="center", color="#333333")
            width = max(width, _text_w(text, 6.5))
        notes_x = x0 + width + 0.4
    ax.text(notes_x, top, "conditions (the phase waits until / while the expression holds)",
            fontsize=NOTE_FONT, fontweight="bold", va="center")
    y = top
    for line in L.note_lines:
        y -= LINE_H
        color = "#333333"
        if line.startswith("["):
            num = int(line[1:line.index("]")])
            color = color_of.get(num, color)
        ax.text(notes_x, y, _tex_safe(line), fontsize=NOTE_FONT, va="center", color=color)


def draw_task_graph(graph: Mapping[str, Any], path: str | Path, *,
                    title: str | None = None) -> Path:
    """Draw the task graph (:func:`task_graph_figure`) and write it to ``path``, the format
    from its suffix: ``.svg`` (text kept as text), ``.png`` (150 dpi) or ``.pdf``. Creates the
    parent folder. Returns the path written.

    Raises:
        ValueError: for another suffix.
    """
    out = Path(path)
    fmt = FORMATS.get(out.suffix.lower())
    if fmt is None:
        raise ValueError(f"cannot tell the format of {str(out)!r}: use .svg, .png or .pdf")
    import matplotlib

    fig = task_graph_figure(graph, title=title)
    out.parent.mkdir(parents=True, exist_ok=True)
    with matplotlib.rc_context({"svg.fonttype": "none", "svg.hashsalt": "reactask"}):
        fig.savefig(out, format=fmt, dpi=150)
    return out
