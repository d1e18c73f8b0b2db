"""Task specs and scenarios as data: the shipped ones load through the same path as a user's."""

from .loader import load_task, task_from_data
from .registry import (find_scenario, find_task, same_task, scenario_names, scenario_task,
                       task_names, task_path)
from .scenario import Scenario, load_scenario, scenario_from_data

__all__ = ["Scenario", "find_scenario", "find_task", "load_scenario", "load_task", "same_task",
           "scenario_from_data", "scenario_names", "scenario_task", "task_from_data",
           "task_names", "task_path"]
