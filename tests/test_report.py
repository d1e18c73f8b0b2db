"""The features recorder, the feature and Monte-Carlo figures, and ``reactask report``."""

from __future__ import annotations

import copy
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path

import pytest
from matplotlib.figure import Figure

from reactask.eval.features import case_data, run_with_features
from reactask.eval.methods import engine_for
from reactask.specs import find_scenario, find_task
from reactask.viz.features import feature_plot
from reactask.viz.montecarlo import montecarlo_plot
from reactask.viz.report import render_report, write_report

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def s_c():
    sc = find_scenario("S-c")
    spec = find_task(sc.task)
    result, feats = run_with_features(spec, sc)
    return spec, result, feats


def test_features_of_s_c_follow_the_phases(s_c):
    spec, result, feats = s_c
    assert result.completed
    a1 = feats["robots"]["A1"]
    n = len(a1["t"])
    assert n == result.ticks and all(len(a1[k]) == n for k in ("subtask", "l1", "l2", "l3"))
    tol = spec.tolerances
    on3 = [k for k in range(n) if a1["subtask"][k] == 3]
    assert on3
    # O3 starts away from its target, and A1 places it there (after redoing S2): λ2 of
    # subtask 3 drops below the target tolerance.
    assert a1["l2"][on3[0]] > tol.target
    placed = [k for k in on3 if a1["l2"][k] <= tol.target]
    assert placed, "λ2 of subtask 3 never reached the target tolerance"
    t_placed = a1["t"][placed[0]]
    cut = next(s for s in result.mode_switches if s.cut_phase is not None)
    assert cut.cut_subtask == 3 and t_placed > cut.time  # not before the person's move
    # The manipulate phase of subtask 3 starts once λ1 is within the engage tolerance.
    m3 = next(s for s in result.timeline if s.subtask == 3 and s.phase == "manipulate")
    k = a1["t"].index(round(m3.start, 4))
    assert a1["l1"][k] <= tol.engage
    # The person is in the cell only for part of the run: the human distance is None otherwise.
    assert any(v is None for v in a1["h"]) and any(v is not None for v in a1["h"])


def test_feature_and_montecarlo_figures(s_c):
    _, result, feats = s_c
    fig = feature_plot(result.to_json(), feats, title="S-c")
    assert isinstance(fig, Figure) and len(fig.axes) == 1
    mc = {"stacking": _mc("stacking"), "assembly": _mc("assembly")}
    fig = montecarlo_plot(mc)
    assert isinstance(fig, Figure) and len(fig.axes) == 2


def _mc(task: str) -> dict:
    def m(rate: float, idle: float) -> dict:
        return {"success_rate": rate, "success_ci95": [max(rate - 0.2, 0.0), min(rate + 0.1, 1)],
                "contacts_while_human_moving": 0, "mean_idle_s": idle, "mean_cycle_s": 30.0}

    return {"task": task, "episodes": 4, "seed": 7, "method": m(1.0, 2.0),
            "stop_on_human": m(0.75, 6.0), "no_collaboration": m(0.5, 3.0)}


class _Page(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.imgs: list[str] = []
        self.text: list[str] = []
        self.scripts = 0

    def handle_starttag(self, tag, attrs):
        if tag == "img":
            self.imgs.append(dict(attrs)["src"])
        if tag == "script":
            self.scripts += 1

    def handle_data(self, data):
        self.text.append(data)


def _read(index: Path) -> _Page:
    p = _Page()
    p.feed(index.read_text(encoding="utf-8"))
    return p


def _check_images(index: Path, page: _Page) -> None:
    assert page.imgs
    for src in page.imgs:
        assert "/" not in src and not src.startswith(("http", "data:"))
        f = index.parent / src
        assert f.is_file(), src
        if src.endswith(".svg"):  # the task graphs (reactask graph)
            head = f.read_bytes()[:400]
            assert head.startswith(b"<?xml") and b"<svg" in head, src
        else:
            assert f.read_bytes()[:8] == PNG, src


def test_report_on_two_cases(tmp_path, s_c):
    _, result, _ = s_c
    tables = {"rows": [
        {"case": "S-(a)", "table": "II", "features": [0, 1, 1, 0],
         "omega_h": {"1": [0, 0, 1], "2": [0, 0, 1], "3": [0, 0, 1]}, "phases": [3, 3, 3],
         "paper": {"features": [0, 1, 1, 0], "phases": [3, 3, 3]}, "matches_paper": True},
        {"case": "S-(c)", "table": "II", "features": None, "omega_h": None, "phases": None,
         "paper": {"features": [1, 0, 1, 1], "phases": [2, 2, 1]}, "matches_paper": False},
    ]}
    ablations = {"ablations": {"collaboration": {
        "question": "Does r̄ matter?",
        "with": {"success": True, "cycle_time": 20.6, "result": result.to_json()},
        "without": {"success": False, "cycle_time": None}}}}
    def runner(name, world):
        # S-(e) as the paper prints the method: its hazards must show in the case's section
        if name == "S-e":
            return case_data(name, world, engine=engine_for(find_task("stacking"), "paper"))
        return case_data(name, world)

    index = write_report(tmp_path / "rep", cases=["S-a", "S-e"], case_runner=runner,
                         tables=tables, ablations=ablations, montecarlo=_mc("stacking"))
    assert index.name == "index.html"
    page = _read(index)
    _check_images(index, page)
    assert page.scripts == 0
    text = " ".join(page.text)
    for s in ("S-a", "S-e", "Table II", "f observed", "f paper", "j* paper", "match",
              "collaboration", "Monte-Carlo", "success_rate", "mean_idle_s", "4 episodes",
              "seed 7", "How to read"):
        assert s in text, s
    # two figures per case, one Gantt for the ablation side with a result, one Monte-Carlo
    assert len(page.imgs) == 2 * 2 + 1 + 1
    # every hazard of a case is in its section: S-(e)'s gripper closing on the hand too fast
    assert "robot / person part" in text and "gripper / hand" in text
    assert "touched H's hand" in text


def test_report_escapes_text_and_says_what_is_missing(tmp_path):
    case = copy.deepcopy(case_data("S-a"))
    case["description"] = "<script>alert(1)</script> & more"
    index, figures = render_report(tmp_path, cases=[case],
                                   missing={"montecarlo": "not importable"})
    html = index.read_text(encoding="utf-8")
    assert "<script>" not in html and "&lt;script&gt;" in html
    assert html.count("not available") == 3  # tables, ablations, Monte-Carlo
    assert "not importable" in html
    assert sorted(p.name for p in figures) == ["case-S-a-features.png", "case-S-a-gantt.png"]
    with pytest.raises(TypeError):
        write_report(tmp_path, cases=["S-a"])  # a name needs a case_runner


def test_cli_report(tmp_path):
    out = tmp_path / "r"
    proc = subprocess.run([sys.executable, "-m", "reactask.cli.main", "report", "--out",
                           str(out), "--cases", "S-a", "--episodes", "2"],
                          check=False, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    index = out / "index.html"
    page = _read(index)
    _check_images(index, page)
    assert "S-a" in " ".join(page.text)
    assert "graph-stacking.svg" in page.imgs  # the task's structure, only the case's task


def test_cli_report_unknown_case(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "reactask.cli.main", "report", "--out",
                           str(tmp_path), "--cases", "S-zz", "--episodes", "0"],
                          check=False, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1
    assert "S-zz" in proc.stderr and "Traceback" not in proc.stderr
