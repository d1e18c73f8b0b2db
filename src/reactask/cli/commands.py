"""Every command group, in the order ``reactask --help`` lists them (its panels)."""

# ruff: noqa: I001 (the order of these imports is the order of the help)
from . import spec, run, paper, evaluate, deploy  # noqa: F401
