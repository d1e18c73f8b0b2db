"""The task drawn as a graph: reactask.analysis.structure (the graph) and reactask.viz.taskgraph
(the drawing and the text form)."""

from __future__ import annotations

import dataclasses
import itertools
import json
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from reactask.analysis.structure import _compact_rows, matrix_info, task_graph
from reactask.core import TABLE_I, CoefficientMatrix, TaskModel, builtin_matrix
from reactask.specs.registry import find_task, task_names
from reactask.viz.taskgraph import draw_task_graph, graph_text, short, task_graph_figure

SHIPPED = ["stacking", "assembly", "packing"]

SYNTHETIC = """
name: synthetic
humans:
  H: {start: [0.0, 0.80, 0.25]}
  G: {start: [0.2, 0.80, 0.25]}
reaction:
  name: mine
  truth_table:
    - {f: "1,-,1", phase: 1}
    - {f: "1,-,0", phase: 2}
    - {f: "0,-,-", phase: 3}
objects:
  O1: {position: [-0.2, 0.2, 0.02], size: [0.04, 0.04, 0.04], handles: {top: [0, 0, 0.02]}}
  O2: {position: [0.0, 0.2, 0.02], size: [0.04, 0.04, 0.04]}
  O3: {position: [0.2, 0.2, 0.02], size: [0.04, 0.04, 0.04]}
robots:
  A1:
    home: [-0.25, -0.12, 0.30]
    subtasks:
      - {object: O1, target: [-0.2, 0.0, 0.02], label: one, handle: top,
         approach: {while: "untouched(O1)"}}
      - {object: O2, target: [0.0, 0.0, 0.02], label: two,
         manipulate: {until: "near(H, O2) or r(A2, 1, 3)"}}
      - {object: O3, target: [0.2, 0.0, 0.02], label: three,
         leave: {until: "at_target(A1.1)"}}
  A2:
    home: [0.25, -0.12, 0.30]
    start: {until: "far(A1, O1.top) and far(A3, A2)"}
    subtasks:
      - {object: O2, target: [0.0, 0.1, 0.02], label: "cost $5",
         leave: {while: "near(human, O2) and r(A1, 0, 2)"}}
  A3:
    home: [0.0, -0.12, 0.30]
    subtasks:
      - {object: O3, target: [0.2, 0.1, 0.02], label: three again,
         approach: {until: "near(A3, A1.3) and c(A1, 2)"}}
      - {object: O1, pattern: push, target: [-0.2, 0.1, 0.02],
         manipulate: {until: "touched(A2.1) and near(A1, O2) and near(A2, A1.1)"}}
"""


@pytest.fixture(scope="module")
def graphs():
    return {name: task_graph(find_task(name)) for name in SHIPPED}


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory):
    path = tmp_path_factory.mktemp("spec") / "synthetic.yaml"
    path.write_text(SYNTHETIC, encoding="utf-8")
    return task_graph(find_task(path))


def edge_set(g) -> set[tuple[str, str, tuple[str, ...]]]:
    return {(e.source, e.target, e.predicates) for e in g.edges}


# -- the graph ---------------------------------------------------------------------------------


def test_the_shipped_tasks_are_the_three_of_the_paper():
    assert set(SHIPPED) <= set(task_names())


@pytest.mark.parametrize("name", SHIPPED)
def test_every_robot_has_a_lane_with_three_phases_per_subtask(graphs, name):
    spec = find_task(name)
    g = graphs[name]
    assert [ln.robot for ln in g.lanes] == [r.name for r in spec.robots]
    for lane, r in zip(g.lanes, spec.robots):
        assert len(lane.phases) == 3 * len(r.subtasks)
        assert lane.start == (f"{r.name}.start" if r.start is not None else None)
        for i, s in enumerate(r.subtasks, start=1):
            ids = lane.phases[3 * (i - 1): 3 * i]
            assert ids == (f"{r.name}.{i}.approach", f"{r.name}.{i}.manipulate",
                           f"{r.name}.{i}.leave")
            for pid in ids:
                node = g.node(pid)
                assert (node.robot, node.subtask, node.kind) == (r.name, i, "phase")
                assert node.label == f"S{i} {s.label}"
                assert (node.object, node.handle, node.pattern) == (s.object, s.handle,
                                                                     s.pattern.value)
            assert lane.subtasks[i - 1] == f"S{i} {s.label}"
    assert [h for h in g.humans] == [h.name for h in spec.humans]
    assert {n.id for n in g.nodes if n.kind == "human"} == set(g.humans)


def test_stacking_has_one_lane_and_nothing_waits(graphs):
    g = graphs["stacking"]
    assert len(g.lanes) == 1 and g.lanes[0].start is None
    assert len(g.lanes[0].phases) == 15
    assert g.conditions == () and g.edges == ()
    # O4 and O5 are added by a person at run time
    assert [g.node(f"A1.{i}.approach").present for i in range(1, 6)] == [True] * 3 + [False] * 2


def test_assembly_edges_are_those_of_its_collaboration_vectors(graphs):
    g = graphs["assembly"]
    assert [ln.robot for ln in g.lanes] == ["A1", "A2"]
    assert [len(ln.subtasks) for ln in g.lanes] == [5, 3]
    assert g.node("A1.2.manipulate").label == "S2 place YL on the bar"
    # A2's start gate waits on A1.2: its block placed (manipulate) and A1 home (leave), or on
    # A1 at the bar's hold, where its S3 approach ends (N30)
    start = g.edges_into("A2.start")
    assert {(e.source, e.predicates) for e in start} == {
        ("A1.2.manipulate", ("at_target(A1.2)",)), ("A1.2.leave", ("at_home(A1.2)",)),
        ("A1.3.approach", ("near(A1, bar.hold)",))}
    assert {(e.text, e.mode) for e in start} == {
        ("(at_target(A1.2) and at_home(A1.2)) or near(A1, bar.hold)", "until")}
    # A1.5's approach waits on A2 holding the bar's right end: contact during A2.3 manipulate
    assert [(e.source, e.predicates) for e in g.edges_into("A1.5.approach")] == [
        ("A2.3.manipulate", ("c(A2, 3)",))]
    assert edge_set(g) == {
        ("A2.1.manipulate", "A1.2.leave", ("at_target(A2.1)",)),
        ("A2.1.leave", "A1.2.leave", ("at_home(A2.1)",)),
        ("A2.2.manipulate", "A1.3.manipulate", ("at_target(A2.2)",)),
        ("A2.3.manipulate", "A1.3.manipulate", ("c(A2, 3)",)),
        ("A2.3.manipulate", "A1.5.approach", ("c(A2, 3)",)),
        ("A1.2.manipulate", "A2.start", ("at_target(A1.2)",)),
        ("A1.2.leave", "A2.start", ("at_home(A1.2)",)),
        ("A1.3.approach", "A2.start", ("near(A1, bar.hold)",)),  # the approach engaging it
        ("A1.3.approach", "A2.1.leave", ("near(A1, A1.3)",)),  # near(R, R.i): its approach
        ("A1.3.manipulate", "A2.1.leave", ("at_target(A1.3)",)),
        ("A1.5.manipulate", "A2.3.approach", ("c(A1, 5)",)),
    }
    assert [c.target for c in g.conditions] == [
        "A1.2.leave", "A1.3.manipulate", "A1.5.approach", "A2.start", "A2.1.leave",
        "A2.3.approach"]
    assert [c.number for c in g.conditions] == [1, 2, 3, 4, 5, 6]


def test_packing_edges(graphs):
    g = graphs["packing"]
    assert [len(ln.subtasks) for ln in g.lanes] == [4, 4]
    assert [(e.source, e.predicates) for e in g.edges_into("A1.1.manipulate")] == [
        ("A2.1.manipulate", ("c(A2, 1)",))]
    # two predicates that read one phase are one edge
    assert [(e.source, e.predicates) for e in g.edges_into("A2.start")] == [
        ("A1.1.manipulate", ("at_target(A1.1)", "c(A1, 1)"))]
    assert {e.source for e in g.edges_into("A1.2.manipulate")} == {"A2.1.leave",
                                                                   "A2.2.manipulate"}
    assert [e.source for e in g.edges_into("A2.4.manipulate")] == ["A1.4.leave"]
    assert len(g.conditions) == 9 and len(g.edges) == 15
    assert [ln.zone is not None for ln in g.lanes] == [True, True]
    assert g.lanes[0].zone == ((-1.0, -1.0, -0.1), (-0.18, 1.0, 1.5))


@pytest.mark.parametrize("name", SHIPPED)
def test_edges_join_different_robots_and_match_the_compiled_references(graphs, name):
    """Every edge joins two robots, and the subtasks the edges read are exactly those the
    compiled model says each r̄ refers to (rbar_refs, start_refs), less the robot's own, and
    those of a ``near``/``far`` of an object's point (assembly's start gate, "near(A1,
    bar.hold)": the approach that engages it is drawn; the redo rule asks only for a subtask
    the condition names, paper-notes N30)."""
    spec = find_task(name)
    g = graphs[name]
    model = TaskModel(spec)
    for e in g.edges:
        assert g.node(e.source).robot != g.node(e.target).robot
    expected: dict[str, set[tuple[str, int]]] = {}
    for k, r in enumerate(model.robots):
        names = model.robot_names
        if r.start_refs:
            expected[f"{r.name}.start"] = {(names[m], i) for m, i in r.start_refs if m != k}
        for st in r.subtasks:
            for j, refs in enumerate(st.rbar_refs):
                if refs:
                    pid = g.lanes[k].phases[3 * (st.i - 1) + j]
                    expected[pid] = {(names[m], i) for m, i in refs if m != k}
    got: dict[str, set[tuple[str, int]]] = {}
    for e in g.edges:
        src = g.node(e.source)
        if all(p.startswith(("near(", "far(")) and "." in p and not p.split(",")[1].strip(
                " )").split(".")[1].isdigit() for p in e.predicates):
            expected.setdefault(e.target, set())
            continue  # a point of an object, not a subtask: no reference
        got.setdefault(e.target, set()).add((src.robot, src.subtask))
    assert got == {t: s for t, s in expected.items() if s}
    assert {c.target for c in g.conditions} == set(expected)


def test_predicates_map_to_the_phase_they_read(synthetic):
    g = synthetic
    into = {t: {(e.source, e.predicates) for e in g.edges_into(t)}
            for t in {e.target for e in g.edges}}
    # touched/untouched: any agent; a while term keeps its mode
    assert into["A1.1.approach"] == {("any", ("untouched(O1)",))}
    assert g.edges_into("A1.1.approach")[0].mode == "while"
    # near(H, ...): the human; r(R, i, 3): R.i leave
    assert into["A1.2.manipulate"] == {("H", ("near(H, O2)",)),
                                       ("A2.1.leave", ("r(A2, 1, 3)",))}
    # near(R, O.handle): R's subtasks engaging that point; near(R, agent): the whole robot
    assert into["A2.start"] == {("A1.1.approach", ("far(A1, O1.top)",)),
                                ("A3", ("far(A3, A2)",))}
    assert g.node("A3").kind == "robot"
    # near(human, ...): every human; r(R, 0, j) is a constant and reads nothing
    assert into["A2.1.leave"] == {("H", ("near(human, O2)",)), ("G", ("near(human, O2)",))}
    # near(A3, A1.3): A3's own subtask engaging A1.3's point: not an edge, but read
    assert into["A3.1.approach"] == {("A1.2.manipulate", ("c(A1, 2)",))}
    cond = {c.target: c for c in g.conditions}
    assert cond["A3.1.approach"].reads == ("A3.1.approach", "A1.2.manipulate")
    # near(R, X.i) with R not X, and R never engaging that point: the whole robot R
    assert into["A3.2.manipulate"] == {("any", ("touched(A2.1)",)),
                                       ("A1.2.approach", ("near(A1, O2)",)),
                                       ("A2", ("near(A2, A1.1)",))}
    # a condition that reads only its own robot has no edge but is listed
    assert "A1.3.leave" not in into
    assert cond["A1.3.leave"].reads == ("A1.1.manipulate",)
    assert g.node("A2.1.leave").label == "S1 cost $5"
    assert g.node("A3.2.manipulate").label == "S2 push O1"  # no label: pattern and object


# -- the human agent matrix ---------------------------------------------------------------------


@pytest.mark.parametrize("name", SHIPPED)
def test_the_shipped_tasks_use_table_i_omega3(graphs, name):
    m = graphs[name].matrix
    assert (m.name, m.n_features, m.builtin) == ("omega3", 4, 3)
    assert [(r.pattern, r.phase) for r in m.rows] == list(TABLE_I[3])
    assert [r.phase_label for r in m.rows] == ["approach", "manipulate", "leave", "leave",
                                               "approach", "leave"]
    assert len(m.features) == 4 and "completed" in m.features[0]


def covered(rows, n):
    for bits in itertools.product((0, 1), repeat=n):
        yield bits, {ph for pattern, ph in rows
                     if all(c == "-" or int(c) == b for c, b in zip(pattern.split(","), bits))}


@pytest.mark.parametrize("k", [1, 2, 3])
@pytest.mark.parametrize("literal", [False, True])
def test_compact_rows_give_the_matrix_back(k, literal):
    m = builtin_matrix(k, literal=literal)
    rows = _compact_rows(m)
    assert len(rows) <= len(TABLE_I[k]) < 2 ** m.n_features  # as compact as Table I
    for bits, phases in covered(rows, m.n_features):
        assert phases == {m.phase(bits)}, bits
    info = matrix_info(m)
    # the printed Eq. (15), (16) are not Table I's matrices; Eq. (14) is
    assert info.builtin == (None if literal and k > 1 else k)


def test_a_custom_truth_table_is_shown_as_a_compact_cover(synthetic):
    m = synthetic.matrix
    assert (m.name, m.n_features, m.builtin) == ("mine", 3, None)
    rows = [(r.pattern, r.phase) for r in m.rows]
    assert sorted(rows) == sorted([("1,-,1", 1), ("1,-,0", 2), ("0,-,-", 3)])
    table = CoefficientMatrix.from_truth_table("again", rows)
    assert table.table == CoefficientMatrix.from_truth_table(
        "x", [("1,-,1", 1), ("1,-,0", 2), ("0,-,-", 3)]).table


def test_a_matrix_named_otherwise_but_equal_to_table_i_is_recognised():
    spec = dataclasses.replace(find_task("stacking"), reaction=CoefficientMatrix.from_truth_table(
        "mine", [("1,1", 1), ("1,0", 2), ("0,-", 3)]))
    m = task_graph(spec).matrix
    assert (m.name, m.builtin) == ("mine", 1)
    assert [(r.pattern, r.phase) for r in m.rows] == list(TABLE_I[1])


# -- plain data -------------------------------------------------------------------------------


@pytest.mark.parametrize("name", SHIPPED)
def test_the_dict_round_trips_through_json(graphs, name):
    d = graphs[name].to_dict()
    assert json.loads(json.dumps(d)) == d
    assert {e["source"] for e in d["edges"]} <= {n["id"] for n in d["nodes"]}
    assert {e["target"] for e in d["edges"]} <= {n["id"] for n in d["nodes"]}
    assert len(d["nodes"]) == len(graphs[name].nodes)


def test_the_dict_of_packing_holds_its_zones_and_matrix(graphs):
    d = graphs["packing"].to_dict()
    assert d["lanes"][1]["zone"] == {"min": [0.18, -1.0, -0.1], "max": [1.0, 1.0, 1.5]}
    assert d["matrix"]["rows"][0] == {"pattern": "1,1,-,0", "phase": 1,
                                      "phase_label": "approach"}


# -- text -------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", SHIPPED + ["synthetic"])
def test_the_text_form_names_every_lane_condition_and_edge(graphs, synthetic, name):
    g = synthetic if name == "synthetic" else graphs[name]
    text = graph_text(g.to_dict())
    lines = text.splitlines()
    for lane in g.lanes:
        assert lane.robot in [line.split(" ")[0] for line in lines]
        for label in lane.subtasks:
            assert any(line.strip().startswith(label + " (") for line in lines), label
    for c in g.conditions:
        head = f"[{c.number}] {c.target} {c.mode} {c.text}"
        assert head in [line.strip() for line in lines]
        block = lines[[line.strip() for line in lines].index(head) + 1:]
        mine = [e for e in g.edges if e.condition == c.number]
        for e in mine:
            want = f"<- {e.source}"
            hit = [line for line in block[:len(mine)] if line.strip().startswith(want)]
            assert hit and hit[0].rstrip().endswith(" and ".join(e.predicates)), (c, e)
    if not g.conditions:
        assert "conditions: none" in text
    for row in g.matrix.rows:
        assert f"[{row.pattern}] -> {row.phase} {row.phase_label}" in text


def test_the_text_form_marks_waiting_phases(graphs):
    text = graph_text(graphs["assembly"].to_dict())
    assert "  start[4]" in text
    assert "S5 bar to frame (pick-and-place · bar.left): approach[3] -> manipulate -> leave" \
        in text


def test_text_needs_no_plotting_library(graphs):
    code = ("import sys, json; from reactask.viz.taskgraph import graph_text; "
            "from reactask.analysis.structure import task_graph; "
            "from reactask.specs.registry import find_task; "
            "graph_text(task_graph(find_task('assembly')).to_dict()); "
            "print('matplotlib' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"


def test_short_cuts_long_expressions():
    assert short("c(A2, 3)") == "c(A2, 3)"
    s = short("far(A2, A2.3) and c(A2, 4) and at_target(A2.4)")
    assert len(s) == 30 and s.endswith("…")
    assert short("a\n  b") == "a b"


# -- drawing ----------------------------------------------------------------------------------


def svg_text(path: Path) -> list[str]:
    root = ET.parse(path).getroot()  # well-formed XML, or ParseError
    assert root.tag.endswith("svg")
    # a mathtext string is one <tspan> per glyph, indented: drop the indentation between them
    # (its spaces are no-break spaces)
    return ["".join(t for t in el.itertext() if "\n" not in t).replace("\xa0", " ")
            for el in root.iter() if el.tag.endswith("text")]


@pytest.mark.parametrize("name", SHIPPED)
def test_the_svg_is_xml_and_holds_the_names_and_labels(graphs, name, tmp_path):
    g = graphs[name]
    out = draw_task_graph(g.to_dict(), tmp_path / "sub" / f"{name}.svg")
    assert out == tmp_path / "sub" / f"{name}.svg"
    texts = svg_text(out)
    for lane in g.lanes:
        assert lane.robot in texts
        for label in lane.subtasks:
            assert label in texts
    # an arrow label per edge, and the whole condition in the notes
    for e in g.edges:
        assert short(f"[{e.condition}] " + " ∧ ".join(e.predicates)) in texts
    for c in g.conditions:
        assert any(t.startswith(f"[{c.number}] {c.target} {c.mode} ") for t in texts)
    assert any("human agent matrix" in t for t in texts)


@pytest.mark.parametrize("name", SHIPPED)
def test_the_png_and_pdf_are_written(graphs, name, tmp_path):
    d = graphs[name].to_dict()
    png = draw_task_graph(d, tmp_path / f"{name}.png")
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
    pdf = draw_task_graph(d, tmp_path / f"{name}.pdf")
    assert pdf.read_bytes()[:5] == b"%PDF-"


def test_an_unknown_suffix_is_refused(graphs, tmp_path):
    with pytest.raises(ValueError, match="svg"):
        draw_task_graph(graphs["stacking"].to_dict(), tmp_path / "graph.jpg")
    assert not (tmp_path / "graph.jpg").exists()


@pytest.mark.parametrize("name", SHIPPED + ["synthetic"])
def test_no_two_texts_overlap_and_all_stay_in_the_figure(graphs, synthetic, name):
    g = synthetic if name == "synthetic" else graphs[name]
    fig = task_graph_figure(g.to_dict())
    renderer = fig.canvas.get_renderer()
    texts = [t for t in fig.axes[0].texts if t.get_text().strip()]
    boxes = [t.get_window_extent(renderer) for t in texts]
    inside = fig.bbox
    for t, b in zip(texts, boxes):
        assert inside.x0 <= b.x0 and b.x1 <= inside.x1 and inside.y0 <= b.y0 \
            and b.y1 <= inside.y1, t.get_text()
    for (t1, b1), (t2, b2) in itertools.combinations(zip(texts, boxes), 2):
        assert not b1.overlaps(b2), (t1.get_text(), t2.get_text())
    # one arrow per edge
    from matplotlib.patches import FancyArrowPatch
    arrows = [p for p in fig.axes[0].patches if isinstance(p, FancyArrowPatch)]
    assert len(arrows) == len(g.edges)


def test_others_lane_is_drawn_only_when_an_edge_starts_there(graphs, synthetic):
    def texts(g):
        return [t.get_text() for t in task_graph_figure(g.to_dict()).axes[0].texts]

    assert "others" in texts(synthetic) and "any agent" in texts(synthetic)
    assert "others" not in texts(graphs["assembly"])
    # a dollar in a label stays a dollar (no mathtext)
    assert r"S1 cost \$5" in texts(synthetic)
