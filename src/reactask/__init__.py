"""reactask: human-aware reactive task planning of sequential robotic manipulation tasks."""

__version__ = "0.1.0"
