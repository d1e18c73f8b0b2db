"""The ablations of Sec. V.F (``reactask ablate``): the method against itself without r̄, with
fewer environmental features, with a safety-only trigger and with no trigger.

The setups are data (``specs/ablations/ablations.yaml``). Every side is a real run in the chosen
world, and its outcome is what that run measured: success (the task done, every object at rest
at its target), contacts with a moving person, stalls. Nothing is declared to fail.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, Callable

import yaml

from ..core.engine import Engine, EngineOptions
from ..core.reaction import builtin_matrix
from ..core.task import SpecError
from ..specs import find_scenario, find_task
from .runner import HAZARD_COUNTS, run_episode
from .tables import make_world

ABLATIONS_DIR = Path(__file__).resolve().parent.parent / "specs" / "ablations"
ABLATIONS_FILE = ABLATIONS_DIR / "ablations.yaml"


def load_ablations(path: str | Path = ABLATIONS_FILE) -> dict[str, Any]:
    """The ablation setups: name -> {paper, question, scenario, variants: {name: {...}}}."""
    data = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    if not isinstance(data, dict):
        raise SpecError("", "expected a mapping of ablation name -> setup", file=str(path))
    for name, ab in data.items():
        if not isinstance(ab, dict) or "variants" not in ab or "with" not in ab["variants"]:
            raise SpecError(name, "an ablation needs variants with a 'with' entry",
                            file=str(path))
        for v, side in ab["variants"].items():
            opts = (side or {}).get("options") or {}
            try:
                EngineOptions(**opts)
            except (TypeError, ValueError) as e:
                raise SpecError(f"{name}.variants.{v}.options", str(e), file=str(path)) from None
    return data


def _scenario(name: str):
    p = ABLATIONS_DIR / name
    return find_scenario(p if p.suffix in (".yaml", ".yml") and p.is_file() else name)


def run_side(setup: dict[str, Any], side: dict[str, Any], world: str,
             max_time: float) -> dict[str, Any]:
    """One variant: its run's metrics, the switches it took and the result for a chart."""
    side = side or {}
    sc = _scenario(side.get("scenario", setup["scenario"]))
    spec = find_task(sc.task)
    if side.get("matrix") is not None:
        spec = dataclasses.replace(spec, reaction=builtin_matrix(int(side["matrix"])))
    options = EngineOptions(**(side.get("options") or {}))
    r = run_episode(spec, sc, world=make_world(world, spec, sc), engine=Engine(spec, options),
                    max_time=max_time)
    m = dict(r.metrics)
    return {
        "success": r.success,
        "safe": all(m[k] == 0 for k in HAZARD_COUNTS),
        **{k: v for k, v in m.items() if k != "success"},
        "scenario": sc.name,
        "options": dataclasses.asdict(options),
        "matrix": spec.reaction.name,
        "failure": r.failure,
        "cuts": [{"agent": s.agent, "time": round(s.time, 3), "features": list(s.features),
                  "cut_phase": s.cut_phase} for s in r.mode_switches if s.features is not None],
        "result": r.to_json(),
    }


def ablations(world: str = "kinematic", *, max_time: float = 90.0, only: list[str] | None = None,
              progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """``{"world": ..., "ablations": {name: {"paper", "question", "with": {...},
    "without": {...}, ...}}}``: every variant of every setup, run once in ``world``."""
    out: dict[str, Any] = {}
    for name, setup in load_ablations().items():
        if only is not None and name not in only:
            continue
        entry: dict[str, Any] = {"paper": setup.get("paper", ""),
                                 "question": setup.get("question", "")}
        for v, side in setup["variants"].items():
            if progress is not None:
                progress(f"{name}: {v}")
            entry[v] = run_side(setup, side, world, max_time)
        out[name] = entry
    return {"world": world, "ablations": out}


def format_ablations(data: dict[str, Any]) -> str:
    lines = [f"Ablations of Sec. V.F ({data['world']} world)"]
    for name, ab in data["ablations"].items():
        lines.append(f"\n{name} — {ab['paper']}: {ab['question']}")
        for v, side in ab.items():
            if not isinstance(side, dict):
                continue
            idle = sum(side["idle_time"].values())
            what = ", ".join(f"{k}={val}" for k, val in side["options"].items()
                             if val != getattr(EngineOptions(), k))
            lines.append(
                f"  {v:<16} {side['scenario']:<6} {side['matrix']:<7} {what or 'the method':<28}"
                f" success={'yes' if side['success'] else 'NO':<3} "
                f"completed={'yes' if side['completed'] else 'NO':<3} "
                + " ".join(f"{k}={side[k]}" for k in HAZARD_COUNTS)
                + f" idle={idle:.1f} s"
                + (f" cycle={side['cycle_time']:.1f} s" if side["cycle_time"] else "")
                + (" STUCK" if side["stuck"] else ""))
    return "\n".join(lines)
