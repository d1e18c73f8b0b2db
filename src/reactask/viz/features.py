"""The features λ1, λ2, λ3 of each robot's current subtask over time, with their 0-1 boundaries.

Depends only on two dicts: a run result (``reactask run --json``, for the HM periods) and the
features recorded by ``reactask.eval.features`` (``FeatureRecorder.to_json()``)::

    {"tolerances": {"engage", "target", "home", "contact"},
     "robots": {name: {"t": [...], "subtask": [...], "l1": [...], "l2": [...], "l3": [...],
                       "h": [...]}}}

One row of axes per robot. Each feature is drawn in its own colour with its tolerance (the
boundary where its Heaviside step turns 0) as a dashed line of the same colour; distances are
on a log scale so that the boundaries, a centimetre or so, stay visible next to the approach
distances of decimetres. HM periods are shaded; a change of subtask is a dotted line.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from .summary import _agent_order, _timeline

__all__ = ["FEATURE_STYLE", "feature_plot"]

# key -> (label, tolerance name, colour, line style)
FEATURE_STYLE: dict[str, tuple[str, str, str, str]] = {
    "l1": ("λ1 = d(x_k, o_k^i)  (approach)", "engage", "#4C72B0", "-"),
    "l2": ("λ2 = d(o_k^i, o_k^i*)  (manipulate)", "target", "#DD8452", "-"),
    "l3": ("λ3 = d(x_k, y_k^i)  (leave)", "home", "#55A868", "-"),
    "h": ("d(x_n, o_k^i)  (human to object)", "contact", "#8C8C8C", ":"),
}
HM_SHADE = "#D62728"
FLOOR = 1e-4  # m: a distance of 0 is drawn here on the log scale
FIG_WIDTH = 10.0


def _series(values: Sequence[Any]) -> list[float]:
    out = []
    for v in values:
        if v is None or not isinstance(v, (int, float)) or not math.isfinite(v):
            out.append(math.nan)
        else:
            out.append(max(float(v), FLOOR))
    return out


def _hm_spans(result: Mapping[str, Any], agent: str) -> list[tuple[float, float]]:
    spans: list[tuple[float, float]] = []
    for seg in _timeline(result):
        if seg.get("agent") != agent or seg.get("mode") != "HM":
            continue
        a, b = float(seg.get("start") or 0.0), float(seg.get("end") or 0.0)
        if spans and abs(spans[-1][1] - a) < 1e-9:
            spans[-1] = (spans[-1][0], b)
        else:
            spans.append((a, b))
    return spans


def _subtask_changes(t: Sequence[float], sub: Sequence[Any]) -> list[tuple[float, Any]]:
    out = []
    prev: Any = object()
    for ti, si in zip(t, sub):
        if si != prev:
            out.append((ti, si))
            prev = si
    return out


def feature_plot(result: Mapping[str, Any], features: Mapping[str, Any], *,
                 title: str | None = None, agents: Sequence[str] | None = None,
                 show_human: bool = True) -> Figure:
    """Plot λ1..λ3 of each robot's current subtask over time (see the module docstring).

    Args:
        result: run-result dict (for the HM periods and the time axis).
        features: the recorder's dict (``"robots"`` and ``"tolerances"``).
        title: figure title; defaults to ``"<task> — <scenario>: features"``.
        agents: robots to draw, top to bottom; defaults to the recorder's order.
        show_human: also draw the nearest human's distance to the object (dotted grey).

    Returns:
        A :class:`matplotlib.figure.Figure` (not shown; save it with ``viz.save``).
    """
    robots: Mapping[str, Any] = features.get("robots") or {}
    lanes = list(agents) if agents is not None else (list(robots) or _agent_order(result))
    tol: Mapping[str, float] = features.get("tolerances") or {}
    n = max(len(lanes), 1)
    fig = Figure(figsize=(FIG_WIDTH, 0.9 + 2.3 * n), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0]
    t_end = max(float(result.get("sim_time") or 0.0), 1.0)
    keys = [k for k in FEATURE_STYLE if show_human or k != "h"]
    y_max = 1.0
    for ax, agent in zip(axes, lanes):
        s = robots.get(agent) or {}
        t = [float(v) for v in s.get("t") or []]
        if t:
            t_end = max(t_end, t[-1])
        for a, b in _hm_spans(result, agent):
            ax.axvspan(a, b, color=HM_SHADE, alpha=0.12, lw=0, zorder=0)
        for key in keys:
            _, tol_name, color, ls = FEATURE_STYLE[key]
            ys = _series(s.get(key) or [])
            if ys and len(ys) == len(t):
                finite = [y for y in ys if not math.isnan(y)]
                if finite:
                    y_max = max(y_max, max(finite))
                ax.plot(t, ys, color=color, ls=ls, lw=1.3 if key != "h" else 1.0, zorder=3)
            if tol_name in tol and (key != "h" or show_human):
                ax.axhline(max(float(tol[tol_name]), FLOOR), color=color, ls="--", lw=0.8,
                           alpha=0.8, zorder=2)
        for ti, si in _subtask_changes(t, s.get("subtask") or []):
            if si is None:
                continue
            ax.axvline(ti, color="black", ls=":", lw=0.7, zorder=1)
            ax.annotate(f"S{si}", (ti, 1.0), xycoords=("data", "axes fraction"),
                        xytext=(2, -2), textcoords="offset points", ha="left", va="top",
                        fontsize=7)
        ax.set_yscale("log")
        ax.set_ylabel(f"{agent}\ndistance [m]")
        ax.grid(axis="both", color="#E4E4E4", lw=0.5)
        ax.set_axisbelow(True)
        for side in ("top", "right"):
            ax.spines[side].set_visible(False)
    for ax in axes:
        ax.set_ylim(FLOOR * 0.8, y_max * 1.6)
        ax.set_xlim(0.0, t_end * 1.02)
    axes[-1].set_xlabel("time [s]")
    if title is None:
        title = f"{result.get('task') or 'run'} — {result.get('scenario') or 'automatic mode'}" \
                ": features of the current subtask"
    axes[0].set_title(title)
    handles: list[Any] = [Line2D([], [], color=FEATURE_STYLE[k][2], ls=FEATURE_STYLE[k][3],
                                 label=FEATURE_STYLE[k][0]) for k in keys]
    handles.append(Line2D([], [], color="#555555", ls="--", lw=0.8,
                          label="0-1 boundary (tolerance)"))
    handles.append(Patch(facecolor=HM_SHADE, alpha=0.12, label="HM"))
    handles.append(Line2D([], [], color="black", ls=":", lw=0.7, label="subtask starts"))
    fig.legend(handles=handles, loc="outside lower center", ncols=4, fontsize=8,
               frameon=False)
    return fig
