"""Tests for reactask.viz (Gantt chart + text summary)."""

from __future__ import annotations

import copy
from typing import Any

import pytest
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from reactask.viz import gantt, save, text_summary


def _result() -> dict[str, Any]:
    """Two robots; A1 gets cut by a human in subtask 2 (approach)."""
    A1 = [
        (0, "wait", "AM", 0.0, 1.0),
        (1, "approach", "AM", 1.0, 3.0),
        (1, "manipulate", "AM", 3.0, 5.0),
        (1, "leave", "AM", 5.0, 6.5),
        (2, "approach", "AM", 6.5, 8.0),
        (2, "approach", "HM", 8.0, 11.0),
        (2, "approach", "AM", 11.0, 13.0),
        (2, "manipulate", "AM", 13.0, 15.0),
        (2, "leave", "AM", 15.0, 16.0),
        (None, "idle", "AM", 16.0, 20.0),
    ]
    A2 = [
        (1, "approach", "AM", 0.0, 2.5),
        (1, "manipulate", "AM", 2.5, 4.0),
        (1, "leave", "AM", 4.0, 4.1),  # too narrow for a label
        (3, "approach", "AM", 4.1, 7.0),
        (3, "manipulate", "AM", 7.0, 10.0),
        (3, "leave", "AM", 10.0, 12.0),
        (None, "idle", "AM", 12.0, 20.0),
    ]
    timeline = []
    for agent, segs in (("A1", A1), ("A2", A2)):
        timeline += [
            {"agent": agent, "subtask": st, "phase": ph, "mode": mo, "start": s, "end": e}
            for st, ph, mo, s, e in segs
        ]
    switches = [
        {"agent": "A1", "time": 8.0, "to": "HM", "reason": "human-moving",
         "features": None, "omega_h": None, "cut_phase": None, "next_subtask": None},
        {"agent": "A1", "time": 11.0, "to": "AM", "reason": "human-stopped",
         "features": [1, 0, 1, 1], "omega_h": [1, 0, 0], "cut_phase": 1,
         "next_subtask": 2},
    ]
    return {"task": "stacking", "scenario": "S-c", "success": True, "sim_time": 20.0,
            "timeline": timeline, "mode_switches": switches}


def _bars(fig: Figure) -> list[Rectangle]:
    ax = fig.axes[0]
    return [p for p in ax.patches if isinstance(p, Rectangle)]


def _texts(fig: Figure) -> list[str]:
    return [t.get_text() for t in fig.axes[0].texts]


def test_gantt_lanes_in_order_of_appearance() -> None:
    fig = gantt(_result())
    assert isinstance(fig, Figure)
    assert len(fig.axes) == 1
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.get_yticklabels()] == ["A1", "A2"]
    # first agent is the top lane (y axis inverted)
    bottom, top = ax.get_ylim()
    assert bottom > top
    assert ax.get_xlabel() == "time [s]"
    assert ax.get_title() == "stacking — S-c"


def test_gantt_agents_override_order_and_title() -> None:
    result = _result()
    result["scenario"] = None
    fig = gantt(result, agents=["A2", "A1"])
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.get_yticklabels()] == ["A2", "A1"]
    assert ax.get_title() == "stacking — automatic mode"
    assert gantt(result, title="custom").axes[0].get_title() == "custom"
    # A2 is on lane 0 now: its first bar (1-1, starts at 0.0) is centred at y=0
    first = min(_bars(fig), key=lambda p: (p.get_y(), p.get_x()))
    assert first.get_x() == pytest.approx(0.0)
    assert first.get_width() == pytest.approx(2.5)


def test_gantt_one_bar_per_non_idle_segment() -> None:
    result = _result()
    non_idle = [s for s in result["timeline"] if s["phase"] != "idle"]
    fig = gantt(result)
    bars = _bars(fig)
    assert len(bars) == len(non_idle) == 15
    hatched = [p for p in bars if p.get_hatch()]
    assert len(hatched) == 1
    assert hatched[0].get_x() == pytest.approx(8.0)
    assert hatched[0].get_width() == pytest.approx(3.0)
    # phases get distinct colours, wait is grey-ish (r == g == b)
    by_x = {(round(p.get_x(), 3), round(p.get_y(), 3)): p.get_facecolor() for p in bars}
    wait_colour = by_x[(0.0, -0.3)]
    assert wait_colour[0] == wait_colour[1] == wait_colour[2]
    colours = {p.get_facecolor() for p in bars}
    assert len(colours) == 4


def test_gantt_labels_and_switch_annotations() -> None:
    texts = _texts(gantt(_result()))
    for label in ("w", "1-1", "1-2", "1-3", "2-1", "2-2", "3-1", "3-2", "3-3"):
        assert label in texts, label
    # A2's 0.1 s leave bar of subtask 1 is too narrow to be labelled,
    # A1's 1.5 s leave bar of subtask 1 is labelled: exactly one "1-3"
    assert texts.count("1-3") == 1
    assert "j*=1" in texts
    assert "" not in texts


def test_save_png(tmp_path) -> None:
    out = save(gantt(_result()), tmp_path / "sub" / "dir" / "g.png")
    assert out == tmp_path / "sub" / "dir" / "g.png"
    data = out.read_bytes()
    assert data.startswith(b"\x89PNG")
    assert len(data) > 5_000


def test_text_summary() -> None:
    text = text_summary(_result())
    lines = text.splitlines()
    assert lines[0] == "task=stacking  scenario=S-c  success=True  sim_time=20.00 s"
    a1 = next(line for line in lines if line.startswith("A1"))
    a2 = next(line for line in lines if line.startswith("A2"))
    assert "0:w  1:a m l  2:a a(HM) a m l" in a1
    assert "HM periods: 1, HM time: 3.00 s" in a1
    assert "3:a m l" in a2
    assert "HM periods: 0, HM time: 0.00 s" in a2
    assert "  t=8.00 A1 -> HM (human-moving)" in lines
    assert "  t=11.00 A1 -> AM  f=[1,0,1,1] Ω_H=[1,0,0] j*=1 next=2" in lines
    assert text == text_summary(copy.deepcopy(_result()))  # deterministic
    assert all(ord(c) < 128 for c in text.replace("Ω", "").replace("—", ""))


def test_text_summary_counts_separate_hm_periods() -> None:
    result = _result()
    # a second, separate HM period on A2 made of two contiguous segments
    tl = result["timeline"]
    for seg in tl:
        if seg["agent"] == "A2" and seg["subtask"] == 3 and seg["phase"] != "approach":
            seg["mode"] = "HM"
    text = text_summary(result)
    a2 = next(line for line in text.splitlines() if line.startswith("A2"))
    assert "HM periods: 1, HM time: 5.00 s" in a2
    assert "3:a m(HM) l(HM)" in a2
    tl[1]["mode"] = "HM"  # A1 approach of subtask 1 -> second A1 period
    a1 = next(line for line in text_summary(result).splitlines() if line.startswith("A1"))
    assert "HM periods: 2, HM time: 5.00 s" in a1


def test_empty_timeline() -> None:
    result = {"task": "stacking", "scenario": None, "success": False,
              "sim_time": 0.0, "timeline": [], "mode_switches": []}
    fig = gantt(result)
    assert _bars(fig) == []
    assert [t.get_text() for t in fig.axes[0].get_yticklabels()] == []
    text = text_summary(result)
    assert "mode switches: 0" in text
    fig2 = gantt(result, agents=["A1"])
    assert [t.get_text() for t in fig2.axes[0].get_yticklabels()] == ["A1"]
