"""The spec tools on the command line (issue 13): schema, verify, graph, a user's report, and
help without type noise on flags."""

import json
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

CYCLE = """\
name: gates-cycle
humans: {H: {start: [0.0, 0.85, 0.25]}}
workspace:
  table: {center: [0.0, 0.1, -0.02], size: [1.2, 0.8, 0.04]}
objects:
  O1: {position: [-0.30, 0.10, 0.02], size: [0.04, 0.04, 0.04]}
  O2: {position: [0.30, 0.10, 0.02], size: [0.04, 0.04, 0.04]}
robots:
  A1:
    base: [-0.40, -0.30, 0.0]
    home: [-0.25, -0.12, 0.30]
    start: {until: "at_target(A2.1)"}
    subtasks:
      - {object: O1, target: [-0.20, 0.30, 0.02]}
  A2:
    base: [0.40, -0.30, 0.0]
    home: [0.25, -0.12, 0.30]
    start: {until: "at_target(A1.1)"}
    subtasks:
      - {object: O2, target: [0.20, 0.30, 0.02]}
"""


def cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "reactask.cli.main", *args],
                          capture_output=True, text=True, cwd=cwd)


@pytest.mark.parametrize("command", [[], ["run"], ["montecarlo"], ["verify"], ["graph"],
                                     ["report"], ["check"]])
def test_help_shows_no_type_beside_a_flag(command):
    p = cli(*command, "--help")
    assert p.returncode == 0
    assert "<bool>" not in p.stdout and "--help" in p.stdout


def test_the_commands_are_grouped_in_the_help():
    p = cli("--help")
    panels = [w for w in ("Specs", "Run", "The paper", "Evaluation", "Deployment")
              if w in p.stdout]
    assert panels == ["Specs", "Run", "The paper", "Evaluation", "Deployment"]
    assert p.stdout.index("verify") < p.stdout.index("montecarlo")


@pytest.mark.parametrize("kind", ["task", "scenario"])
def test_schema_prints_the_json_schema(kind, tmp_path):
    p = cli("schema", kind)
    assert p.returncode == 0, p.stderr
    s = json.loads(p.stdout)
    assert s["$schema"].startswith("https://json-schema.org/")
    assert s["type"] == "object" and s["additionalProperties"] is False
    assert ("robots" if kind == "task" else "steps") in s["properties"]
    out = tmp_path / f"{kind}.json"
    assert cli("schema", kind, "--out", str(out)).returncode == 0
    assert json.loads(out.read_text()) == s
    assert cli("schema", "nope").returncode == 2


def test_verify_finds_two_start_gates_waiting_on_each_other(tmp_path):
    spec = tmp_path / "cycle.yaml"
    spec.write_text(CYCLE)
    p = cli("verify", str(spec), "--json")
    assert p.returncode == 1, p.stderr
    d = json.loads(p.stdout)
    dead = [f for f in d["findings"] if f["kind"] == "deadlock"]
    assert dead and set(dead[0]["robots"]) == {"A1", "A2"}
    assert any("at_target(A2.1)" in c for c in dead[0]["conditions"])
    assert any("at_target(A1.1)" in c for c in dead[0]["conditions"])
    text = cli("verify", str(spec))
    assert text.returncode == 1 and "deadlock" in text.stdout and "A1" in text.stdout
    # one gate less: A2 starts at once, A1 after it; nothing to find
    spec.write_text(CYCLE.replace('    start: {until: "at_target(A1.1)"}\n', ""))
    ok = cli("verify", str(spec), "--interventions", "0", "--json")
    assert ok.returncode == 0, ok.stdout
    assert json.loads(ok.stdout)["findings"] == []
    assert cli("verify", str(spec), "--interventions", "-1").returncode == 1


def test_verify_runs_on_each_shipped_task_without_people():
    for name in ("stacking", "assembly", "packing"):
        p = cli("verify", name, "--interventions", "0", "--json")
        assert p.returncode == 0, (name, p.stdout[-2000:], p.stderr[-2000:])


@pytest.mark.parametrize("command", ["verify", "graph"])
def test_a_scenario_given_for_a_task_is_named_as_one(command):
    from reactask.specs.registry import SCENARIOS_DIR

    p = cli(command, str(SCENARIOS_DIR / "A-c.yaml"))
    assert p.returncode == 1 and "Traceback" not in p.stderr
    assert "is a scenario" in p.stderr and f"reactask {command} assembly" in p.stderr


def test_graph_draws_a_shipped_task(tmp_path):
    svg = tmp_path / "assembly.svg"
    p = cli("graph", "assembly", "--out", str(svg))
    assert p.returncode == 0, p.stderr
    root = ET.parse(svg).getroot()
    assert root.tag.endswith("svg")
    assert "place YL on the bar" in svg.read_text()
    d = json.loads(cli("graph", "assembly", "--json").stdout)
    into_gate = [e for e in d["edges"] if e["target"] == "A2.start"]
    # A1's block placed, A1 home, or A1 at the bar's hold (the end of its S3 approach, N30)
    assert {e["source"] for e in into_gate} == {"A1.2.manipulate", "A1.2.leave",
                                                 "A1.3.approach"}
    text = cli("graph", "packing")
    assert text.returncode == 0 and "A2.start until at_target(A1.1)" in text.stdout
    assert cli("graph", "stacking", "--out", str(tmp_path / "g.txt")).returncode == 2


def test_the_report_lists_what_verify_finds(tmp_path):
    from reactask.specs.registry import TASKS_DIR

    out = tmp_path / "rep"
    p = cli("report", "--out", str(out), "--cases", "A-a", "--episodes", "0")
    assert p.returncode == 0, p.stderr
    page = (out / "index.html").read_text()
    assert "graph-assembly.svg" in page
    # (N26's cycle, a block moved beyond A2's push while A1 holds the bar, is gone with N30's
    # gate; with the gate as the paper prints it the report names it)
    assert "no deadlock" in page and "waits on:" not in page
    shipped = (TASKS_DIR / "assembly.yaml").read_text()
    gate = '"(at_target(A1.2) and at_home(A1.2)) or near(A1, bar.hold)"'
    assert gate in shipped
    cell = tmp_path / "printed.yaml"
    cell.write_text(shipped.replace(gate, '"at_target(A1.2) and at_home(A1.2)"')
                    .replace("name: assembly", "name: printed"))
    p = cli("report", "--out", str(out), "--task", str(cell), "--episodes", "0")
    assert p.returncode == 0, p.stderr
    page = (out / "index.html").read_text()
    assert "1 finding" in page and "waits on: A1 S3 manipulate: until at_target(A2.2)" in page


def test_report_on_a_users_cell(tmp_path):
    """A user's task file and scenario file, side by side: the report runs them (no paper
    tables: those are the paper's cases), and a scenario for another task is refused."""
    from reactask.specs.registry import SCENARIOS_DIR, TASKS_DIR

    cell = tmp_path / "cell.yaml"
    cell.write_text((TASKS_DIR / "stacking.yaml").read_text().replace("name: stacking",
                                                                      "name: mycell"))
    take = tmp_path / "take.yaml"
    take.write_text((SCENARIOS_DIR / "S-c.yaml").read_text().replace("task: stacking",
                                                                     "task: cell.yaml"))
    out = tmp_path / "rep"
    p = cli("report", "--out", str(out), "--task", str(cell), "--cases", str(take),
            "--episodes", "0", "--json")
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    names = [f.split("/")[-1] for f in d["figures"]]
    assert "graph-mycell.svg" in names and any(n.endswith("-gantt.png") for n in names)
    assert "tables" in d["missing"] and "graphs" not in d["missing"]
    page = (out / "index.html").read_text()
    assert "Task structure" in page and "mycell" in page
    # what reactask verify finds on the cell, under its graph
    assert "abstract states" in page and "no deadlock, zone overlap" in page
    other = cli("report", "--out", str(out), "--task", str(cell), "--cases", "A-a",
                "--episodes", "0")
    assert other.returncode == 1 and "written for task" in other.stderr
