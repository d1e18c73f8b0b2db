"""Logs and live view: a run's observations, decisions, modes, monitor, features and a 3-D scene
on Foxglove channels, written to MCAP and/or served over Foxglove's WebSocket protocol, and a
replay that steps a fresh engine through a log and compares its decisions (docs/foxglove.md).

foxglove-sdk and mcap are optional (``pip install 'reactask[deploy]'``): they are imported when
a recorder is made or a log is read, not when this package is.
"""

from .channels import LiveView, McapRecorder, Recording
from .features import tick_features
from .replay import ReplayError, read_log, replay
from .specdata import spec_from_data, spec_to_data

__all__ = ["LiveView", "McapRecorder", "Recording", "ReplayError", "read_log", "replay",
           "spec_from_data", "spec_to_data", "tick_features"]
