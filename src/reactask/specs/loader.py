"""Load a task spec from YAML into :class:`reactask.core.TaskSpec`.

Every error names the file, the field's path and its line, and says what was expected: a user
who mistyped a key gets ``tasks/mine.yaml:14: at robots.A1.subtasks[2].tagret: unknown field
'tagret'; expected one of ...``, never a traceback.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Mapping

import yaml

from ..core.reaction import MatrixError, CoefficientMatrix, builtin_matrix
from ..core.task import _vec
from ..core.task import (CollabTerm, HumanSpec, ObjectSpec, RobotSpec, SpecError,
                         SubtaskSpec, TaskSpec, Tolerances, TriggerParams)


class _Doc:
    """Plain data from YAML plus the line of every path in it."""

    def __init__(self, file: str) -> None:
        self.file = file
        self.lines: dict[str, int] = {}

    def build(self, node: yaml.Node, path: str, line: int | None = None) -> Any:
        # A field's line is its key's line (a block value starts on the next one).
        self.lines[path] = line or node.start_mark.line + 1
        if isinstance(node, yaml.MappingNode):
            _LOADER.flatten_mapping(node)  # YAML merge keys (<<)
            out: dict[str, Any] = {}
            for k, v in node.value:
                key = self._scalar(k)
                if not isinstance(key, (str, int)):
                    raise SpecError(path, f"keys must be names, got {key!r}", file=self.file,
                                    line=k.start_mark.line + 1)
                key = str(key)
                if key in out:
                    raise SpecError(_join(path, key), "this key appears twice",
                                    file=self.file, line=k.start_mark.line + 1)
                out[key] = self.build(v, _join(path, key), k.start_mark.line + 1)
            return out
        if isinstance(node, yaml.SequenceNode):
            return [self.build(v, f"{path}[{n}]") for n, v in enumerate(node.value, start=1)]
        return self._scalar(node)

    @staticmethod
    def _scalar(node: yaml.Node) -> Any:
        return yaml.SafeLoader.construct_object(_LOADER, node)  # type: ignore[arg-type]

    def line(self, path: str) -> int | None:
        return nearest_line(self.lines, path)


_LOADER = yaml.SafeLoader("")


def nearest_line(lines: Mapping[str, int], path: str) -> int | None:
    """The line of a field path, or of its nearest parent that has one."""
    while path:
        if path in lines:
            return lines[path]
        cut = max(path.rfind("."), path.rfind("["))
        path = path[:cut] if cut > 0 else ""
    return lines.get("")


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _fields(d: Any, path: str, allowed: set[str], required: set[str] = frozenset()) -> dict:
    if not isinstance(d, dict):
        raise SpecError(path, f"expected a mapping with fields {', '.join(sorted(allowed))}, "
                              f"got {_kind(d)}")
    for key in d:
        if key not in allowed:
            raise SpecError(_join(path, key), f"unknown field {key!r}; expected one of "
                                              f"{', '.join(sorted(allowed))}")
    for key in required:
        if key not in d:
            raise SpecError(path, f"missing field {key!r}")
    return d


def _kind(v: Any) -> str:
    if v is None:
        return "nothing"
    if isinstance(v, dict):
        return "a mapping"
    if isinstance(v, list):
        return "a list"
    return f"{v!r}"


def _str(v: Any, path: str) -> str:
    if not isinstance(v, str) or not v:
        raise SpecError(path, f"expected a non-empty string, got {_kind(v)}")
    return v


def _bool(v: Any, path: str) -> bool:
    if not isinstance(v, bool):
        raise SpecError(path, f"expected true or false, got {_kind(v)}")
    return v


def _sub(fn: Callable[[], Any], path: str) -> Any:
    """Run a constructor whose SpecError paths are relative; make them absolute."""
    try:
        return fn()
    except SpecError as e:
        if e.path.startswith(("robots.", "objects.", "tolerances.", "trigger.")) or not path:
            raise
        raise SpecError(_join(path, e.path) if e.path else path, e.message) from None


def _term(v: Any, path: str) -> CollabTerm | None:
    if v is None:
        return None
    if isinstance(v, str):
        return _sub(lambda: CollabTerm(v, until=False), path)
    d = _fields(v, path, {"while", "until"})
    if len(d) != 1:
        raise SpecError(path, "give exactly one of 'while' (r̄ = expr) or 'until' (r̄ = not expr)")
    (key, text), = d.items()
    return _sub(lambda: CollabTerm(_str(text, _join(path, key)), until=(key == "until")),
                _join(path, key))


def _matrix(v: Any, path: str) -> CoefficientMatrix:
    if v is None:
        return builtin_matrix(3)
    d = _fields(v, path, {"matrix", "truth_table", "name"})
    if ("matrix" in d) == ("truth_table" in d):
        raise SpecError(path, "give either 'matrix: 1|2|3' or a 'truth_table'")
    if "matrix" in d:
        k = d["matrix"]
        if type(k) is not int or k not in (1, 2, 3):
            raise SpecError(_join(path, "matrix"), f"expected 1, 2 or 3 (Ω_H^1..3), got {k!r}")
        return builtin_matrix(k)
    rows = d["truth_table"]
    if not isinstance(rows, list) or not rows:
        raise SpecError(_join(path, "truth_table"), "expected a list of {f: '1,0,-,1', phase: j}")
    parsed = []
    for n, row in enumerate(rows, start=1):
        rp = f"{path}.truth_table[{n}]"
        r = _fields(row, rp, {"f", "phase"}, {"f", "phase"})
        parsed.append((str(r["f"]), r["phase"]))
    try:
        return CoefficientMatrix.from_truth_table(str(d.get("name", "custom")), parsed)
    except MatrixError as e:
        raise SpecError(_join(path, "truth_table"), str(e)) from None


def _object(name: str, v: Any, path: str) -> ObjectSpec:
    d = _fields(v, path, {"position", "orientation", "handles", "present", "size", "color",
                          "shape"}, {"position"})
    handles = d.get("handles") or {}
    if not isinstance(handles, dict):
        raise SpecError(_join(path, "handles"), "expected a mapping name: [x, y, z]")
    kw: dict[str, Any] = {"name": name, "position": d["position"], "handles": handles}
    if "orientation" in d:
        kw["orientation"] = d["orientation"]
    if "present" in d:
        kw["present"] = _bool(d["present"], _join(path, "present"))
    if "size" in d:
        kw["size"] = d["size"]
    if "color" in d:
        kw["color"] = _str(d["color"], _join(path, "color"))
    if "shape" in d:
        kw["shape"] = _str(d["shape"], _join(path, "shape"))
    return ObjectSpec(**kw)


_SUBTASK_FIELDS = {"object", "target", "pattern", "handle", "home", "relative_to", "approach",
                   "manipulate", "leave", "label"}


def _subtask(v: Any, path: str) -> SubtaskSpec:
    d = _fields(v, path, _SUBTASK_FIELDS, {"object", "target"})
    kw: dict[str, Any] = {"object": _str(d["object"], _join(path, "object")),
                          "target": d["target"]}
    if "pattern" in d:
        kw["pattern"] = d["pattern"]
    for key in ("handle", "relative_to", "label"):
        if key in d:
            kw[key] = _str(d[key], _join(path, key))
    if "home" in d:
        kw["home"] = d["home"]
    for key in ("approach", "manipulate", "leave"):
        if key in d:
            kw[key] = _term(d[key], _join(path, key))
    return _sub(lambda: SubtaskSpec(**kw), path)


def _robot(name: str, v: Any, path: str) -> RobotSpec:
    d = _fields(v, path, {"home", "base", "speed", "start", "subtasks"}, {"home", "subtasks"})
    subs = d["subtasks"]
    if not isinstance(subs, list) or not subs:
        raise SpecError(_join(path, "subtasks"), "expected a non-empty list of subtasks")
    kw: dict[str, Any] = {
        "name": name, "home": d["home"],
        "subtasks": tuple(_subtask(s, f"{path}.subtasks[{n}]")
                          for n, s in enumerate(subs, start=1)),
        "start": _term(d.get("start"), _join(path, "start")),
    }
    if "base" in d:
        kw["base"] = d["base"]
    if "speed" in d:
        kw["speed"] = d["speed"]
    return RobotSpec(**kw)


def _named(v: Any, path: str, what: str) -> dict[str, Any]:
    if not isinstance(v, dict) or not v:
        raise SpecError(path, f"expected a mapping of {what} by name, got {_kind(v)}")
    return v


def _humans(v: Any, path: str) -> tuple[HumanSpec, ...]:
    if v is None:
        return (HumanSpec("H"),)
    if isinstance(v, list):
        return tuple(HumanSpec(_str(h, f"{path}[{n}]")) for n, h in enumerate(v, start=1))
    out = []
    for name, h in _named(v, path, "humans").items():
        hp = _join(path, name)
        d = _fields(h or {}, hp, {"start"})
        start = _vec(_join(hp, "start"), d["start"]) if "start" in d else None
        out.append(HumanSpec(name, start))
    return tuple(out)


_TOP = {"name", "description", "robots", "humans", "objects", "tolerances", "trigger",
        "reaction", "workspace"}


def task_from_data(data: Any, *, source: str | None = None) -> TaskSpec:
    """Build a TaskSpec from already-parsed YAML/JSON data (no line numbers)."""
    d = _fields(data, "", _TOP, {"name", "robots", "objects"})
    objects = tuple(_object(n, o, f"objects.{n}")
                    for n, o in _named(d["objects"], "objects", "objects").items())
    robots = tuple(_robot(n, r, f"robots.{n}")
                   for n, r in _named(d["robots"], "robots", "robots").items())
    tol = _fields(d.get("tolerances") or {}, "tolerances", {"engage", "target", "home",
                                                            "contact"})
    trig = _fields(d.get("trigger") or {}, "trigger", set(TriggerParams.__dataclass_fields__))
    workspace = d.get("workspace") or {}
    if not isinstance(workspace, dict):
        raise SpecError("workspace", f"expected a mapping, got {_kind(workspace)}")
    return TaskSpec(
        name=_str(d["name"], "name"),
        description=str(d.get("description", "")),
        robots=robots,
        objects=objects,
        humans=_humans(d.get("humans"), "humans"),
        tolerances=Tolerances(**tol),
        trigger=TriggerParams(**trig),
        reaction=_matrix(d.get("reaction"), "reaction"),
        workspace=workspace,
        source=source,
    )


def _yaml_error(e: yaml.YAMLError, file: str) -> SpecError:
    mark = getattr(e, "problem_mark", None)
    msg = " ".join(str(getattr(e, "problem", None) or e).split())
    return SpecError("", f"not valid YAML: {msg}", file=file,
                     line=mark.line + 1 if mark else None)


def read_document(path: str | Path, empty: str) -> tuple[Any, "_Doc"]:
    """Parse a YAML file into plain data plus the line of every field path in it.

    Raises :class:`SpecError` with the file (and the line, where YAML knows it) when the file
    cannot be read, is not UTF-8, is not YAML, or is empty (``empty`` says what it should hold).
    """
    p = Path(path)
    file = str(p)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as e:
        raise SpecError("", f"cannot read the file: {e.strerror or e}", file=file) from None
    except UnicodeDecodeError as e:
        line = p.read_bytes()[: e.start].count(b"\n") + 1
        raise SpecError("", "the file is not UTF-8 text", file=file, line=line) from None
    doc = _Doc(file)
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
        if node is None:
            raise SpecError("", f"the file is empty; {empty}", file=file)
        return doc.build(node, ""), doc
    except yaml.reader.ReaderError as e:
        line = text[: e.position].count("\n") + 1
        raise SpecError("", f"not valid YAML: character {e.character!r} is not allowed",
                        file=file, line=line) from None
    except yaml.YAMLError as e:  # also a bad merge key, found while building
        raise _yaml_error(e, file) from None
    except SpecError as e:
        raise e.located(file, e.line or doc.line(e.path)) from None


def load_task(path: str | Path) -> TaskSpec:
    """Load a task spec file. Raises :class:`SpecError` (with file and line) on any problem."""
    data, doc = read_document(path, "a task needs name, robots and objects")
    try:
        return task_from_data(data, source=doc.file)
    except SpecError as e:
        raise e.located(doc.file, e.line or doc.line(e.path)) from None
