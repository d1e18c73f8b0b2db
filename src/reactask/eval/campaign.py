"""Monte-Carlo campaigns on Ray, with a store that survives a kill (issue 14, item 5).

A campaign is :func:`reactask.eval.montecarlo.montecarlo` with its episodes kept on disk: the
store is a directory ::

    DIR/campaign.json                 the manifest: task, spec hash, seed, world, methods, ...
    DIR/rows/episode-000000.parquet   one file per finished episode, one row per method
    DIR/.lock                         held (flock) by the one process writing to DIR

Each episode file is written to a hidden temporary name and renamed into place
(:func:`os.replace`), so a kill leaves either the whole episode or none of it; a resumed
campaign runs only the episodes that have no file. Because an episode is a function of
(seed, episode) only (:func:`~reactask.eval.montecarlo.run_one`), the rows are the same whatever
the number of workers or machines, and the order they finished in.

:func:`run_campaign` runs what is missing, inline (``workers=1``) or on Ray (a local instance,
or a cluster with ``address``); :func:`load_records` reads the store back into the records
:func:`~reactask.eval.montecarlo.summarize` takes, and :func:`load_result` into the dict
:func:`~reactask.eval.montecarlo.montecarlo` returns, plus a ``"store"`` entry.

Ray and pyarrow are the ``campaign`` extra; both are imported only when used.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import hashlib
import json
import logging
import os
import re
import signal
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from .methods import DEFAULT_METHODS, METHODS
from .montecarlo import WORLDS, result_of

__all__ = ["ROW_COLUMNS", "CampaignError", "CampaignRun", "Manifest", "load_manifest",
           "load_records", "load_result", "load_rows", "result_from_records", "run_campaign",
           "spec_hash", "stored_episodes"]

FORMAT = "reactask-campaign"
FORMAT_VERSION = 1
MANIFEST = "campaign.json"
ROWS = "rows"
LOCK = ".lock"
INSTALL = "pip install 'reactask[campaign]'"

_EPISODE_FILE = re.compile(r"^episode-(\d{6,})\.parquet$")

# The scalar metrics of run_one's "metrics", as columns one can query (DuckDB, pandas, polars);
# the whole dict is also kept as JSON, which is what load_records reads back.
_INT_METRICS = ("unsafe_contacts", "midair_releases", "tugs", "order_violations",
                "human_robot_contacts", "toppled_objects", "dropped_objects")
_FLOAT_METRICS = ("min_separation", "ssm_violation_time", "cycle_time")

ROW_COLUMNS = ("episode", "method", "kind", "success", "completed", *_INT_METRICS,
               *_FLOAT_METRICS, "idle_time", "stuck", "failure", "scenario_json",
               "metrics_json", "hazards_json")
"""The columns of a stored row, in order. ``idle_time`` is summed over the robots (the
per-robot values are in ``metrics_json``); ``*_json`` are JSON text."""


class CampaignError(ValueError):
    """A store that is not one, or holds another campaign than the one asked for; a missing
    extra; a cluster that cannot be joined. The message says what to do."""


@functools.cache
def _schema() -> Any:
    import pyarrow as pa

    fields = [pa.field("episode", pa.int64(), nullable=False),
              pa.field("method", pa.string(), nullable=False),
              pa.field("kind", pa.string(), nullable=False),
              pa.field("success", pa.bool_(), nullable=False),
              pa.field("completed", pa.bool_(), nullable=False)]
    fields += [pa.field(k, pa.int64()) for k in _INT_METRICS]
    fields += [pa.field(k, pa.float64()) for k in _FLOAT_METRICS]
    fields += [pa.field("idle_time", pa.float64()), pa.field("stuck", pa.bool_()),
               pa.field("failure", pa.string())]
    fields += [pa.field(k, pa.string(), nullable=False)
               for k in ("scenario_json", "metrics_json", "hazards_json")]
    schema = pa.schema(fields)
    assert tuple(schema.names) == ROW_COLUMNS
    return schema


def _pyarrow() -> Any:
    try:
        import pyarrow  # noqa: F401
        import pyarrow.parquet as pq
    except ImportError as e:
        raise CampaignError(f"a campaign's store needs pyarrow, from the campaign extra "
                            f"({INSTALL}): {e}") from None
    return pq


# -- the manifest ----------------------------------------------------------------------------


def spec_hash(spec: Any) -> str:
    """SHA-256 of the task spec's content: its file parsed to plain data, written as canonical
    JSON. A comment or a re-indented line does not change it; any value does."""
    from ..specs.loader import read_document

    if spec.source:
        data, _ = read_document(spec.source, "a task needs name, robots and objects")
    else:  # built in code: its dataclass fields are its content
        data = repr(dataclasses.replace(spec, source=None))
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), ensure_ascii=False,
                      default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _task_ref(task: str) -> str:
    """What to load the task by when the campaign resumes: a shipped name as it is, a file by
    its absolute path (the same test as :func:`reactask.specs.find_task`)."""
    if task.endswith((".yaml", ".yml")) or "/" in task or Path(task).is_file():
        return str(Path(task).resolve())
    return task


@dataclass(frozen=True)
class Manifest:
    """What a store holds: the campaign's parameters. Everything but ``episodes`` (which may
    grow) and the time stamps must match for a campaign to resume."""

    task: str  # a shipped name, or the spec file's absolute path
    task_name: str
    spec_sha256: str
    seed: int
    world: str
    methods: tuple[str, ...]
    max_time: float
    episodes: int
    reactask_version: str
    created: str = dataclasses.field(default="", compare=False)
    updated: str = dataclasses.field(default="", compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "methods", tuple(self.methods))
        object.__setattr__(self, "max_time", float(self.max_time))
        if not self.methods:
            raise CampaignError("a campaign needs at least one method")
        for m in self.methods:
            if m not in METHODS:
                raise CampaignError(f"unknown method {m!r}; methods are {', '.join(METHODS)}")
        if len(set(self.methods)) != len(self.methods):
            raise CampaignError(f"methods repeat: {', '.join(self.methods)}")
        if self.world not in WORLDS:
            raise CampaignError(f"unknown world {self.world!r}; worlds are {', '.join(WORLDS)}")
        if isinstance(self.episodes, bool) or not isinstance(self.episodes, int) \
                or self.episodes < 1:
            raise CampaignError(f"episodes must be a whole number of at least 1, got "
                                f"{self.episodes!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise CampaignError(f"seed must be a whole number of 0 or more, got {self.seed!r}")
        if not self.max_time > 0:
            raise CampaignError(f"max_time must be more than 0 s, got {self.max_time}")

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["methods"] = list(self.methods)
        return {"format": FORMAT, "format_version": FORMAT_VERSION, **d}

    @classmethod
    def from_dict(cls, d: Any, where: str) -> Manifest:
        if not isinstance(d, dict) or d.get("format") != FORMAT:
            raise CampaignError(f"{where} is not a reactask campaign manifest")
        if d.get("format_version") != FORMAT_VERSION:
            raise CampaignError(f"{where} is format version {d.get('format_version')!r}; this "
                                f"reactask reads version {FORMAT_VERSION}")
        names = {f.name for f in dataclasses.fields(cls)}
        missing = sorted(n for n in names - set(d) if n not in ("created", "updated"))
        if missing:
            raise CampaignError(f"{where} lacks {', '.join(missing)}")
        try:
            return cls(**{k: v for k, v in d.items() if k in names})
        except CampaignError as e:
            raise CampaignError(f"{where}: {e}") from None

    def differences(self, other: Manifest) -> list[str]:
        """The parameters in which ``other`` (asked for) differs from this (stored), as
        ``name: stored -> asked``; ``episodes`` may grow, and methods may come in any order."""
        out = []
        for f in ("task_name", "seed", "world", "max_time", "reactask_version"):
            a, b = getattr(self, f), getattr(other, f)
            if a != b:
                out.append(f"{f} {a!r} there, {b!r} asked")
        if set(self.methods) != set(other.methods):
            out.append(f"methods {','.join(self.methods)} there, {','.join(other.methods)} "
                       f"asked")
        if other.episodes < self.episodes:
            out.append(f"episodes {self.episodes} there, {other.episodes} asked (a campaign "
                       f"may only grow)")
        return out


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def _write_atomic(path: Path, data: bytes) -> None:
    """``data`` at ``path``, whole or not at all: a hidden temporary beside it, synced, then
    renamed over it (a rename within a directory is atomic on POSIX and Windows)."""
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    with contextlib.suppress(OSError, AttributeError):  # the rename itself, on power loss
        fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def load_manifest(out: str | Path) -> Manifest:
    """The manifest of the store ``out``; :class:`CampaignError` if it is not a store."""
    p = Path(out) / MANIFEST
    if not p.is_file():
        raise CampaignError(f"{out} is not a campaign store (no {MANIFEST}); run "
                            f"`reactask campaign TASK --out {out}` to start one")
    try:
        d = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise CampaignError(f"{p}: cannot read the manifest: {e}") from None
    return Manifest.from_dict(d, str(p))


def _write_manifest(out: Path, m: Manifest) -> None:
    text = json.dumps(m.to_dict(), indent=2, ensure_ascii=False) + "\n"
    _write_atomic(out / MANIFEST, text.encode("utf-8"))


def _open_store(out: Path, asked: Manifest) -> Manifest:
    """Create the store, or check that the one there holds this campaign; the manifest to
    run with (the stored one, grown to ``asked.episodes``)."""
    _check_out(out)
    if (out / MANIFEST).is_file():
        have = load_manifest(out)
        diff = have.differences(asked)
        if diff:
            raise CampaignError(f"{out} holds another campaign: {'; '.join(diff)}. A resumed "
                                f"campaign keeps its parameters: give the stored ones (or "
                                f"leave them out), or another --out for a new campaign")
        if have.spec_sha256 != asked.spec_sha256:
            raise CampaignError(f"the spec of task {asked.task_name!r} changed since the "
                                f"campaign in {out} began (sha256 {have.spec_sha256[:12]} "
                                f"there, {asked.spec_sha256[:12]} now): its episodes would "
                                f"not be comparable; restore the spec or use another --out")
        if asked.episodes > have.episodes:
            have = dataclasses.replace(have, episodes=asked.episodes, updated=_now())
            _write_manifest(out, have)
        (out / ROWS).mkdir(exist_ok=True)
        return have
    try:
        (out / ROWS).mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise CampaignError(f"cannot create the store {out}: {e.strerror or e}") from None
    m = dataclasses.replace(asked, created=_now(), updated=_now())
    _write_manifest(out, m)
    return m


def _check_out(out: Path) -> None:
    """``out`` is a store, an empty directory or nothing yet: never write into a file or
    into a directory of other things."""
    if out.exists() and not out.is_dir():
        raise CampaignError(f"--out {out} is a file, not a directory for the campaign's store")
    if out.is_dir() and not (out / MANIFEST).is_file() \
            and any(p.name != LOCK for p in out.iterdir()):
        raise CampaignError(f"--out {out} is a directory with other files and no {MANIFEST}: "
                            f"give an empty or new directory for a new campaign")


@contextlib.contextmanager
def _locked(out: Path) -> Iterator[None]:
    """One writer per store: a second campaign on the same DIR would run the same episodes
    twice. The OS drops the lock when its holder dies, so a kill never leaves it stale."""
    try:
        import fcntl
    except ImportError:  # not POSIX: no lock
        yield
        return
    try:
        out.mkdir(parents=True, exist_ok=True)
        fd = os.open(out / LOCK, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as e:
        raise CampaignError(f"cannot use {out} for a campaign's store: {e.strerror or e}") \
            from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise CampaignError(f"another campaign is writing to {out}; wait for it, or use "
                                f"another --out") from None
        yield
    finally:
        os.close(fd)


# -- rows ------------------------------------------------------------------------------------


def _episode_path(out: Path, episode: int) -> Path:
    return out / ROWS / f"episode-{episode:06d}.parquet"


def stored_episodes(out: str | Path) -> set[int]:
    """The episodes whose file is in the store (temporaries of a killed write are not)."""
    rows = Path(out) / ROWS
    if not rows.is_dir():
        return set()
    return {int(m.group(1)) for p in rows.iterdir() if (m := _EPISODE_FILE.match(p.name))}


def _rows_of(rec: dict, methods: Sequence[str]) -> list[dict[str, Any]]:
    """The rows of one :func:`run_one` record, one per method, in ``methods`` order."""
    scenario = json.dumps(rec["scenario"], ensure_ascii=False)
    rows = []
    for name in methods:
        r = rec["methods"][name]
        m = r["metrics"]
        row: dict[str, Any] = {"episode": int(rec["episode"]), "method": name,
                               "kind": rec["kind"], "success": bool(r["success"]),
                               "completed": bool(r["completed"])}
        for k in _INT_METRICS:
            row[k] = None if m.get(k) is None else int(m[k])
        for k in _FLOAT_METRICS:
            row[k] = None if m.get(k) is None else float(m[k])
        idle = m.get("idle_time")
        row["idle_time"] = float(sum(idle.values())) if isinstance(idle, dict) else None
        row["stuck"] = None if m.get("stuck") is None else bool(m["stuck"])
        row["failure"] = r["failure"]
        row["scenario_json"] = scenario
        row["metrics_json"] = json.dumps(m, ensure_ascii=False)
        row["hazards_json"] = json.dumps(r["hazards"], ensure_ascii=False)
        rows.append(row)
    return rows


def _write_episode(out: Path, rec: dict, methods: Sequence[str]) -> None:
    import pyarrow as pa

    pq = _pyarrow()
    table = pa.Table.from_pylist(_rows_of(rec, methods), schema=_schema())
    buf = pa.BufferOutputStream()
    pq.write_table(table, buf)
    _write_atomic(_episode_path(out, int(rec["episode"])), buf.getvalue().to_pybytes())


def load_rows(out: str | Path) -> list[dict[str, Any]]:
    """Every stored row (:data:`ROW_COLUMNS`), by episode and then in the manifest's method
    order."""
    return _load_rows(Path(out), load_manifest(out))


def _load_rows(out: Path, m: Manifest) -> list[dict[str, Any]]:
    pq = _pyarrow()
    order = {name: i for i, name in enumerate(m.methods)}
    rows: list[dict[str, Any]] = []
    for e in sorted(stored_episodes(out)):
        p = _episode_path(out, e)
        try:
            got = pq.read_table(p, schema=_schema()).to_pylist()
        except Exception as err:  # noqa: BLE001 (pyarrow raises several kinds)
            raise CampaignError(f"{p}: not a readable episode file ({err}); delete it and "
                                f"resume to run episode {e} again") from None
        if sorted(r["method"] for r in got) != sorted(m.methods) \
                or any(r["episode"] != e for r in got):
            raise CampaignError(f"{p}: does not hold episode {e} for the methods "
                                f"{', '.join(m.methods)}; delete it and resume to run it again")
        rows += sorted(got, key=lambda r: order[r["method"]])
    return rows


def load_records(out: str | Path) -> tuple[Manifest, list[dict]]:
    """The manifest and the stored episodes as :func:`run_one` returned them, in episode
    order: what :func:`~reactask.eval.montecarlo.summarize` takes."""
    m = load_manifest(out)
    records: dict[int, dict] = {}
    for row in _load_rows(Path(out), m):
        rec = records.setdefault(row["episode"], {
            "episode": row["episode"], "kind": row["kind"],
            "scenario": json.loads(row["scenario_json"]), "methods": {}})
        rec["methods"][row["method"]] = {
            "success": row["success"], "completed": row["completed"],
            "failure": row["failure"], "metrics": json.loads(row["metrics_json"]),
            "hazards": json.loads(row["hazards_json"])}
    return m, [records[e] for e in sorted(records)]


def result_from_records(manifest: Manifest, records: list[dict]) -> dict[str, Any]:
    """What :func:`~reactask.eval.montecarlo.montecarlo` returns, from stored records: the
    same dict when every episode is stored; otherwise ``"episodes"`` is how many are."""
    return result_of(manifest.task_name, manifest.seed, manifest.world, records,
                     manifest.methods)


def load_result(out: str | Path) -> dict[str, Any]:
    """The store read as a Monte-Carlo result (:func:`result_from_records`), with ``"store"``:
    its path, the episodes asked for and stored, and the manifest."""
    m, records = load_records(out)
    result = result_from_records(m, records)
    result["store"] = {"path": str(Path(out)), "episodes_requested": m.episodes,
                       "episodes_stored": len(records), "manifest": m.to_dict()}
    return result


# -- running ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class CampaignRun:
    """What one call of :func:`run_campaign` did."""

    store: Path
    manifest: Manifest
    ran: tuple[int, ...]  # the episodes this call ran, in the order they finished
    skipped: int  # episodes already in the store
    backend: str  # "inline", "ray" (a local instance) or "ray-cluster"
    workers: int  # episodes at a time
    seconds: float

    def to_dict(self) -> dict[str, Any]:
        return {"path": str(self.store), "episodes_requested": self.manifest.episodes,
                "ran": len(self.ran), "skipped": self.skipped, "backend": self.backend,
                "workers": self.workers, "seconds": round(self.seconds, 2)}


def _episode(task: str, spec: Any, episode: int, seed: int, world: str,
             methods: tuple[str, ...], max_time: float, version: str) -> dict:
    """One episode, where it runs (inline or a Ray worker)."""
    from .. import __version__
    from . import montecarlo as mc

    if __version__ != version:  # a cluster node with another reactask gives other rows
        raise CampaignError(f"this worker has reactask {__version__}, the campaign "
                            f"{version}: install the same version on every node")
    # a worker may be another machine, whose file at that path (if any) need not be the one
    # hashed: it runs the driver's spec
    return mc.run_one(task, episode, seed, world, methods, max_time, spec=spec)


def _import_ray() -> Any:
    # Ray asks a server for usage statistics unless told not to: no network at run time.
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    try:
        import ray
    except ImportError as e:
        raise CampaignError(f"running a campaign on Ray needs ray, from the campaign extra "
                            f"({INSTALL}); or run it inline with --workers 1: {e}") from None
    return ray


def run_campaign(task: str, episodes: int, seed: int, out: str | Path,
                 world: str = "kinematic", methods: Sequence[str] | None = None,
                 max_time: float = 120.0, address: str | None = None,
                 workers: int | None = None,
                 progress: Callable[[int, int], None] | None = None) -> CampaignRun:
    """Run the episodes of a campaign that ``out`` does not hold yet, storing each as it ends.

    ``task`` is a shipped name or a spec file; ``episodes``, ``seed``, ``world``, ``methods``
    (default :data:`~reactask.eval.methods.DEFAULT_METHODS`) and ``max_time`` are
    :func:`~reactask.eval.montecarlo.montecarlo`'s. A store that exists must hold the same
    campaign (task and spec content, seed, world, methods, max_time, reactask version), else
    :class:`CampaignError`; ``episodes`` may grow it.

    ``workers=1`` without ``address`` runs inline, in this process. Otherwise on Ray: joining
    the cluster at ``address`` (``"host:6379"``, ``"auto"``; ``workers`` then caps the
    episodes at a time), or a local instance of ``workers`` CPUs (default: every core). An
    already initialised Ray is used as it is. ``progress(done, total)`` is called with the
    episodes stored, before the first and after each; an exception it raises stops the
    campaign with what was stored kept.
    """
    from .. import __version__
    from ..specs import find_task

    methods = tuple(methods) if methods is not None else DEFAULT_METHODS
    if workers is not None and workers < 1:
        raise CampaignError(f"workers must be at least 1, got {workers}")
    _pyarrow()
    spec = find_task(task)
    asked = Manifest(task=_task_ref(task), task_name=spec.name, spec_sha256=spec_hash(spec),
                     seed=seed, world=world, methods=methods, max_time=max_time,
                     episodes=episodes, reactask_version=__version__)
    out = Path(out)
    t0 = time.monotonic()
    _check_out(out)  # before the lock file is made in it
    with _locked(out):
        m = _open_store(out, asked)
        methods = m.methods
        for p in (out / ROWS).glob(".episode-*.tmp-*"):  # a killed write's; we hold the lock
            with contextlib.suppress(OSError):
                p.unlink()
        have = stored_episodes(out)
        todo = [e for e in range(m.episodes) if e not in have]
        done = m.episodes - len(todo)
        skipped = done
        ran: list[int] = []
        if progress is not None:
            progress(done, m.episodes)
        args = (m.seed, m.world, methods, m.max_time, __version__)

        def store(rec: dict) -> None:
            nonlocal done
            _write_episode(out, rec, methods)
            ran.append(int(rec["episode"]))
            done += 1
            if progress is not None:
                progress(done, m.episodes)

        if not todo:
            backend, n = "inline", 0
        elif workers == 1 and address is None:
            backend, n = "inline", 1
            for e in todo:
                store(_episode(task, spec, e, *args))
        else:
            backend = "ray-cluster" if address else "ray"
            n = _run_on_ray(task, spec, todo, args, store, address, workers)
    return CampaignRun(store=out, manifest=m, ran=tuple(ran), skipped=skipped, backend=backend,
                       workers=n, seconds=time.monotonic() - t0)


def _run_on_ray(task: str, spec: Any, todo: list[int], args: tuple,
                store: Callable[[dict], None], address: str | None,
                workers: int | None) -> int:
    """Run ``todo`` on Ray, calling ``store`` on each record as it arrives; the number of
    episodes run at a time."""
    ray = _import_ray()
    started = not ray.is_initialized()
    if started:
        # ray.init puts its own crash handler on SIGTERM, which ends the process without the
        # shutdown below; keep the caller's (the CLI turns SIGTERM into an interrupt)
        term = signal.getsignal(signal.SIGTERM)
        try:
            if address:
                ray.init(address=address, log_to_driver=False, logging_level=logging.WARNING)
            else:
                ray.init(num_cpus=workers or os.cpu_count() or 1, include_dashboard=False,
                         log_to_driver=False, logging_level=logging.WARNING)
        except (ConnectionError, RuntimeError, ValueError) as e:
            where = f"the Ray cluster at {address}" if address else "a local Ray instance"
            raise CampaignError(f"cannot start or join {where}: {e}. Start a cluster with "
                                f"`ray start --head` and give --address HOST:6379") from None
        if callable(term) and threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGTERM, term)
    try:
        cpus = int(ray.cluster_resources().get("CPU", 1)) or 1
        n = min(workers or cpus, cpus, len(todo))
        remote = ray.remote(num_cpus=1)(_episode)
        spec_ref = ray.put(spec)
        # A window of 2n episodes in flight rather than all of them: ray.wait is linear in
        # what it waits on, and an interrupted campaign has little to cancel.
        queue = iter(todo)
        pending: list[Any] = []

        def submit(k: int) -> None:
            for e in queue:
                pending.append(remote.remote(task, spec_ref, e, *args))
                k -= 1
                if k == 0:
                    return

        submit(2 * n)
        try:
            while pending:
                ready, rest = ray.wait(pending, num_returns=1)
                pending[:] = rest
                for ref in ready:
                    try:
                        rec = ray.get(ref)
                    except ray.exceptions.RayTaskError as e:
                        raise e.as_instanceof_cause() from None
                    store(rec)
                submit(len(ready))
        finally:
            for ref in pending:  # after an error or an interrupt: stop what is left
                with contextlib.suppress(Exception):
                    ray.cancel(ref, force=True)
    finally:
        if started:
            ray.shutdown()
    return n
