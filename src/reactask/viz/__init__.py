"""Visualisation of reactask run results (Gantt-like charts, text summaries).

Depends only on the run-result dict shape of ``reactask run --json``.
"""

from .gantt import gantt, save, text_summary

__all__ = ["gantt", "save", "text_summary"]
