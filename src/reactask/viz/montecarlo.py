"""The Monte-Carlo comparison as grouped bars: success rate (95 % interval) and mean idle time.

Depends only on the Monte-Carlo dicts (one per task), each shaped like::

    {"task": str, "episodes": int, "seed": int,
     "method": {"success_rate": float, "success_ci95": [lo, hi], "mean_idle_s": float, ...},
     "stop_on_human": {...}, "no_collaboration": {...}, ...}

Every dict-valued entry that has a ``success_rate`` is a method; ``method`` (the paper's) comes
first, the others in their order.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["methods_of", "montecarlo_plot"]

PALETTE = ("#4C72B0", "#DD8452", "#55A868", "#C44E52", "#8172B3", "#937860", "#DA8BC3")
FIG_WIDTH = 10.0


def methods_of(mc: Mapping[str, Any]) -> list[str]:
    """The method names of one Monte-Carlo dict, the paper's method first."""
    names = [k for k, v in mc.items() if isinstance(v, Mapping) and "success_rate" in v]
    return sorted(names, key=lambda k: (k != "method", names.index(k)))


def _num(v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return math.nan
    return float(v)


def montecarlo_plot(results_by_task: Mapping[str, Mapping[str, Any]], *,
                    title: str | None = None) -> Figure:
    """Grouped bars per task and method: success rate with its 95 % interval as error bars
    (top), and mean idle time per episode (bottom).

    Args:
        results_by_task: task name -> Monte-Carlo dict (see the module docstring).
        title: figure title; defaults to one naming the episode count and seed.
    """
    tasks = list(results_by_task)
    methods: list[str] = []
    for task in tasks:
        for m in methods_of(results_by_task[task]):
            if m not in methods:
                methods.append(m)
    fig = Figure(figsize=(FIG_WIDTH, 6.5), layout="constrained")
    FigureCanvasAgg(fig)
    ax_s, ax_i = fig.subplots(2, 1, sharex=True)
    n = max(len(methods), 1)
    width = 0.8 / n
    for mi, m in enumerate(methods):
        xs, rates, lo_err, hi_err, idle = [], [], [], [], []
        for ti, task in enumerate(tasks):
            d = results_by_task[task].get(m)
            if not isinstance(d, Mapping):
                continue
            x = ti - 0.4 + width * (mi + 0.5)
            rate = _num(d.get("success_rate"))
            ci = d.get("success_ci95") or [rate, rate]
            lo, hi = _num(ci[0]), _num(ci[1])
            xs.append(x)
            rates.append(rate)
            lo_err.append(max(rate - lo, 0.0) if not math.isnan(lo) else 0.0)
            hi_err.append(max(hi - rate, 0.0) if not math.isnan(hi) else 0.0)
            idle.append(_num(d.get("mean_idle_s")))
        color = PALETTE[mi % len(PALETTE)]
        label = m.replace("_", " ")
        ax_s.bar(xs, rates, width * 0.92, color=color, label=label,
                 yerr=[lo_err, hi_err], capsize=3, error_kw={"lw": 0.9})
        ax_i.bar(xs, idle, width * 0.92, color=color, label=label)
        for x, r in zip(xs, rates):
            if not math.isnan(r):
                ax_s.annotate(f"{r:.0%}", (x, 0.02), ha="center", va="bottom", fontsize=7,
                              color="white", fontweight="bold")
    ax_s.set_ylim(0.0, 1.08)
    ax_s.set_ylabel("success rate (95 % CI)")
    ax_i.set_ylabel("mean idle per episode [s]")
    ax_i.set_xticks(range(len(tasks)), labels=tasks)
    for ax in (ax_s, ax_i):
        ax.grid(axis="y", color="#E4E4E4", lw=0.5)
        ax.set_axisbelow(True)
        for side in ("top", "right"):
            ax.spines[side].set_visible(False)
    if title is None:
        eps = sorted({str(v.get("episodes")) for v in results_by_task.values()
                      if v.get("episodes") is not None})
        seeds = sorted({str(v.get("seed")) for v in results_by_task.values()
                        if v.get("seed") is not None})
        title = ("Monte-Carlo comparison"
                 + (f" — {'/'.join(eps)} episodes per task" if eps else "")
                 + (f", seed {'/'.join(seeds)}" if seeds else ""))
    ax_s.set_title(title)
    if methods:
        fig.legend(*ax_s.get_legend_handles_labels(), loc="outside lower center",
                   ncols=min(len(methods), 5), fontsize=8, frameon=False)
    return fig
