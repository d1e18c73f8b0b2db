"""The three features of each robot's current subtask over a run, for the figures (Fig. 3-9).

For robot k on subtask i (Sec. III.A) the recorder writes, at every control tick:

    λ1 = d_k^{i1} = ||x_k - o_k^i||      the end effector to the engage point (ends approach)
    λ2 = d_k^{i2} = ||o_k^i - o_k^{i*}||  the object to its target (ends manipulate)
    λ3 = d_k^{i3} = ||x_k - y_k^i||       the end effector to the leave/home point (ends leave)
    h  = d_n^{ki} = min_n ||x_n - o_k^i|| the nearest human to the object (f3 of Sec. IV.B)

Each ends its phase when it is at most its tolerance (the "0-1 boundary" of the Heaviside step:
engage, target, home; contact for h). The paper's Fig. 7-9 name them differently (there
λ1 = d^{i2}, λ2 = d^{i1}, λ3 = h); see :data:`PAPER_NAMES`.

The geometry is :func:`reactask.record.features.tick_features` (the one a log's features channel
uses), from the same observation the engine saw, built into a :class:`~reactask.core.model.Ctx`
the way :meth:`Engine.step` does (invalid or non-finite rows and absent humans read as far away,
and are recorded as ``None``).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from typing import Any

from ..core.engine import Engine
from ..core.model import TaskModel
from ..core.task import TaskSpec
from ..core.types import Observation
from ..record.features import FEATURE_KEYS, tick_features
from ..specs.scenario import Scenario
from ..worlds.kinematic import KinematicWorld
from .runner import RunResult, run_episode

__all__ = ["FEATURES", "PAPER_NAMES", "FeatureRecorder", "case_data", "make_world",
           "run_with_features"]

# key -> (label, tolerance name)
FEATURES: dict[str, tuple[str, str]] = {
    "l1": ("λ1 = d(x_k, o_k^i)", "engage"),
    "l2": ("λ2 = d(o_k^i, o_k^i*)", "target"),
    "l3": ("λ3 = d(x_k, y_k^i)", "home"),
    "h": ("d(x_n, o_k^i)", "contact"),
}
# The names the paper's Fig. 7-9 give the same distances.
PAPER_NAMES = {"l1": "λ2 in Fig. 7-9", "l2": "λ1 in Fig. 7-9", "l3": "d^{i3} (Fig. 3-5)",
               "h": "λ3 in Fig. 7-9"}

class FeatureRecorder:
    """Records λ1..λ3 (and the human's distance) of each robot's current subtask.

    Call :meth:`add` with the observation the engine stepped on and the tick it returned; or
    wrap a world with :meth:`watch` and pass :meth:`on_tick` to ``run_episode``.
    """

    def __init__(self, spec: TaskSpec, model: TaskModel | None = None) -> None:
        self.spec = spec
        self.model = model or TaskModel(spec)
        m = self.model
        self.tolerances = {"engage": spec.tolerances.engage, "target": spec.tolerances.target,
                           "home": spec.tolerances.home, "contact": spec.tolerances.contact}
        self.series: dict[str, dict[str, list]] = {
            name: {"t": [], "subtask": [], "l1": [], "l2": [], "l3": [], "h": []}
            for name in m.robot_names}
        self._last: Observation | None = None

    # -- wiring -------------------------------------------------------------------------------

    def watch(self, world: Any) -> _ObservedWorld:
        """A stand-in for ``world`` that remembers each observation it hands out."""
        return _ObservedWorld(world, self)

    def on_tick(self, t: float, tick: Any) -> None:
        """For ``run_episode(on_tick=...)``, with the world wrapped by :meth:`watch`."""
        if self._last is not None:
            self.add(self._last, tick)

    # -- the geometry ---------------------------------------------------------------------------

    def add(self, obs: Observation, tick: Any) -> None:
        # The same pure function writes the /reactask/features channel of a log.
        rows = tick_features(self.model, obs, tick.decisions)
        for d in tick.decisions:
            s = self.series[d.agent]
            row = rows[d.agent]
            s["t"].append(round(obs.time, 4))
            s["subtask"].append(row["subtask"])
            for key in FEATURE_KEYS:
                s[key].append(row[key])

    def to_json(self) -> dict[str, Any]:
        """``{"tolerances": {...}, "robots": {name: {"t", "subtask", "l1", "l2", "l3", "h"}}}``
        (lists of equal length; ``None`` where the feature is undefined)."""
        return {"tolerances": dict(self.tolerances),
                "labels": {k: v[0] for k, v in FEATURES.items()},
                "robots": {k: {kk: list(vv) for kk, vv in v.items()}
                           for k, v in self.series.items()}}


class _ObservedWorld:
    """Delegates everything to a world; remembers the last observation for the recorder."""

    def __init__(self, world: Any, recorder: FeatureRecorder) -> None:
        self._world = world
        self._recorder = recorder

    def observe(self) -> Observation:
        obs = self._world.observe()
        self._recorder._last = obs
        return obs

    def __getattr__(self, name: str) -> Any:
        return getattr(self._world, name)


def make_world(spec: TaskSpec, scenario: Scenario | None, world: Any = "kinematic", *,
               dt: float = 0.01, seed: int = 0, hand_noise: float = 0.0) -> Any:
    """A world by name (``kinematic`` or ``mujoco``), or ``world`` itself if it is one."""
    if world is None or world == "kinematic":
        return KinematicWorld(spec, scenario, dt=dt, seed=seed, hand_noise=hand_noise)
    if world == "mujoco":
        if sys.platform.startswith("linux"):
            os.environ.setdefault("MUJOCO_GL", "egl")
        from ..worlds.mujoco.world import MujocoWorld

        return MujocoWorld(spec, scenario, dt=dt, seed=seed, hand_noise=hand_noise)
    if isinstance(world, str):
        raise ValueError(f"unknown world {world!r}; available: kinematic, mujoco")  # noqa: TRY004
    return world


def run_with_features(spec: TaskSpec, scenario: Scenario | None = None, world: Any = None,
                      **kw: Any) -> tuple[RunResult, dict[str, Any]]:
    """``run_episode`` with a :class:`FeatureRecorder` attached: (result, features JSON).

    ``world`` is a world object, ``"kinematic"`` (default) or ``"mujoco"``; the other keyword
    arguments go to ``run_episode`` (an ``on_tick`` of the caller is still called)."""
    engine = kw.pop("engine", None) or Engine(spec)
    w = make_world(spec, scenario, world, dt=kw.get("dt", 0.01), seed=kw.get("seed", 0),
                   hand_noise=kw.get("hand_noise", 0.0))
    rec = FeatureRecorder(spec, engine.model)
    user_tick: Callable[[float, Any], None] | None = kw.pop("on_tick", None)

    def on_tick(t: float, tick: Any) -> None:
        rec.on_tick(t, tick)
        if user_tick is not None:
            user_tick(t, tick)

    result = run_episode(spec, scenario, world=rec.watch(w), engine=engine, on_tick=on_tick,
                         **kw)
    return result, rec.to_json()


def case_data(name: str, world: Any = "kinematic", *, spec: Any = None,
              **kw: Any) -> dict[str, Any]:
    """Everything the report shows of one interaction case, shipped (e.g. ``"S-c"``) or a
    scenario file: ``{"name", "task", "description", "paper", "world", "result", "features"}``.
    ``spec`` is the task to run it on (default: the scenario's own ``task:``)."""
    from ..specs import find_scenario, scenario_task

    sc = find_scenario(name)
    if spec is None:
        spec = scenario_task(sc)
    result, feats = run_with_features(spec, sc, world=world, **kw)
    return {"name": sc.name, "task": spec.name, "description": sc.description,
            "paper": sc.paper, "world": world if isinstance(world, str) else type(world).__name__,
            "agents": [r.name for r in spec.robots],
            "result": result.to_json(), "features": feats}
