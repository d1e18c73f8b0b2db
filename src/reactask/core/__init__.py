"""The pure core of reactask: spec + observation + small explicit state -> a decision per robot.

Imports numpy and nothing that does I/O.
"""

from .engine import Engine, EngineOptions, EngineState, RobotState
from .expr import ExprError, parse
from .model import TaskModel
from .presence import HumanView
from .reaction import TABLE_I, CoefficientMatrix, MatrixError, builtin_matrix
from .task import (CollabTerm, HumanSpec, ObjectSpec, Pattern, RobotSpec, SafetyParams,
                   SpecError, SubtaskSpec, TaskSpec, Tolerances, TriggerParams)
from .types import (Decision, Mode, ModeSwitch, Observation, ObservationError, Phase, Presence,
                    Tick)

__all__ = [
    "CoefficientMatrix", "CollabTerm", "Decision", "Engine", "EngineOptions", "EngineState", "ExprError",
    "HumanSpec", "HumanView", "MatrixError", "Mode", "ModeSwitch", "ObjectSpec", "Observation",
    "ObservationError", "Pattern", "Phase", "Presence", "RobotSpec", "RobotState", "SafetyParams",
    "SpecError",
    "SubtaskSpec", "TABLE_I", "TaskModel", "TaskSpec", "Tick", "Tolerances", "TriggerParams",
    "builtin_matrix", "parse",
]
