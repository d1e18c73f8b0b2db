"""Tables II-IV of the paper regenerated from simulation (``reactask tables``).

Each row of the paper's tables is a switch back to automatic mode in one interaction case. The
case's scenario file says which switch (``rows:``, :class:`~reactask.specs.scenario.PaperRowRef`);
the run gives the features f observed there, and the three built-in matrices Ω_H^1..Ω_H^3 give
the diagonal and the cut-point phase from those features. Nothing is copied from the paper but
the comparison column: a row whose observed features differ from the printed ones says so.
"""

from __future__ import annotations

from typing import Any, Callable, Sequence

from ..core.reaction import builtin_matrix
from ..core.types import Mode, ModeSwitch
from ..specs import find_scenario, find_task
from ..specs.paper_tables import ROWS
from ..specs.registry import scenario_names
from ..specs.scenario import PaperRowRef
from .runner import RunResult, run_episode

TABLE_TITLES = {"II": "Table II: single-arm stacking", "III": "Table III: dual-arm assembly",
                "IV": "Table IV: dual-arm packing"}


def make_world(world: str, spec, scenario) -> Any:
    """A world by name: ``kinematic`` (the default) or ``mujoco`` (the sim extra)."""
    if world == "kinematic":
        return None  # run_episode's own kinematic world
    if world == "mujoco":
        from ..worlds.mujoco.world import MujocoWorld

        return MujocoWorld(spec, scenario)
    raise ValueError(f"unknown world {world!r}; worlds are kinematic and mujoco")


def cut_switches(result: RunResult) -> list[ModeSwitch]:
    """The switches back to AM that took a cut-point (they carry features)."""
    return [s for s in result.mode_switches if s.to is Mode.AM and s.features is not None]


def pick(switches: Sequence[ModeSwitch], ref: PaperRowRef) -> ModeSwitch | None:
    """The switch a row refers to, or None when the run had no such switch."""
    mine = [s for s in switches if s.agent == ref.agent
            and (ref.subtask is None or s.cut_subtask == ref.subtask)]
    k = ref.nth - 1 if ref.nth > 0 else len(mine) + ref.nth
    return mine[k] if 0 <= k < len(mine) else None


def row_from_features(features: Sequence[int] | None) -> tuple[dict[str, list[int]] | None,
                                                               list[int] | None]:
    """diag(Ω_H^k) and j^* for k = 1, 2, 3 (Eq. 13-16, Table I) from observed features."""
    if features is None:
        return None, None
    f = tuple(int(v) for v in features)
    omega = {str(k): list(builtin_matrix(k).diag(f)) for k in (1, 2, 3)}
    phases = [builtin_matrix(k).phase(f) for k in (1, 2, 3)]
    return omega, phases


def paper_tables(world: str = "kinematic", *, cases: Sequence[str] | None = None,
                 max_time: float = 120.0,
                 progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Run every case that gives a row of Tables II-IV and build the rows.

    Returns ``{"world": ..., "rows": [{"case", "table", "scenario", "agent", "subtask", "time",
    "features", "omega_h", "phases", "paper": {"features", "phases", "printed_phases"},
    "matches_paper", "same_cut", "nth", "other_switches"}]}`` in the paper's row order. A row is
    the first cut-point of its robot (on its subtask) unless its scenario says which other
    (``rows: {nth}``, where the paper names a later event); ``other_switches`` lists the rest. ``phases`` is [j1, j2, j3], the cut-point of
    each matrix for the observed features; ``paper.phases`` are those Eq. (14) and the corrected
    Eq. (15)-(16) give for the printed features, ``paper.printed_phases`` the printed ones
    (docs/paper-notes.md N8).
    """
    refs: dict[str, tuple[str, PaperRowRef]] = {}
    for name in scenario_names():
        if cases is not None and name not in cases:
            continue
        for ref in find_scenario(name).rows:
            refs[ref.row] = (name, ref)
    runs: dict[str, list[ModeSwitch]] = {}
    out = []
    for paper in ROWS:
        if paper.case not in refs:
            continue
        name, ref = refs[paper.case]
        if name not in runs:
            if progress is not None:
                progress(name)
            sc = find_scenario(name)
            spec = find_task(sc.task)
            r = run_episode(spec, sc, world=make_world(world, spec, sc), max_time=max_time)
            runs[name] = cut_switches(r)
        sw = pick(runs[name], ref)
        # Every other cut-point of the same robot (on the same subtask): a row is one switch,
        # and the reader sees the ones it is not (issue 11: no switch skipped unseen).
        others = [{"time": round(o.time, 3), "features": list(o.features),
                   "cut_phase": o.cut_phase}
                  for o in runs[name] if o is not sw and o.agent == ref.agent
                  and (ref.subtask is None or o.cut_subtask == ref.subtask)]
        features = list(sw.features) if sw is not None else None
        omega, phases = row_from_features(features)
        want = [paper.expected[k][1] for k in (1, 2, 3)]
        out.append({
            "case": paper.case, "table": paper.table, "scenario": name, "agent": ref.agent,
            "subtask": sw.cut_subtask if sw is not None else ref.subtask,
            "time": round(sw.time, 3) if sw is not None else None,
            "features": features, "omega_h": omega, "phases": phases,
            "paper": {"features": list(paper.features), "phases": want,
                      "printed_phases": [paper.printed[k][1] for k in (1, 2, 3)]},
            "matches_paper": features == list(paper.features) and phases == want,
            # the robot does what the paper's robot did (Ω_H^3's cut), if not for the same f
            "same_cut": phases is not None and phases[2] == want[2],
            "nth": ref.nth, "other_switches": others,
        })
    return {"world": world, "rows": out}


def _vec(v: Sequence[int] | None) -> str:
    return "—" if v is None else "[" + " ".join(str(x) for x in v) + "]"


def format_tables(data: dict[str, Any]) -> str:
    """The rows as the paper lays them out: case, f, diag(Ω_H^k)/j for k = 1..3, and the
    paper's features and phases beside them."""
    lines = []
    for table, title in TABLE_TITLES.items():
        rows = [r for r in data["rows"] if r["table"] == table]
        if not rows:
            continue
        lines.append(f"{title} ({data['world']} world)")
        head = (f"  {'case':<12} {'f1 f2 f3 f4':<11} {'Ω_H^1/j':<11} {'Ω_H^2/j':<11} "
                f"{'Ω_H^3/j':<11} {'paper f':<11} {'paper j':<9} match")
        lines.append(head)
        lines.append("  " + "-" * (len(head) - 2))
        for r in rows:
            f = " ".join(str(x) for x in r["features"]) if r["features"] else "—"
            cols = []
            for k in ("1", "2", "3"):
                if r["omega_h"] is None:
                    cols.append("—")
                else:
                    cols.append(f"{_vec(r['omega_h'][k])}/{r['phases'][int(k) - 1]}")
            pf = " ".join(str(x) for x in r["paper"]["features"])
            pj = ",".join(str(x) for x in r["paper"]["phases"])
            mark = "yes" if r["matches_paper"] else "cut" if r["same_cut"] else "NO"
            other = "; ".join(f"{_vec(o['features'])}/{o['cut_phase']} at {o['time']:g} s"
                              for o in r.get("other_switches") or [])
            lines.append(f"  {r['case']:<12} {f:<11} {cols[0]:<11} {cols[1]:<11} {cols[2]:<11} "
                         f"{pf:<11} {pj:<9} {mark}"
                         + (f"   (also: {other})" if other else ""))
        lines.append("")
    n = len(data["rows"])
    same = sum(r["matches_paper"] for r in data["rows"])
    cut = sum(r["same_cut"] for r in data["rows"])
    lines.append(f"{same} of {n} rows match the paper (features and the three cut-points); "
                 f"{cut} of {n} take the paper's cut-point with Ω_H^3 ('cut': other features, "
                 f"same reaction).")
    return "\n".join(lines)
