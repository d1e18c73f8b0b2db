"""The paper's own results, regenerated: the cut-point of a coefficient matrix (Table I), Tables
II-IV from the cases' runs, and the ablations of Sec. V.F."""

from __future__ import annotations

from typing import Any, Optional

import typer

from ..core.reaction import builtin_matrix
from .app import app
from .common import (
    UserError,
    World,
    finish,
    json_option,
    need_sim,
    out,
    status,
    world_option,
)


def _features(text: str) -> list[int]:
    parts = [p.strip() for p in text.replace(" ", ",").split(",") if p.strip()]
    if not 2 <= len(parts) <= 4 or any(p not in ("0", "1") for p in parts):
        raise UserError(f"--features takes 2 to 4 comma-separated 0/1 values (f1,f2[,f3[,f4]]),"
                        f" got {text!r}")
    return [int(p) for p in parts]


@app.command(rich_help_panel="The paper")
def reaction(
    matrix: int = typer.Option(3, "--matrix", "-m", help="Ω_H^1, Ω_H^2 or Ω_H^3 (Eq. 14-16)."),
    features: Optional[str] = typer.Option(None, "--features", "-f",
                                           help="f1,f2[,f3[,f4]] as 0/1 (Sec. IV.B)."),
    case: Optional[str] = typer.Option(None, "--case", "-c",
                                       help="A row of Tables II-IV, e.g. 'S-(c)' or 'A-(c)-A2'."),
    printed: bool = typer.Option(False, "--printed",
                                 help="Use Eq. (15)/(16) exactly as printed (see paper-notes)."),
    json_: bool = json_option(),
) -> None:
    """The cut-point phase j* that a human agent coefficient matrix gives for features f."""
    if matrix not in (1, 2, 3):
        raise UserError(f"--matrix must be 1, 2 or 3, got {matrix}")
    if (features is None) == (case is None):
        raise UserError("give either --features f1,f2[,f3[,f4]] or --case NAME")
    m = builtin_matrix(matrix, literal=printed)
    row = None
    if case is not None:
        from ..specs.paper_tables import find_row

        try:
            row = find_row(case)
        except KeyError as e:
            raise UserError(str(e.args[0])) from None
        f = list(row.features)
    else:
        f = _features(features or "")
        if len(f) < m.n_features:
            raise UserError(f"Ω_H^{matrix} reads {m.n_features} features (f1..f{m.n_features}),"
                            f" got {len(f)}")
    diag = list(m.diag(f))
    j = m.phase(f)
    result: dict[str, Any] = {"omega_h": diag, "phase": j}
    if row is not None:
        pd, pj = row.printed[matrix]
        result.update({"case": row.case, "table": row.table, "features": list(row.features),
                       "paper": {"omega_h": list(pd), "phase": pj}})

    def text() -> None:
        names = {1: "approach", 2: "manipulate", 3: "leave"}
        label = f"{row.case} " if row else ""
        out.print(f"{label}f = {f}  diag(Ω_H^{matrix}) = {diag}  j* = {j} ({names[j]})")
        if row is not None and (tuple(diag), j) != row.printed[matrix]:
            pd, pj = row.printed[matrix]
            out.print(f"[yellow]the paper prints {list(pd)}/{pj} here; see "
                      f"docs/paper-notes.md[/yellow]")

    finish(result, json_, text)


@app.command(rich_help_panel="The paper")
def tables(
    world: World = world_option(),
    json_: bool = json_option(),
) -> None:
    """Tables II-IV regenerated from the cases' runs, beside the paper's.

    Each case's scenario is run; the features f observed at its switch back to AM go through
    Ω_H^1..Ω_H^3, and each row is set beside the paper's."""
    from ..eval.tables import format_tables, paper_tables

    need_sim(world)
    with status("running the cases…", json_=json_) as update:
        data = paper_tables(world.value, progress=lambda n: update(f"running {n}…"))
    finish(data, json_, lambda: out.print(format_tables(data), highlight=False))


@app.command(rich_help_panel="The paper")
def ablate(
    world: World = world_option(),
    only: Optional[str] = typer.Option(None, help="Comma-separated ablations: collaboration, "
                                                  "environmental-features, mode-trigger."),
    json_: bool = json_option(),
) -> None:
    """The ablations of Sec. V.F (Fig. 11-14), each a pair of measured runs.

    The method with and without r̄ (Fig. 11), with Ω_H^1/Ω_H^2
    (Fig. 12), with a safety-only trigger (Fig. 14) and with no trigger (Fig. 13). Each side
    is a run; its success and contacts are measured, not declared."""
    from ..eval.ablate import ablations, format_ablations, load_ablations

    need_sim(world)
    names = None
    if only:
        names = [n.strip() for n in only.split(",") if n.strip()]
        known = list(load_ablations())
        bad = [n for n in names if n not in known]
        if bad:
            raise UserError(f"unknown ablation {bad[0]!r}; ablations are {', '.join(known)}")
    with status("running…", json_=json_) as update:
        data = ablations(world.value, only=names, progress=lambda n: update(f"{n}…"))
    if json_:
        for ab in data["ablations"].values():
            for side in ab.values():
                if isinstance(side, dict):
                    side.pop("result", None)  # the timelines are for charts (reactask report)
    finish(data, json_, lambda: out.print(format_ablations(data), highlight=False))


