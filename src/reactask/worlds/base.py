"""The seam between the engine and a world it runs in (kinematic, physics, or a real cell)."""

from __future__ import annotations

from typing import Protocol, Sequence

from ..core.task import TaskSpec
from ..core.types import Decision, Observation


class World(Protocol):
    """A world advances in fixed steps; the engine sees it only through observations.

    Lifecycle: ``reset()`` once, then alternately ``observe()`` and ``step(decisions)``.
    """

    spec: TaskSpec
    time: float
    dt: float

    def reset(self) -> None: ...

    def observe(self) -> Observation: ...

    def step(self, decisions: Sequence[Decision]) -> None: ...

    def object_positions(self) -> dict[str, tuple[float, float, float] | None]:
        """Ground-truth object positions (None: not in the world yet), for scoring."""
        ...

    @property
    def script_done(self) -> bool:
        """Whether the scripted people (if any) have finished everything they were to do."""
        ...

    # Optional, for the run metrics (:func:`reactask.eval.runner.episode_metrics`):
    #   truth() -> reactask.worlds.truth.Truth, the ground truth the hazards are measured on
    #     (bodies as capsules, who holds what, speeds; reactask.eval.hazards);
    #   toppled() -> names of the objects that have tipped over.
