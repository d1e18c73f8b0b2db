"""Gantt-like charts and text summaries of a reactask run result.

The functions here depend only on the shape of the run-result dict produced by
``reactask run --json``::

    {"task": str, "scenario": str | None, "success": bool, "sim_time": float,
     "timeline": [{"agent", "subtask", "phase", "mode", "start", "end"}, ...],
     "mode_switches": [{"agent", "time", "to", "reason", "features",
                        "omega_h", "cut_phase", "next_subtask"}, ...]}

Each timeline segment is drawn as a bar on its robot's lane, labelled
``"i-j"`` (phase ``j`` of subtask ``i``), similar to Fig. 3-5 of the paper.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from .summary import _agent_order, _fmt_num, _is_drawn, _switches, _timeline

__all__ = ["gantt", "save"]

PHASE_INDEX: dict[str, int] = {"approach": 1, "manipulate": 2, "leave": 3}
PHASE_COLOR: dict[str, str] = {
    "approach": "#4C72B0",
    "manipulate": "#DD8452",
    "leave": "#55A868",
    "wait": "#B0B0B0",
}
HM_EDGE = "#D62728"
HM_HATCH = "////"
TO_HM_COLOR = "#D62728"
TO_AM_COLOR = "#2CA02C"

# Small backdrop so labels stay readable on top of the HM hatching.
_HM_LABEL_BOX = {"boxstyle": "round,pad=0.15", "fc": "#00000055", "ec": "none"}

BAR_HEIGHT = 0.6
LABEL_FONTSIZE = 8.0
NOTE_FONTSIZE = 7.0
FIG_WIDTH = 10.0
# Rough fraction of the figure width taken by the axes (used to decide
# whether a bar label fits before the layout engine has run).
_AXES_WIDTH_FRACTION = 0.86
# Approximate glyph width as a fraction of the font size (DejaVu Sans digits).
_GLYPH_WIDTH = 0.64


# ---------------------------------------------------------------------------
# small helpers
# ---------------------------------------------------------------------------


def _bar_label(seg: Mapping[str, Any]) -> str:
    """``"i-j"`` for a subtask phase, ``"w"`` for waiting."""
    phase = seg.get("phase")
    if phase == "wait":
        return "w"
    j = PHASE_INDEX.get(str(phase))
    i = seg.get("subtask")
    if j is None:
        return ""
    return f"{'?' if i is None else i}-{j}"


def _t_max(result: Mapping[str, Any]) -> float:
    ends = [float(s.get("end") or 0.0) for s in _timeline(result)]
    times = [float(s.get("time") or 0.0) for s in _switches(result)]
    sim_time = float(result.get("sim_time") or 0.0)
    return max([sim_time, 1.0, *ends, *times])


# ---------------------------------------------------------------------------
# chart
# ---------------------------------------------------------------------------


def _label_fits(label: str, width: float, pts_per_unit: float) -> bool:
    text_pts = len(label) * LABEL_FONTSIZE * _GLYPH_WIDTH + 3.0
    return width * pts_per_unit >= text_pts


def _draw_segment(
    ax: Axes, seg: Mapping[str, Any], y: float, pts_per_unit: float
) -> None:
    phase = str(seg.get("phase"))
    start = float(seg.get("start") or 0.0)
    width = float(seg.get("end") or start) - start
    hm = seg.get("mode") == "HM"
    ax.barh(
        y,
        width,
        left=start,
        height=BAR_HEIGHT,
        color=PHASE_COLOR.get(phase, "#808080"),
        edgecolor=HM_EDGE if hm else "white",
        linewidth=1.2 if hm else 0.6,
        hatch=HM_HATCH if hm else None,
    )
    label = _bar_label(seg)
    if label and _label_fits(label, width, pts_per_unit):
        ax.text(
            start + width / 2,
            y,
            label,
            ha="center",
            va="center",
            fontsize=LABEL_FONTSIZE,
            color="black" if phase == "wait" else "white",
            fontweight="bold",
            clip_on=True,
            bbox=_HM_LABEL_BOX if hm else None,
        )


def _draw_switch(ax: Axes, sw: Mapping[str, Any], y: float) -> None:
    t = float(sw.get("time") or 0.0)
    to_hm = sw.get("to") == "HM"
    color = TO_HM_COLOR if to_hm else TO_AM_COLOR
    top, bottom = y - BAR_HEIGHT / 2, y + BAR_HEIGHT / 2  # y axis is inverted
    ax.plot([t, t], [top - 0.08, bottom + 0.08], color=color, lw=1.0, zorder=4)
    if to_hm:
        ax.plot(t, top - 0.1, marker="v", color=color, ms=6, zorder=5, clip_on=False)
        return
    ax.plot(t, bottom + 0.1, marker="^", color=color, ms=6, zorder=5, clip_on=False)
    cut = sw.get("cut_phase")
    if cut is not None:
        ax.annotate(
            f"j*={_fmt_num(cut)}",
            (t, bottom + 0.1),
            xytext=(4, 0),
            textcoords="offset points",
            ha="left",
            va="center",
            fontsize=NOTE_FONTSIZE,
            color=color,
            zorder=5,
        )


# Hazards (run --json "hazards", reactask.eval.hazards): marker, colour, legend label.
HAZARD_STYLE: dict[str, tuple[str, str, str]] = {
    "contact": ("X", "#000000", "unsafe contact"),
    "midair_release": ("v", "#8C564B", "release in mid-air"),
    "tug": ("D", "#9467BD", "tug"),
    "order_violation": ("P", "#E377C2", "order violation"),
}
SSM_COLOR = "#FF9896"


def _draw_hazard(ax: Axes, hz: Mapping[str, Any], y: float) -> None:
    """An unsafe event on its robot's lane: a marker at its time and a line to its end; an SSM
    episode as a band along the lane's bottom edge."""
    t0 = float(hz.get("time") or 0.0)
    t1 = float(hz.get("end") if hz.get("end") is not None else t0)
    bottom = y + BAR_HEIGHT / 2
    if hz.get("kind") == "ssm":
        ax.fill_between([t0, max(t1, t0 + 0.05)], bottom, bottom + 0.07, color=SSM_COLOR,
                        lw=0, zorder=2)
        return
    marker, color, _ = HAZARD_STYLE.get(str(hz.get("kind")), ("o", "#000000", ""))
    if t1 > t0:
        ax.plot([t0, t1], [y, y], color=color, lw=2.0, zorder=6, solid_capstyle="butt")
    ax.plot(t0, y, marker=marker, color=color, ms=8, mec="white", mew=0.8, zorder=7)


def _hazards(result: Mapping[str, Any]) -> list[Mapping[str, Any]]:
    return [h for h in (result.get("hazards") or []) if h.get("unsafe") and h.get("robot")]


def _legend_handles(hazards: Sequence[Mapping[str, Any]] = ()) -> list[Any]:
    handles: list[Any] = [
        Patch(facecolor=PHASE_COLOR[p], edgecolor="white", label=f"{p} (j={j})")
        for p, j in PHASE_INDEX.items()
    ]
    handles.append(Patch(facecolor=PHASE_COLOR["wait"], label="wait (w)"))
    handles.append(
        Patch(facecolor="white", edgecolor=HM_EDGE, hatch=HM_HATCH, label="HM")
    )
    handles.append(
        Line2D([], [], ls="", marker="v", color=TO_HM_COLOR, label="switch to HM")
    )
    handles.append(
        Line2D([], [], ls="", marker="^", color=TO_AM_COLOR, label="switch to AM")
    )
    kinds = {str(h.get("kind")) for h in hazards}
    for kind, (marker, color, label) in HAZARD_STYLE.items():
        if kind in kinds:
            handles.append(Line2D([], [], ls="", marker=marker, color=color, label=label))
    if "ssm" in kinds:
        handles.append(Patch(facecolor=SSM_COLOR, label="faster than SSM allows"))
    return handles


def _default_title(result: Mapping[str, Any]) -> str:
    task = result.get("task") or "run"
    return f"{task} — {result.get('scenario') or 'automatic mode'}"


def gantt(
    result: Mapping[str, Any],
    *,
    title: str | None = None,
    agents: Sequence[str] | None = None,
) -> Figure:
    """Draw a Gantt-like chart of a run result, one lane per robot agent.

    Args:
        result: run-result dict (``reactask run --json``), see module docstring.
        title: figure title; defaults to ``"<task> — <scenario>"`` (or
            ``"automatic mode"`` when the scenario is null).
        agents: lanes to draw, top to bottom; defaults to the agents in order
            of first appearance. Segments of other agents are not drawn.

    Returns:
        A :class:`matplotlib.figure.Figure` (not shown; the caller saves it).
        Bars are coloured by phase and labelled ``"i-j"`` (``"w"`` for wait)
        when wide enough; idle segments are not drawn; HM segments are
        hatched with a red edge; mode switches are marked with ▼ (to HM) and
        ▲ (to AM, annotated ``j*=<cut_phase>``); every unsafe hazard of the run
        (``"hazards"``) is marked on its robot's lane (:data:`HAZARD_STYLE`), and
        time moving faster than SSM allows is a band under the lane.
    """
    lanes = list(agents) if agents is not None else _agent_order(result)
    lane_y = {name: float(k) for k, name in enumerate(lanes)}
    n = max(len(lanes), 1)
    fig = Figure(figsize=(FIG_WIDTH, 1.8 + 0.8 * n), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    t_max = _t_max(result)
    pts_per_unit = FIG_WIDTH * _AXES_WIDTH_FRACTION * 72.0 / t_max
    for seg in _timeline(result):
        if _is_drawn(seg) and str(seg.get("agent")) in lane_y:
            _draw_segment(ax, seg, lane_y[str(seg.get("agent"))], pts_per_unit)
    for sw in _switches(result):
        if str(sw.get("agent")) in lane_y:
            _draw_switch(ax, sw, lane_y[str(sw.get("agent"))])
    hazards = [h for h in _hazards(result) if str(h.get("robot")) in lane_y]
    for hz in hazards:
        _draw_hazard(ax, hz, lane_y[str(hz.get("robot"))])
    _style_axes(ax, lanes, t_max)
    ax.set_title(_default_title(result) if title is None else title)
    fig.legend(
        handles=_legend_handles(hazards),
        loc="outside lower center",
        ncols=7,
        fontsize=8,
        frameon=False,
    )
    return fig


def _style_axes(ax: Axes, lanes: Sequence[str], t_max: float) -> None:
    ax.set_yticks(range(len(lanes)), labels=list(lanes))
    ax.set_ylim(max(len(lanes), 1) - 0.5, -0.5)  # first agent on top
    ax.set_xlim(0.0, t_max * 1.02)
    ax.set_xlabel("time [s]")
    ax.grid(axis="x", color="#DDDDDD", lw=0.6)
    ax.set_axisbelow(True)
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)


def save(fig: Figure, path: str | Path) -> Path:
    """Save ``fig`` as PNG (dpi 120) to ``path``, creating parent dirs.

    Returns:
        The path written, as a :class:`pathlib.Path`.
    """
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, format="png", dpi=120)
    return out
