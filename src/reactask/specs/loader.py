"""Load a task spec from YAML into :class:`reactask.core.TaskSpec`.

Every error names the file, the field's path and its line, and says what was expected: a user
who mistyped a key gets ``tasks/mine.yaml:14: at robots.A1.subtasks[2].tagret: unknown field
'tagret'; expected one of ...``, never a traceback. The keys each mapping may hold come from
:mod:`reactask.specs.schema`, which also gives the JSON Schema and docs/spec.md.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path
from typing import TYPE_CHECKING, AbstractSet, Any, Callable, Collection, Mapping

import yaml

from ..core.reaction import MatrixError, CoefficientMatrix, builtin_matrix
from ..core.task import _vec
from ..core.task import (CollabTerm, HumanSpec, ObjectSpec, RobotSpec, SpecError,
                         SafetyParams, SubtaskSpec, TaskSpec, Tolerances,
                         TriggerParams)
from .colors import COLORS

if TYPE_CHECKING:
    from .schema import Obj


MAX_BYTES = 256 << 10
"""The largest spec file read, in bytes; a bigger one is refused before it is parsed. A task
spec is a few KB (the largest shipped one 5 KB), and PyYAML, in pure Python, takes about a second
per MiB of short lines: 256 KiB keeps any file to a quarter of a second."""

MAX_VALUES = 10_000
"""The most values (keys, items, scalars) a file may hold, each expansion of an alias counted
anew. The largest shipped task has about 340; a "billion laughs" file of nine lines of aliases
expands to 10^9. PyYAML composes 10 000 values in about 0.2 s."""

MAX_DEPTH = 64
"""The deepest nesting of lists and mappings (a shipped spec nests 6). PyYAML's composer and
:meth:`_Doc.build` recurse, so a deeper file would end in a RecursionError."""


class _Composer(yaml.SafeLoader):
    """PyYAML's composer, stopped at :data:`MAX_DEPTH` and :data:`MAX_VALUES` as it reads: it
    recurses once a level, and takes 10 s for a flow list of 1 MiB. It notes each alias's line."""

    def __init__(self, stream: str, alias_lines: dict[tuple[int, Any], int]) -> None:
        super().__init__(stream)
        self.depth = self.values = 0
        self.alias_lines = alias_lines

    def compose_node(self, parent: yaml.Node | None, index: Any) -> yaml.Node:
        line = self.peek_event().start_mark.line + 1
        self.values += 1
        if self.values > MAX_VALUES:
            raise SpecError("", f"more than {MAX_VALUES} values", line=line)
        if self.check_event(yaml.AliasEvent):
            self.alias_lines[id(parent), index] = line
        if not self.check_event(yaml.CollectionStartEvent):
            return super().compose_node(parent, index)  # type: ignore[return-value]
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise SpecError("", f"nested deeper than {MAX_DEPTH} levels", line=line)
        node = super().compose_node(parent, index)
        self.depth -= 1
        return node  # type: ignore[return-value]


class _Doc:
    """Plain data from YAML plus the line of every path in it."""

    def __init__(self, file: str) -> None:
        self.file = file
        self.lines: dict[str, int] = {}
        # (id of the parent node, item index or key node) -> line of an alias written there: an
        # alias composes to the very node of its anchor, whose mark is the anchor's
        self.alias_lines: dict[tuple[int, Any], int] = {}
        self.values = 0
        self.open: set[int] = set()  # the collections on the path being built

    def build(self, node: yaml.Node, path: str, line: int | None = None,
              alias: tuple[str, int] | None = None) -> Any:
        """``alias``: the path and line of the outermost alias this node is built through."""
        # A field's line is its key's line (a block value starts on the next one).
        line = line or node.start_mark.line + 1
        self.lines[path] = line
        # Aliases are expanded here, each use a full copy: nine lines of nested aliases make
        # 10^9 values (a "billion laughs"), and an alias inside its own anchor is a cycle.
        self.values += 1
        if self.values > MAX_VALUES:
            where, at = alias or (path, line)
            raise SpecError(where, f"more than {MAX_VALUES} values (YAML aliases expand too far)",
                            line=at)
        if not isinstance(node, yaml.CollectionNode):
            return self._scalar(node, path, line)
        if id(node) in self.open:
            raise SpecError(path, "an alias refers to itself", line=line)
        if len(self.open) >= MAX_DEPTH:  # the composer saw to the rest: aliases nest this deep
            where, at = alias or (path, line)
            raise SpecError(where, f"nested deeper than {MAX_DEPTH} levels", line=at)
        self.open.add(id(node))
        try:
            return self._collection(node, path, alias)
        finally:
            self.open.discard(id(node))

    def _collection(self, node: yaml.CollectionNode, path: str,
                    alias: tuple[str, int] | None) -> Any:
        if isinstance(node, yaml.SequenceNode):
            items = []
            for n, v in enumerate(node.value, start=1):
                p, at = f"{path}[{n}]", self.alias_lines.get((id(node), n - 1))
                items.append(self.build(v, p, at, alias or ((p, at) if at else None)))
            return items
        _LOADER.flatten_mapping(node)  # type: ignore[arg-type] # YAML merge keys (<<)
        out: dict[str, Any] = {}
        for k, v in node.value:
            kl = k.start_mark.line + 1
            key = self._scalar(k, path, kl)  # a list comes back empty (PyYAML fills it later)
            if not isinstance(key, (str, int)):
                raise SpecError(path, f"keys must be names, got {_kind(key)}", line=kl)
            key = str(key)
            p = _join(path, key)
            if key in out:
                raise SpecError(p, "this key appears twice", line=kl)
            at = self.alias_lines.get((id(node), k))
            out[key] = self.build(v, p, at or kl, alias or ((p, at) if at else None))
        return out

    @staticmethod
    def _scalar(node: yaml.Node, path: str, line: int) -> Any:
        try:
            v = yaml.SafeLoader.construct_object(_LOADER, node)
            if type(v) is int:
                float(v)  # every number is used as a float: 10^400 overflows it
        except OverflowError:
            raise SpecError(path, "number out of range", line=line) from None
        except (ValueError, KeyError) as e:  # 4300 digits or more, !!int abc, !!bool maybe
            if node.value.lstrip("+-").replace("_", "").isdigit():
                raise SpecError(path, "number out of range", line=line) from None
            why = f": {e}" if isinstance(e, ValueError) else ""  # e.g. month must be in 1..12
            raise SpecError(path, f"cannot read {node.value!r} as "
                                  f"{node.tag.rsplit(':', 1)[-1]}{why}", line=line) from None
        return v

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


def _format(where: str) -> "Obj":
    """The mapping at ``where`` in the task format (``robots.*.subtasks[]``): the keys it may
    and must hold come from :mod:`reactask.specs.schema`, the one description of the format.
    (Imported here, on first use, rather than at the top: ``python -m reactask.specs.schema``
    must be the first to import that module.)"""
    from .schema import node

    return node("task", where)


def _fields(d: Any, path: str, allowed: AbstractSet[str],
            required: Collection[str] = frozenset()) -> dict:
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
        if e.path.startswith(("robots.", "objects.", "tolerances.", "trigger.", "safety.")
                             ) or not path:
            raise
        raise SpecError(_join(path, e.path) if e.path else path, e.message) from None


def _term(v: Any, path: str) -> CollabTerm | None:
    if v is None:
        return None
    if isinstance(v, str):
        return _sub(lambda: CollabTerm(v, until=False), path)
    d = _fields(v, path, _format("robots.*.start").keys)
    if len(d) != 1:
        raise SpecError(path, "give exactly one of 'while' (r̄ = expr) or 'until' (r̄ = not expr)")
    (key, text), = d.items()
    return _sub(lambda: CollabTerm(_str(text, _join(path, key)), until=(key == "until")),
                _join(path, key))


def _matrix(v: Any, path: str) -> CoefficientMatrix:
    if v is None:
        return builtin_matrix(3)
    d = _fields(v, path, _format("reaction").keys)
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
        f = _format("reaction.truth_table[]")
        r = _fields(row, rp, f.keys, f.required)
        parsed.append((str(r["f"]), r["phase"]))
    try:
        return CoefficientMatrix.from_truth_table(str(d.get("name", "custom")), parsed)
    except MatrixError as e:
        raise SpecError(_join(path, "truth_table"), str(e)) from None


def _object(name: str, v: Any, path: str) -> ObjectSpec:
    f = _format("objects.*")
    d = _fields(v, path, f.keys, f.required)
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
        kw["color"] = _color(d["color"], _join(path, "color"))
    if "shape" in d:
        kw["shape"] = _str(d["shape"], _join(path, "shape"))
    if "mass" in d:
        kw["mass"] = d["mass"]
    return ObjectSpec(**kw)


def _subtask(v: Any, path: str) -> SubtaskSpec:
    f = _format("robots.*.subtasks[]")
    d = _fields(v, path, f.keys, f.required)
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
    f = _format("robots.*")
    d = _fields(v, path, f.keys, f.required)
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
    if "zone" in d:
        zf = _format("robots.*.zone")
        z = _fields(d["zone"], _join(path, "zone"), zf.keys, zf.required)
        kw["zone"] = (z["min"], z["max"])
    return RobotSpec(**kw)


def _color(v: Any, path: str) -> str:
    name = _str(v, path)
    if name.lower() not in COLORS:
        raise SpecError(path, f"unknown colour {name!r}; colours are {', '.join(COLORS)}")
    return name


def _workspace(v: Any, path: str) -> dict[str, Any]:
    """``workspace``: the table and the fixtures on it, every field known (the geometry itself,
    on the table and inside it, is TaskSpec's check)."""
    if v is None:
        return {}
    d = _fields(v, path, _format("workspace").keys)
    out: dict[str, Any] = {}
    if d.get("table") is not None:
        tp = _join(path, "table")
        t = _fields(d["table"], tp, _format("workspace.table").keys)
        out["table"] = {k: (_color(val, _join(tp, k)) if k == "color" else
                            list(_vec(_join(tp, k), val))) for k, val in t.items()}
    if d.get("fixtures") is not None:
        fp = _join(path, "fixtures")
        fixtures = {}
        ff = _format("workspace.fixtures.*")
        for name, f in _named(d["fixtures"], fp, "fixtures").items():
            p = _join(fp, str(name))
            f = _fields(f, p, ff.keys, ff.required)
            fixtures[str(name)] = {k: (_color(val, _join(p, k)) if k == "color" else
                                       list(_vec(_join(p, k), val))) for k, val in f.items()}
        out["fixtures"] = fixtures
    return out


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
        d = _fields(h or {}, hp, _format("humans.*").keys)
        start = _vec(_join(hp, "start"), d["start"]) if "start" in d else None
        out.append(HumanSpec(name, start))  # type: ignore[arg-type]
    return tuple(out)


def task_from_data(data: Any, *, source: str | None = None) -> TaskSpec:
    """Build a TaskSpec from already-parsed YAML/JSON data (no line numbers)."""
    top = _format("")
    d = _fields(data, "", top.keys, top.required)
    objects = tuple(_object(n, o, f"objects.{n}")
                    for n, o in _named(d["objects"], "objects", "objects").items())
    robots = tuple(_robot(n, r, f"robots.{n}")
                   for n, r in _named(d["robots"], "robots", "robots").items())
    tol = _fields(d.get("tolerances") or {}, "tolerances", _format("tolerances").keys)
    trig = _fields(d.get("trigger") or {}, "trigger", _format("trigger").keys)
    safety = _fields(d.get("safety") or {}, "safety", _format("safety").keys)
    workspace = _workspace(d.get("workspace"), "workspace")
    return TaskSpec(
        name=_str(d["name"], "name"),
        description=str(d.get("description", "")),
        robots=robots,
        objects=objects,
        humans=_humans(d.get("humans"), "humans"),
        tolerances=Tolerances(**tol),
        trigger=TriggerParams(**trig),
        safety=SafetyParams(**safety),
        reaction=_matrix(d.get("reaction"), "reaction"),
        workspace=workspace,
        source=source,
    )


def _yaml_error(e: yaml.YAMLError, file: str) -> SpecError:
    mark = getattr(e, "problem_mark", None)
    msg = " ".join(str(getattr(e, "problem", None) or e).split())
    return SpecError("", f"not valid YAML: {msg}", file=file,
                     line=mark.line + 1 if mark else None)


def _read(p: Path, file: str) -> bytes:
    # A fifo or a device never ends (or blocks the open), a directory is no spec: look before
    # opening, and again at what was opened, in case the path was swapped in between.
    def refuse(reason: str) -> SpecError:
        return SpecError("", reason, file=file)

    try:
        if not stat.S_ISREG(os.stat(p).st_mode):
            raise refuse("not a regular file")
        with open(os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0)), "rb") as f:
            st = os.fstat(f.fileno())
            if not stat.S_ISREG(st.st_mode):
                raise refuse("not a regular file")
            data = f.read(MAX_BYTES + 1) if st.st_size <= MAX_BYTES else b""
    except OSError as e:
        raise SpecError("", f"cannot read the file: {e.strerror or e}", file=file) from None
    size = max(st.st_size, len(data))  # it may grow while read
    if size > MAX_BYTES:
        raise refuse(f"file of {size} bytes is larger than the {MAX_BYTES >> 10} KiB limit")
    return data


def read_document(path: str | Path, empty: str) -> tuple[Any, "_Doc"]:
    """Parse a YAML file into plain data plus the line of every field path in it.

    Raises :class:`SpecError` with the file (and the line, where YAML knows it) when the file
    cannot be read, is not a regular file, is larger than :data:`MAX_BYTES`, is not UTF-8, is
    not YAML, is empty (``empty`` says what it should hold), or holds a number out of float's
    range or more than :data:`MAX_VALUES` values or :data:`MAX_DEPTH` levels.
    """
    p = Path(path)
    file = str(p)
    data = _read(p, file)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data[: e.start].count(b"\n") + 1
        raise SpecError("", "the file is not UTF-8 text", file=file, line=line) from None
    text = text.replace("\r\n", "\n").replace("\r", "\n")  # as read_text() gave it
    doc = _Doc(file)
    try:
        loader = _Composer(text, doc.alias_lines)
        try:
            node = loader.get_single_node()
        finally:
            loader.dispose()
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
