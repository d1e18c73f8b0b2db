"""How a world's tracker sees the scripted people: presence, latency, dropout and noise."""

from __future__ import annotations

from collections import deque
from typing import Sequence

import numpy as np

from ..core.task import TaskSpec
from ..core.types import Presence
from ..specs.scenario import Scenario, check_scenario
from .bodies import TableTop, person_body
from .human import ScriptedHuman


def scripted_humans(spec: TaskSpec, scenario: Scenario | None) -> list[ScriptedHuman]:
    """One scripted person per human of the task; the scenario drives its ``human`` (the
    task's first human by default), the others stay outside."""
    who = (scenario.human or spec.humans[0].name) if scenario else None
    return [ScriptedHuman(spec, h, scenario if h.name == who else None) for h in spec.humans]


class HandTracker:
    """A tracked-hand sensor: the pose ``latency`` seconds old, lost with probability
    ``dropout`` per tick, with Gaussian ``noise`` (m, per axis); a person outside is ABSENT.

    With ``table`` (a :class:`~.bodies.TableTop`) it tracks the arm too, as a body tracker
    does: the wrist, elbow and shoulder of :func:`~.bodies.person_body`, with the hand's
    latency, dropout and noise, in :attr:`body` after each :meth:`sense`
    (:attr:`Observation.body <reactask.core.types.Observation.body>`)."""

    def __init__(self, n_humans: int, dt: float, rng: np.random.Generator, *,
                 noise: float = 0.0, latency: float = 0.0, dropout: float = 0.0,
                 table: TableTop | None = None) -> None:
        lag = max(0, int(round(latency / dt)))
        self._delay = [deque(maxlen=lag + 1) for _ in range(n_humans)]
        self.rng = rng
        self.noise = noise
        self.dropout = dropout
        self.table = table
        self.body: tuple[np.ndarray | None, ...] | None = None

    def sense(self, humans: Sequence[ScriptedHuman], rows: Sequence[int], pos: np.ndarray,
              valid: np.ndarray) -> tuple[Presence, ...]:
        """Write each hand into ``pos``/``valid`` at its row; return the presences."""
        presence = []
        body: list[np.ndarray | None] = []
        for buf, idx, human in zip(self._delay, rows, humans):
            arm = None
            if self.table is not None and human.inside:
                b = person_body(human.pos, human.start, self.table)
                arm = [list(b.a[3]), list(b.b[1]), list(b.a[1])]  # wrist, elbow, shoulder
            buf.append((human.inside, list(human.pos), arm))
            inside, p, arm = buf[0]
            body.append(None)
            if not inside:
                presence.append(Presence.ABSENT)
                valid[idx] = False
                continue
            presence.append(Presence.TRACKED)
            if self.dropout and self.rng.random() < self.dropout:
                valid[idx] = False
                continue
            if self.noise:
                p = [v + float(e) for v, e in zip(p, self.rng.normal(0.0, self.noise, 3))]
                if arm is not None:
                    arm = [[v + float(e) for v, e in zip(q, self.rng.normal(0.0, self.noise, 3))]
                           for q in arm]
            pos[idx] = p
            if arm is not None:
                body[-1] = np.array(arm, dtype=float)
        self.body = tuple(body) if self.table is not None else None
        return tuple(presence)


class PeopleWorld:
    """What every world with scripted people shares: its parameters, the people, the tracker."""

    def _setup(self, spec: TaskSpec, scenario: Scenario | None, dt: float, seed: int,
               hand_noise: float, hand_latency: float, hand_dropout: float) -> None:
        if scenario is not None:
            check_scenario(scenario, spec)
        self.spec = spec
        self.scenario = scenario
        self.dt = float(dt)
        self.seed = seed
        self.hand_noise = hand_noise
        self.hand_latency = hand_latency
        self.hand_dropout = hand_dropout

    def _reset_people(self) -> None:
        """A fresh random generator, the people at their start, an empty tracker."""
        self.rng = np.random.default_rng(self.seed)
        self.humans = scripted_humans(self.spec, self.scenario)
        self.tracker = HandTracker(len(self.humans), self.dt, self.rng, noise=self.hand_noise,
                                   latency=self.hand_latency, dropout=self.hand_dropout,
                                   table=TableTop.of(self.spec.workspace))

    @property
    def script_done(self) -> bool:
        """Whether the scripted people have finished everything they were to do."""
        return all(h.done for h in self.humans)
