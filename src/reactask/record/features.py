"""λ1..λ3 of each robot's current subtask at one tick, for the ``/reactask/features`` channel.

One small pure function, used by the log's features channel and by
:class:`reactask.eval.features.FeatureRecorder` (the figures):

    λ1 = ||x_k - o_k^i||      the end effector to the engage point (ends approach)
    λ2 = ||o_k^i - o_k^i*||   the object to its target (ends manipulate)
    λ3 = ||x_k - y_k^i||      the end effector to the leave/home point (ends leave)
    h  = min_n ||x_n - o_k^i|| the nearest human to the object (f3)

Rows the engine cannot use (by :func:`reactask.core.presence.row_faults`: invalid, outside the
cell, a bad orientation or stamp; and a person not reported tracked) read as far away and give
``None``, as in the figures.
"""

from __future__ import annotations

import math
from typing import Any, Sequence

from ..core.geometry import box_distance
from ..core.model import FAR_AWAY, Ctx, TaskModel
from ..core.presence import observation_faults
from ..core.types import Decision, Observation, Presence

__all__ = ["FEATURE_KEYS", "tick_features"]

FEATURE_KEYS = ("l1", "l2", "l3", "h")
_DIGITS = 5


def _r(x: float | None) -> float | None:
    if x is None or not math.isfinite(x):
        return None
    return round(x, _DIGITS)


def _ctx(model: TaskModel, obs: Observation) -> tuple[Ctx, set[int]]:
    P = obs.positions.tolist()
    Q = obs.orientations.tolist() if obs.orientations is not None else None
    # The rows the engine cannot use, by the engine's own rule (core.presence); a person reads
    # as far away unless reported tracked with a usable pose (the engine's judgement over time,
    # an absence held or a jump, is not repeated here).
    bad = set(observation_faults(model, obs, P, Q))
    for h, idx in enumerate(model.human_idx):
        if (obs.humans[h] if obs.humans is not None else Presence.TRACKED) is not \
                Presence.TRACKED:
            bad.add(idx)
    for b in bad:
        P[b] = FAR_AWAY
    return Ctx(P, Q, None), bad


def tick_features(model: TaskModel, obs: Observation, decisions: Sequence[Decision]
                  ) -> dict[str, dict[str, Any]]:
    """``{robot: {"subtask", "l1", "l2", "l3", "h"}}`` for the subtask each decision is on
    (all ``None`` when a robot is idle or before its first subtask)."""
    ctx, bad = _ctx(model, obs)
    P = ctx.P
    dist = math.dist
    out: dict[str, dict[str, Any]] = {}
    for k, d in enumerate(decisions):
        i = d.subtask
        row: dict[str, Any] = {"subtask": i if i else None}
        if not i:
            row.update({key: None for key in FEATURE_KEYS})
            out[d.agent] = row
            continue
        st = model.robots[k].subtasks[i - 1]
        robot_ok = k not in bad
        obj_ok = st.obj not in bad and (st.rel is None or st.rel not in bad)
        row["l1"] = _r(dist(P[k], st.engage(ctx))) if robot_ok and obj_ok else None
        row["l2"] = _r(dist(P[st.obj], st.target_now(ctx))) if obj_ok else None
        row["l3"] = _r(dist(P[k], st.home)) if robot_ok else None
        near = None
        if st.obj not in bad:
            for h in model.human_idx:
                if h in bad:
                    continue
                # f3's distance: to the object's box (paper-notes N22)
                v = box_distance(P[h], P[st.obj], ctx.Q[st.obj] if ctx.Q is not None else None,
                                 model.objects[st.obj_name].size)
                near = v if near is None else min(near, v)
        row["h"] = _r(near)
        out[d.agent] = row
    return out
