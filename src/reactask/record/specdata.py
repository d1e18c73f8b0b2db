"""A task spec as plain JSON data, so that a log carries what it needs to be replayed elsewhere.

:func:`spec_to_data` gives what :func:`reactask.specs.task_from_data` reads back into the same
:class:`TaskSpec`; the coefficient matrix travels also as its exact table (:func:`matrix_to_data`)
because a truth table cannot say everything a matrix can (the printed Eq. 15-16, several
coefficients at their largest).
"""

from __future__ import annotations

import dataclasses
from typing import Any, Mapping

from ..core.engine import EngineOptions
from ..core.reaction import CoefficientMatrix, MatrixError, builtin_matrix
from ..core.task import CollabTerm, TaskSpec

__all__ = ["matrix_from_data", "matrix_to_data", "options_from_data", "options_to_data",
           "spec_from_data", "spec_to_data"]


def _plain(v: Any) -> Any:
    """Tuples to lists, mappings to dicts, numpy scalars to numbers: JSON-ready."""
    if isinstance(v, Mapping):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, (str, bool, int, float)) or v is None:
        return v
    if hasattr(v, "tolist"):
        return _plain(v.tolist())
    return str(v)


def _term(t: CollabTerm | None) -> Any:
    if t is None:
        return None
    return {"until": t.text} if t.until else {"while": t.text}


def _reaction(m: CoefficientMatrix) -> dict[str, Any]:
    for k in (1, 2, 3):
        b = builtin_matrix(k)
        if m.name == b.name and m.n_features == b.n_features and m.table == b.table:
            return {"matrix": k}
    rows = []
    for idx, diag in enumerate(m.table):
        bits = [(idx >> (m.n_features - 1 - n)) & 1 for n in range(m.n_features)]
        best = max(diag)
        if best <= 0:
            # not expressible as a truth table: the exact table (matrix_to_data) rebuilds it
            return {"matrix": 3}
        rows.append({"f": ",".join(map(str, bits)), "phase": diag.index(best) + 1})
    return {"name": m.name, "truth_table": rows}


def spec_to_data(spec: TaskSpec) -> dict[str, Any]:
    """The task as the data of a YAML spec (``task_from_data(spec_to_data(s))`` equals ``s``
    but for its ``source``, and, for an exotic matrix, see :func:`matrix_to_data`)."""
    objects = {}
    for o in spec.objects:
        objects[o.name] = {"position": list(o.position), "orientation": list(o.orientation),
                           "handles": {k: list(v) for k, v in o.handles.items()},
                           "present": o.present, "size": list(o.size), "color": o.color,
                           "shape": o.shape}
        if o.mass is not None:
            objects[o.name]["mass"] = o.mass
    robots = {}
    for r in spec.robots:
        subs = []
        for s in r.subtasks:
            d: dict[str, Any] = {"object": s.object, "target": list(s.target),
                                 "pattern": s.pattern.value}
            for key in ("handle", "relative_to"):
                if getattr(s, key) is not None:
                    d[key] = getattr(s, key)
            if s.label:
                d["label"] = s.label
            if s.home is not None:
                d["home"] = list(s.home)
            for key in ("approach", "manipulate", "leave"):
                t = _term(getattr(s, key))
                if t is not None:
                    d[key] = t
            subs.append(d)
        rd: dict[str, Any] = {"home": list(r.home), "speed": r.speed, "subtasks": subs}
        if r.base is not None:
            rd["base"] = list(r.base)
        if r.start is not None:
            rd["start"] = _term(r.start)
        if r.zone is not None:
            rd["zone"] = {"min": list(r.zone[0]), "max": list(r.zone[1])}
        robots[r.name] = rd
    humans = {h.name: ({"start": list(h.start)} if h.start is not None else {})
              for h in spec.humans}
    return {
        "name": spec.name,
        "description": spec.description,
        "humans": humans,
        "tolerances": dataclasses.asdict(spec.tolerances),
        "trigger": dataclasses.asdict(spec.trigger),
        "safety": dataclasses.asdict(spec.safety),
        "reaction": _reaction(spec.reaction),
        "workspace": _plain(spec.workspace),
        "objects": objects,
        "robots": robots,
    }


def matrix_to_data(m: CoefficientMatrix) -> dict[str, Any]:
    return {"name": m.name, "n_features": m.n_features, "table": [list(d) for d in m.table]}


def matrix_from_data(d: Mapping[str, Any]) -> CoefficientMatrix:
    try:
        n = int(d["n_features"])
        table = tuple(tuple(int(v) for v in row) for row in d["table"])
        name = str(d["name"])
    except (KeyError, TypeError, ValueError) as e:
        raise MatrixError(f"malformed coefficient matrix in the log: {e}") from None
    if not 1 <= n <= 4 or len(table) != 2 ** n or any(len(row) != 3 for row in table):
        raise MatrixError("malformed coefficient matrix in the log: wrong shape")
    return CoefficientMatrix(name, n, table)  # type: ignore[arg-type]


def spec_from_data(data: Mapping[str, Any], reaction: Mapping[str, Any] | None = None, *,
                   source: str | None = None) -> TaskSpec:
    """The inverse of :func:`spec_to_data` (with the exact matrix when given)."""
    from ..specs.loader import task_from_data

    spec = task_from_data(dict(data), source=source)
    if reaction is not None:
        spec = dataclasses.replace(spec, reaction=matrix_from_data(reaction))
    return spec


def options_to_data(options: EngineOptions) -> dict[str, Any]:
    return dataclasses.asdict(options)


def options_from_data(d: Mapping[str, Any] | None) -> EngineOptions:
    if not d:
        return EngineOptions()
    known = {f.name for f in dataclasses.fields(EngineOptions)}
    return EngineOptions(**{k: v for k, v in d.items() if k in known})
