"""One self-contained HTML page of a reactask evaluation: ``index.html`` plus its PNG figures.

The page is plain HTML with inline CSS and relative ``<img src>``: it opens in any browser from
the folder it was written to, without the CLI, JavaScript or a network. Like the rest of
``reactask.viz`` it depends only on data (the dicts the eval layer produces); the caller
computes them (``reactask report`` does):

* cases: per interaction case ``{"name", "task", "description", "paper", "world", "agents",
  "result": RunResult.to_json(), "features": FeatureRecorder.to_json()}``
  (``reactask.eval.features.case_data``); a name instead of a dict is run with
  ``case_runner(name, world)``;
* tables: ``{"rows": [{"case", "table", "features", "omega_h", "phases", "paper",
  "matches_paper"}, ...]}`` (Tables II-IV);
* ablations: ``{"ablations": {name: {"with": {...}, "without": {...}}}}``, each side its
  metrics and optionally ``"result"`` (a run result, drawn as a Gantt chart);
* montecarlo: task -> Monte-Carlo dict (or one such dict, with its ``"task"``).

A section whose data is None says "not available" (with the reason from ``missing``).
"""

from __future__ import annotations

import datetime as _dt
import html
import math
import re
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from .chart import gantt, save
from .features import feature_plot
from .montecarlo import methods_of, montecarlo_plot

__all__ = ["render_report", "write_report"]

PHASE_NAMES = {1: "approach", 2: "manipulate", 3: "leave"}
TABLE_TITLES = {"II": "Table II — single-arm stacking", "III": "Table III — dual-arm assembly",
                "IV": "Table IV — dual-arm packing"}

CSS = """
body { font-family: -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; margin: 0 auto;
       max-width: 1100px; padding: 1em 2em 4em; color: #222; line-height: 1.45; }
h1 { border-bottom: 2px solid #4C72B0; padding-bottom: .2em; }
h2 { border-bottom: 1px solid #ccc; margin-top: 2.2em; }
h3 { margin-top: 1.6em; }
table { border-collapse: collapse; margin: .6em 0 1.2em; font-size: 90%; }
th, td { border: 1px solid #ccc; padding: .25em .6em; text-align: left; vertical-align: top; }
th { background: #f0f3f8; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
.ok { color: #1a7f37; font-weight: bold; }
.bad { color: #c62828; font-weight: bold; }
.na { color: #888; font-style: italic; }
.note { background: #fff8e1; border-left: 4px solid #f0b400; padding: .5em 1em; }
.howto { background: #f4f6fa; border-left: 4px solid #4C72B0; padding: .6em 1.2em; }
img { max-width: 100%; border: 1px solid #e4e4e4; margin: .3em 0; }
.side { display: flex; gap: 1.5em; flex-wrap: wrap; }
.side > div { flex: 1 1 45%; min-width: 320px; }
code { background: #f2f2f2; padding: 0 .2em; }
nav ul { columns: 2; }
.meta { color: #666; font-size: 90%; }
"""


# ---------------------------------------------------------------------------
# small helpers
# ---------------------------------------------------------------------------


def _e(x: Any) -> str:
    return html.escape(str(x), quote=True)


def _slug(text: str) -> str:
    s = re.sub(r"[^A-Za-z0-9]+", "-", str(text)).strip("-")
    return s or "x"


def _fmt(v: Any) -> str:
    """A value as short text (not escaped)."""
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if not math.isfinite(v):
            return "—"
        if v.is_integer() and abs(v) < 1e6:
            return str(int(v))
        return f"{v:.3g}" if abs(v) < 1e-2 or abs(v) >= 1e4 else f"{v:.3f}".rstrip("0")
    if isinstance(v, (list, tuple)):
        if v and all(isinstance(x, Mapping) for x in v):
            return "; ".join(_fmt(x) for x in v)
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    if isinstance(v, Mapping):
        return ", ".join(f"{k} {_fmt(x)}" for k, x in v.items())
    return str(v)


def _kv(d: Mapping[str, Any]) -> str:
    """``key: value · key: value`` (not escaped)."""
    return " · ".join(f"{k}: {_fmt(v)}" for k, v in d.items())


def _cell(v: Any) -> str:
    cls = ' class="num"' if isinstance(v, (int, float)) and not isinstance(v, bool) else ""
    return f"<td{cls}>{_e(_fmt(v))}</td>"


def _mark(ok: Any, same_cut: Any = None) -> str:
    if ok is not True and same_cut is True:
        return ('<td class="ok" title="other features, but the same cut-point with Ω_H^3">'
                '≈ cut</td>')
    if ok is True:
        return '<td class="ok" title="matches the paper">✓</td>'
    if ok is False:
        return '<td class="bad" title="differs from the paper">✗</td>'
    return '<td class="na">—</td>'


def _na(what: str, why: str | None) -> str:
    return (f'<p class="note">{_e(what)}: not available'
            + (f" ({_e(why)})" if why else "") + ".</p>")


def _table(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """Rows are lists of ready ``<td>`` strings."""
    head = "".join(f"<th>{_e(h)}</th>" for h in headers)
    body = "\n".join("<tr>" + "".join(r) + "</tr>" for r in rows)
    return f"<table>\n<thead><tr>{head}</tr></thead>\n<tbody>\n{body}\n</tbody>\n</table>"


class _Figures:
    def __init__(self, out_dir: Path) -> None:
        self.out_dir = out_dir
        self.written: list[Path] = []

    def add(self, fig: Any, name: str) -> str:
        path = save(fig, self.out_dir / f"{_slug(name)}.png")
        self.written.append(path)
        fig.clear()
        return path.name

    def img(self, fig: Any, name: str, alt: str) -> str:
        src = self.add(fig, name)
        return f'<img src="{_e(src)}" alt="{_e(alt)}">'


# ---------------------------------------------------------------------------
# sections
# ---------------------------------------------------------------------------


HOW_TO_READ = """
<div class="howto">
<p><b>How to read this page.</b> Each robot's task is a sequence of subtasks, each in three
phases (Sec. III): <i>approach</i> (j=1), <i>manipulate</i> (j=2) and <i>leave</i> (j=3).
The <b>Gantt-like charts</b> are the task progress monitor of each robot (as Fig. 3-5, 7-9 of
the paper): a bar labelled <code>i-j</code> is phase j of subtask i; grey bars marked
<code>w</code> are waits; hatched bars with a red edge are periods in human-aware mode (HM);
▼ marks a switch to HM and ▲ a switch back to automatic mode (AM), labelled with the
cut-point phase <code>j*</code> that the human agent coefficient matrix Ω<sub>H</sub> chose.</p>
<p>The <b>feature plots</b> show, for the subtask each robot is on, the three distances whose
Heaviside steps end its phases: λ1 = d(x<sub>k</sub>, o<sub>k</sub><sup>i</sup>) (robot to the
engage point; approach ends when it is within the engage tolerance), λ2 =
d(o<sub>k</sub><sup>i</sup>, o<sub>k</sub><sup>i*</sup>) (object to its target; manipulate ends
within the target tolerance) and λ3 = d(x<sub>k</sub>, y<sub>k</sub><sup>i</sup>) (robot to its
leave/home point), plus the nearest human's distance to the object (dotted). The dashed lines
are the 0-1 boundaries (the tolerances); distances are on a log scale; red shading is HM;
dotted verticals mark where a new subtask starts. (The paper's Fig. 7-9 call the object-target
distance λ1, the robot-object distance λ2 and the human-object distance λ3.)</p>
<p>The <b>tables</b> compare the environmental features f = [f1, f2, f3, f4] observed at each
cut-point, and the phase j* that Ω<sub>H</sub><sup>1</sup>, Ω<sub>H</sub><sup>2</sup>,
Ω<sub>H</sub><sup>3</sup> give for them, with Tables II-IV of the paper (✓ match, ✗ differ).
The <b>ablations</b> run a case with and without one part of the method (Sec. V.F); the
<b>Monte-Carlo</b> comparison runs many randomised episodes per task for the method and its
baselines.</p>
</div>
"""


def _structure_section(graphs: Mapping[str, Mapping[str, Any]], figs: _Figures) -> str:
    """Each task drawn (reactask graph): which phase of which robot waits on which."""
    from .taskgraph import draw_task_graph

    parts = ['<h2 id="structure">Task structure</h2>',
             "<p>Each robot's subtasks as approach / manipulate / leave; an arrow goes from the "
             "phase of another robot that a collaboration condition r̄ reads to the phase it "
             "holds (<code>reactask graph TASK</code>).</p>"]
    for name, g in graphs.items():
        path = draw_task_graph(g, figs.out_dir / f"graph-{_slug(name)}.svg")
        figs.written.append(path)
        parts.append(f"<h3>{_e(name)}</h3>")
        parts.append(f'<img src="{_e(path.name)}" alt="{_e(f"structure of {name}")}">')
        parts.append(_verify_html(g.get("verify")))
    return "\n".join(parts)


def _verify_html(v: Mapping[str, Any] | None) -> str:
    """``reactask verify``'s findings under a task's graph."""
    if v is None:
        return ""
    n = v.get("interventions", 1)
    head = (f"<p><code>reactask verify</code> ({_e(v.get('states'))} abstract states, up to "
            f"{_e(n)} intervention{'s' if n != 1 else ''} of a person): ")
    findings = list(v.get("findings") or [])
    if v.get("truncated"):
        head += "the search stopped at its state limit; "
    if not findings:
        return head + "no deadlock, zone overlap or phase that never runs.</p>"
    items = []
    for f in findings:
        waits = "".join(f"<li>waits on: {_e(c)}</li>" for c in f.get("conditions") or [])
        trace = "".join(f"<li>{_e(e)}</li>" for e in f.get("trace") or [])
        items.append(f"<li><b>{_e(f.get('kind'))}</b>: {_e(f.get('message'))}<ul>{waits}</ul>"
                     f"<details><summary>the shortest trace ({len(f.get('trace') or [])} "
                     f"events)</summary><ol>{trace}</ol></details></li>")
    return (head + f"{len(findings)} finding{'s' if len(findings) != 1 else ''}.</p><ul>"
            + "".join(items) + "</ul>")


def _tables_section(tables: Mapping[str, Any] | None, why: str | None) -> str:
    parts = ['<h2 id="tables">Tables II-IV: features and cut-points</h2>']
    if tables is None:
        parts.append(_na("Tables II-IV", why))
        return "\n".join(parts)
    rows = list(tables.get("rows") or [])
    if not rows:
        parts.append('<p class="na">No rows.</p>')
    n_match = sum(1 for r in rows if r.get("matches_paper") is True)
    n_cut = sum(1 for r in rows if r.get("matches_paper") is not True
                and r.get("same_cut") is True)
    parts.append(f"<p>{n_match} of {len(rows)} rows match the paper (the features and the "
                 f"three cut-points)"
                 + (f"; {n_cut} more take the paper's cut-point with Ω_H^3 from other "
                    f"features (≈ cut)" if n_cut else "") + ".</p>")
    order = [t for t in TABLE_TITLES if any(r.get("table") == t for r in rows)]
    order += sorted({str(r.get("table")) for r in rows} - set(order))
    headers = ["case", "f observed", "f paper", "diag Ω_H^1", "diag Ω_H^2", "diag Ω_H^3",
               "j* observed (Ω_H^1, Ω_H^2, Ω_H^3)", "j* paper", "match",
               "the robot's other cut-points (f/j* at t)"]
    for t in order:
        parts.append(f"<h3>{_e(TABLE_TITLES.get(t, f'Table {t}'))}</h3>")
        body = []
        for r in rows:
            if str(r.get("table")) != t:
                continue
            paper = r.get("paper") or {}
            om = r.get("omega_h") or {}
            body.append([
                f"<td>{_e(r.get('case'))}</td>",
                _cell(r.get("features")),
                _cell(paper.get("features")),
                *(_cell(om.get(str(k), om.get(k)) if isinstance(om, Mapping) else None)
                  for k in (1, 2, 3)),
                _cell(r.get("phases")),
                _cell(paper.get("phases")),
                _mark(r.get("matches_paper"), r.get("same_cut")),
                _cell("; ".join(f"{o.get('features')}/{o.get('cut_phase')} at {o.get('time')} s"
                                for o in r.get("other_switches") or []) or None),
            ])
        parts.append(_table(headers, body))
    return "\n".join(parts)


def _switch_rows(result: Mapping[str, Any]) -> list[list[str]]:
    rows = []
    for s in sorted(result.get("mode_switches") or [], key=lambda s: s.get("time") or 0.0):
        cut = s.get("cut_phase")
        cut_txt = (f"S{s.get('cut_subtask')}-{cut} ({PHASE_NAMES.get(cut, cut)})"
                   if cut is not None else None)
        rows.append([_cell(s.get("time")), f"<td>{_e(s.get('agent'))}</td>",
                     f"<td>{_e(s.get('to'))}</td>", f"<td>{_e(s.get('reason'))}</td>",
                     _cell(s.get("features")), _cell(s.get("omega_h")), _cell(cut_txt),
                     _cell(s.get("next_subtask"))])
    return rows


def _case_section(case: Mapping[str, Any], figs: _Figures) -> str:
    name = str(case.get("name"))
    result: Mapping[str, Any] = case.get("result") or {}
    agents = case.get("agents")
    parts = [(f'<h3 id="case-{_e(_slug(name))}">{_e(name)}'
              f' <span class="meta">({_e(case.get("task"))})</span></h3>')]
    if case.get("description"):
        parts.append(f"<p>{_e(case['description'])}</p>")
    meta = []
    if case.get("paper"):
        meta.append(f"paper: {_e(case['paper'])}")
    ok = result.get("success")
    meta.append("outcome: " + ('<span class="ok">success</span>' if ok
                               else '<span class="bad">failure</span>'))
    if "completed" in result:
        meta.append("completed: " + ("yes" if result.get("completed") else "no"))
    meta.append(f"simulated time {_e(_fmt(result.get('sim_time')))} s")
    if case.get("world"):
        meta.append(f"world: {_e(case['world'])}")
    parts.append('<p class="meta">' + " · ".join(meta) + "</p>")
    if result.get("failure"):
        parts.append(f'<p class="bad">{_e(result["failure"])}</p>')
    parts.append(figs.img(gantt(result, title=f"{name}: task progress monitor",
                                agents=agents), f"case-{name}-gantt",
                          f"Gantt chart of {name}"))
    if case.get("features"):
        parts.append(figs.img(feature_plot(result, case["features"],
                                           title=f"{name}: features λ1, λ2, λ3",
                                           agents=agents),
                              f"case-{name}-features", f"features of {name}"))
    else:
        parts.append(_na("Feature plot", "no features were recorded"))
    parts.append(_hazard_table(result))
    rows = _switch_rows(result)
    if rows:
        parts.append(_table(["time [s]", "robot", "to", "reason", "f", "diag Ω_H",
                             "cut-point", "next subtask"], rows))
    else:
        parts.append('<p class="na">No mode switches.</p>')
    m = result.get("metrics") or {}
    if m:
        parts.append('<p class="meta">metrics — ' + _e(_kv(m)) + "</p>")
    return "\n".join(parts)


def _hazard_table(result: Mapping[str, Any]) -> str:
    """Every hazard of a run (reactask.eval.hazards), unsafe ones first; SSM episodes summed."""
    hz = list(result.get("hazards") or [])
    events = [h for h in hz if h.get("kind") != "ssm"]
    ssm = [h for h in hz if h.get("kind") == "ssm"]
    if not events and not ssm:
        return '<p class="meta">No contact, release, tug or order violation.</p>'
    events.sort(key=lambda h: (not h.get("unsafe"), float(h.get("time") or 0.0)))
    rows = [[_cell(h.get("time")), _cell(h.get("end")), f"<td>{_e(h.get('kind'))}</td>",
             _mark(not h.get("unsafe")), f"<td>{_e(h.get('robot') or '—')}</td>",
             f"<td>{_e(h.get('robot_part') or '—')} / {_e(h.get('human_part') or '—')}</td>",
             f"<td>{_e(h.get('reason'))}</td>"] for h in events]
    out = [_table(["time [s]", "end", "hazard", "safe", "robot", "robot / person part",
                   "reason"], rows)] if rows else []
    if ssm:
        total = sum(float(h.get("end") or h.get("time") or 0) - float(h.get("time") or 0)
                    for h in ssm)
        out.append(f'<p class="meta">{len(ssm)} episode(s), {total:.2f} s in all, of a robot '
                   f"moving faster than ISO/TS 15066 speed and separation monitoring allows "
                   f"at its distance to the person.</p>")
    return "\n".join(out)


def _hazard_counts(result: Mapping[str, Any]) -> str:
    m = result.get("metrics") or {}
    keys = ("unsafe_contacts", "midair_releases", "tugs", "order_violations")
    got = [f"{m[k]} {k.replace('_', ' ')}" for k in keys if m.get(k)]
    return ", ".join(got) or "none"


def _cases_section(cases: Sequence[Mapping[str, Any]] | None, figs: _Figures,
                   why: str | None) -> str:
    parts = ['<h2 id="cases">Interaction cases</h2>']
    if not cases:
        parts.append(_na("Interaction cases", why or "none were run"))
        return "\n".join(parts)
    summary = []
    for c in cases:
        r = c.get("result") or {}
        sw = r.get("mode_switches") or []
        cuts = [f"{s.get('agent')}: {s.get('cut_subtask')}-{s.get('cut_phase')}"
                for s in sw if s.get("cut_phase") is not None]
        summary.append([(f'<td><a href="#case-{_e(_slug(str(c.get("name"))))}">'
                         f'{_e(c.get("name"))}</a></td>'),
                        f"<td>{_e(c.get('task'))}</td>", _mark(r.get("success")),
                        _cell(_hazard_counts(r)), _mark(r.get("completed")),
                        _cell(r.get("sim_time")), _cell(len(sw)),
                        _cell(", ".join(cuts) or None)])
    parts.append(_table(["case", "task", "success", "hazards", "completed", "time [s]",
                         "mode switches", "cut-points (robot: i-j*)"], summary))
    for c in cases:
        parts.append(_case_section(c, figs))
    return "\n".join(parts)


def _side(name: str, label: str, side: Mapping[str, Any] | None, figs: _Figures) -> str:
    parts = [f"<h4>{_e(label)}</h4>"]
    if not isinstance(side, Mapping):
        parts.append('<p class="na">not run</p>')
        return "<div>" + "\n".join(parts) + "</div>"
    keys = sorted((k for k in side if k != "result"), key=lambda k: k != "success")
    rows = [[f"<td>{_e(k)}</td>", _cell(side[k])] for k in keys]
    parts.append(_table(["metric", "value"], rows))
    res = side.get("result")
    if isinstance(res, Mapping):
        parts.append(figs.img(gantt(res, title=f"{name}: {label}"),
                              f"ablation-{name}-{label}", f"{name} {label}"))
    return "<div>" + "\n".join(parts) + "</div>"


def _variants(ab: Mapping[str, Any]) -> list[str]:
    """The variant names of one ablation ("with" first, then "without", then the others)."""
    names = [k for k, v in ab.items() if isinstance(v, Mapping)]
    first = [k for k in ("with", "without") if k in names]
    return first + [k for k in names if k not in first]


def _ablations_section(ablations: Mapping[str, Any] | None, figs: _Figures,
                       why: str | None) -> str:
    parts = ['<h2 id="ablations">Ablations (Sec. V.F)</h2>']
    if ablations is None:
        parts.append(_na("Ablations", why))
        return "\n".join(parts)
    items = ablations.get("ablations", ablations)
    items = {k: v for k, v in items.items() if isinstance(v, Mapping)} \
        if isinstance(items, Mapping) else {}
    if not items:
        parts.append('<p class="na">No ablations.</p>')
        return "\n".join(parts)
    parts.append("<p>Each ablation runs a case with the method (<i>with</i>) and without one "
                 "of its parts; ✓ marks a run that finished the task.</p>")
    summary = []
    for name, ab in items.items():
        marks = " · ".join(
            f"{_e(v)} " + ('<span class="ok">✓</span>' if ab[v].get("success") is True
                           else '<span class="bad">✗</span>' if ab[v].get("success") is False
                           else "—") for v in _variants(ab))
        summary.append([f'<td><a href="#ablation-{_e(_slug(name))}">{_e(name)}</a></td>',
                        f"<td>{_e(ab.get('question') or '')}</td>", f"<td>{marks}</td>"])
    parts.append(_table(["ablation", "question", "success"], summary))
    for name, ab in items.items():
        parts.append(f'<h3 id="ablation-{_e(_slug(name))}">{_e(name)}</h3>')
        extra = {k: v for k, v in ab.items() if not isinstance(v, Mapping)}
        if extra:
            parts.append('<p class="meta">' + _e(_kv(extra)) + "</p>")
        parts.append('<div class="side">' + "".join(_side(name, v, ab[v], figs)
                                                    for v in _variants(ab)) + "</div>")
    return "\n".join(parts)


# The hazard columns first (issue 11): a success rate means little beside them.
MC_COLUMNS = ("success_rate", "success_ci95", "unsafe_contacts", "midair_releases", "tugs",
              "order_violations", "min_separation_p05", "ssm_violation_s", "completed_rate",
              "mean_idle_s", "mean_cycle_s")


def _mc_by_task(mc: Mapping[str, Any]) -> dict[str, Mapping[str, Any]]:
    if methods_of(mc):  # one task's dict
        return {str(mc.get("task") or "task"): mc}
    return {str(k): v for k, v in mc.items() if isinstance(v, Mapping)}


def _montecarlo_section(mc: Mapping[str, Any] | None, figs: _Figures, why: str | None) -> str:
    parts = ['<h2 id="montecarlo">Monte-Carlo comparison</h2>']
    if mc is None:
        parts.append(_na("Monte-Carlo comparison", why))
        return "\n".join(parts)
    by_task = _mc_by_task(mc)
    if not by_task:
        parts.append('<p class="na">No Monte-Carlo results.</p>')
        return "\n".join(parts)
    eps = sorted({_fmt(v.get("episodes")) for v in by_task.values()})
    seeds = sorted({_fmt(v.get("seed")) for v in by_task.values()})
    parts.append(f"<p>{_e(', '.join(eps))} episodes per task and method, seed "
                 f"{_e(', '.join(seeds))}. Bars: success rate with its 95 % confidence "
                 f"interval; below, the mean time robots spent waiting per episode.</p>")
    parts.append(figs.img(montecarlo_plot(by_task), "montecarlo",
                          "Monte-Carlo comparison"))
    extra_cols: list[str] = []
    for v in by_task.values():
        for m in methods_of(v):
            for k, x in v[m].items():
                if (k not in MC_COLUMNS and k not in extra_cols
                        and (x is None or isinstance(x, (int, float, str)))):
                    extra_cols.append(k)
    cols = list(MC_COLUMNS) + extra_cols
    rows = []
    for task, v in by_task.items():
        for m in methods_of(v):
            d = v[m]
            rows.append([f"<td>{_e(task)}</td>", f"<td>{_e(m)}</td>",
                         *(_cell(d.get(c)) for c in cols)])
    parts.append(_table(["task", "method", *cols], rows))
    parts.append(_kinds_section(by_task))
    return "\n".join(parts)


def _kinds_section(by_task: Mapping[str, Mapping[str, Any]]) -> str:
    """Which interventions defeat which method, and the episodes where the method failed, with
    what the run says went wrong."""
    parts = ["<h3>Success by intervention kind</h3>",
             "<p>Each cell: the share of that kind's episodes that were a strict success for "
             "the method — completed with no unsafe contact, release in mid-air, tug or order "
             "violation (number of episodes in brackets).</p>"]
    for task, v in by_task.items():
        counts = v.get("interventions") or {}
        kinds = sorted(counts) or sorted({k for m in methods_of(v)
                                          for k in (v[m].get("by_kind") or {})})
        if not kinds:
            continue
        rows = []
        for m in methods_of(v):
            bk = v[m].get("by_kind") or {}
            cells = []
            for k in kinds:
                x = bk.get(k)
                cls = "" if x is None or x >= 1.0 else ' class="bad"'
                cells.append(f"<td{cls}>{'—' if x is None else f'{100 * x:.0f} %'}</td>")
            rows.append([f"<td>{_e(m)}</td>", *cells])
        parts.append(f"<h4>{_e(task)}</h4>")
        parts.append(_table(["method", *(f"{k} ({counts.get(k, '?')})" for k in kinds)], rows))
        fails = v.get("failures") or []
        if fails:
            frows = [[f"<td>{_e(f.get('episode'))}</td>", f"<td>{_e(f.get('kind'))}</td>",
                      f"<td>{_e(f.get('failure'))}</td>"] for f in fails[:50]]
            parts.append(f"<p>Episodes that defeat the method — not completed, or a hazard "
                         f"({len(fails)}; the first 50; each entry's drawn scenario and "
                         f"hazards are in the montecarlo --json output):</p>")
            parts.append(_table(["episode", "intervention", "what the run says"], frows))
        else:
            parts.append("<p>The method completed every episode of this task with no "
                         "hazard.</p>")
    return "\n".join(parts)


# ---------------------------------------------------------------------------
# the page
# ---------------------------------------------------------------------------


def render_report(
    out_dir: str | Path,
    *,
    cases: Sequence[Mapping[str, Any] | str] | None = None,
    tables: Mapping[str, Any] | None = None,
    ablations: Mapping[str, Any] | None = None,
    montecarlo: Mapping[str, Any] | None = None,
    world: str = "kinematic",
    case_runner: Callable[[str, str], Mapping[str, Any]] | None = None,
    missing: Mapping[str, str] | None = None,
    title: str = "reactask — human-aware reactive task planning: report",
    graphs: Mapping[str, Mapping[str, Any]] | None = None,
) -> tuple[Path, list[Path]]:
    """Like :func:`write_report`, and also the list of the figures written. ``graphs``: task
    name -> its structure (``reactask.analysis.structure.task_graph(spec).to_dict()``), drawn
    as one SVG per task."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figs = _Figures(out)
    why = dict(missing or {})
    resolved: list[Mapping[str, Any]] = []
    for c in cases or ():
        if isinstance(c, str):
            if case_runner is None:
                raise TypeError(f"case {c!r} is a name: pass its data (reactask.eval.features"
                                f".case_data) or a case_runner(name, world)")
            resolved.append(case_runner(c, world))
        else:
            resolved.append(c)
    stamp = _dt.datetime.now().strftime("%Y-%m-%d %H:%M")
    toc = (['<li><a href="#structure">Task structure</a></li>'] if graphs else []) + [
           '<li><a href="#tables">Tables II-IV</a></li>',
           '<li><a href="#cases">Interaction cases</a>'
           + (" (" + ", ".join(f'<a href="#case-{_e(_slug(str(c.get("name"))))}">'
                               f'{_e(c.get("name"))}</a>' for c in resolved) + ")"
              if resolved else "") + "</li>",
           '<li><a href="#ablations">Ablations</a></li>',
           '<li><a href="#montecarlo">Monte-Carlo comparison</a></li>']
    body = [
        f"<h1>{_e(title)}</h1>",
        (f'<p class="meta">World: {_e(world)} · written {_e(stamp)} · '
         f"{len(resolved)} interaction case{'s' if len(resolved) != 1 else ''}</p>"),
        HOW_TO_READ,
        "<nav><h2>Contents</h2><ul>" + "".join(toc) + "</ul></nav>",
        _structure_section(graphs, figs) if graphs else "",
        _tables_section(tables, why.get("tables")),
        _cases_section(resolved, figs, why.get("cases")),
        _ablations_section(ablations, figs, why.get("ablations")),
        _montecarlo_section(montecarlo, figs, why.get("montecarlo")),
    ]
    page = ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            f"<title>{_e(title)}</title>\n<style>{CSS}</style>\n</head>\n<body>\n"
            + "\n".join(body) + "\n</body>\n</html>\n")
    index = out / "index.html"
    index.write_text(page, encoding="utf-8")
    return index, figs.written


def write_report(
    out_dir: str | Path,
    *,
    cases: Sequence[Mapping[str, Any] | str] | None = None,
    tables: Mapping[str, Any] | None = None,
    ablations: Mapping[str, Any] | None = None,
    montecarlo: Mapping[str, Any] | None = None,
    world: str = "kinematic",
    case_runner: Callable[[str, str], Mapping[str, Any]] | None = None,
    missing: Mapping[str, str] | None = None,
) -> Path:
    """Write ``index.html`` and its PNGs into ``out_dir``; return the page's path.

    Args:
        cases: case dicts (see the module docstring), or names run by ``case_runner``.
        tables, ablations, montecarlo: the eval layer's dicts; None shows "not available".
        world: the world the results come from (shown on the page, passed to case_runner).
        case_runner: ``(name, world) -> case dict``, e.g. ``reactask.eval.features.case_data``
            (``reactask.viz`` does not import the eval layer itself).
        missing: section ("tables", "cases", "ablations", "montecarlo") -> why it is absent.
    """
    return render_report(out_dir, cases=cases, tables=tables, ablations=ablations,
                         montecarlo=montecarlo, world=world, case_runner=case_runner,
                         missing=missing)[0]
