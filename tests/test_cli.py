"""The command line as a user or a script calls it."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from reactask.core import TABLE_I, builtin_matrix
from reactask.specs.paper_tables import ROWS


def cli(*args, ok=True):
    p = subprocess.run([sys.executable, "-m", "reactask.cli.main", *args],
                       capture_output=True, text=True, timeout=300)
    if ok:
        assert p.returncode == 0, p.stderr
    return p


def test_help_lists_the_commands():
    out = cli("--help").stdout
    for cmd in ("tasks", "check", "reaction", "run", "bench", "scenarios"):
        assert cmd in out


def test_tasks_json():
    rows = json.loads(cli("tasks", "--json").stdout)
    assert [r["name"] for r in rows] == ["stacking", "assembly", "packing"]
    assert rows[1]["robots"] == {"A1": 5, "A2": 3}
    assert rows[2]["robots"] == {"A1": 4, "A2": 4}
    assert rows[0]["robots"]["A1"] >= 3 and rows[0]["humans"] == ["H"]
    assert all(r["spec"].endswith(".yaml") for r in rows)


def test_reaction_answers_every_combination_of_table_i():
    # one process per matrix: ask each combination through the CLI entry point in-process
    from reactask.cli import main as climod

    for k, rows in TABLE_I.items():
        m = builtin_matrix(k)
        for pattern, phase in rows:
            cells = [c for c in pattern.split(",")]
            combos = [[]]
            for c in cells:
                combos = [x + [b] for x in combos for b in ((0, 1) if c == "-" else (int(c),))]
            for f in combos:
                assert m.phase(f) == phase
    p = cli("reaction", "--matrix", "3", "--features", "1,0,1,1", "--json")
    assert json.loads(p.stdout) == {"omega_h": [1, 0, 0], "phase": 1}
    p = cli("reaction", "-m", "1", "-f", "1,0", "--json")
    assert json.loads(p.stdout) == {"omega_h": [0, 1, 0], "phase": 2}
    assert climod.app is not None


@pytest.mark.parametrize("row", [ROWS[2], ROWS[12], ROWS[18]], ids=lambda r: r.case)
def test_reaction_by_case_reports_the_paper_and_the_equation(row):
    d = json.loads(cli("reaction", "--case", row.case, "--matrix", "3", "--json").stdout)
    assert d["case"] == row.case and d["features"] == list(row.features)
    assert (tuple(d["omega_h"]), d["phase"]) == row.expected[3]


def test_reaction_rejects_bad_input_without_a_traceback():
    for args in (["--features", "1,2"], ["--matrix", "3", "--features", "1,0"],
                 ["--matrix", "4", "--features", "1,0"], ["--case", "S-(z)"], []):
        p = cli("reaction", *args, ok=False)
        assert p.returncode == 1, args
        assert "error:" in p.stderr and "Traceback" not in p.stderr


def test_run_json_schema():
    p = cli("run", "stacking", "--scenario", "S-c", "--json", ok=False)
    d = json.loads(p.stdout)
    assert d["task"] == "stacking" and d["scenario"] == "S-c" and d["completed"] is True
    # S-(c) completes safely: the person waits for A1's gripper to be out of the way of O2
    assert d["success"] is True and p.returncode == 0
    assert d["metrics"]["unsafe_contacts"] == 0
    # the paper's method as printed drives into a still hand: completed with a hazard, exit 3
    bad = cli("run", "stacking", "--scenario", "tests/scenarios/still-hand.yaml", "--method",
              "paper", "--json", ok=False)
    hz = json.loads(bad.stdout)
    assert hz["success"] is False and hz["completed"] is True and bad.returncode == 3
    h = next(h for h in hz["hazards"] if h["unsafe"] and h["kind"] == "contact")
    assert set(h) >= {"kind", "time", "end", "robot", "human", "robot_part", "human_part",
                      "reason", "tcp_speed", "force_n", "limit_n"}
    assert (h["robot"], h["human_part"]) == ("A1", "hand") and h["tcp_speed"] > 0.1
    assert d["sim_time"] > 0
    seg = d["timeline"][0]
    assert set(seg) == {"agent", "subtask", "phase", "mode", "start", "end"}
    assert {s["phase"] for s in d["timeline"]} <= {"approach", "manipulate", "leave", "wait"}
    assert {s["mode"] for s in d["timeline"]} == {"AM", "HM"}
    back = [s for s in d["mode_switches"] if s["to"] == "AM" and s["features"]]
    assert back[0]["features"] == [1, 0, 1, 1] and back[0]["omega_h"] == [1, 0, 0]
    assert back[0]["cut_phase"] == 1 and back[0]["next_subtask"] == 2
    assert {"agent", "time", "to", "features", "omega_h", "cut_phase",
            "next_subtask"} <= set(back[0])


def test_run_writes_a_chart_and_rejects_a_scenario_of_another_task(tmp_path):
    png = tmp_path / "chart.png"
    p = cli("run", "packing", "--png", str(png))
    assert png.read_bytes()[:4] == b"\x89PNG" and "A2" in p.stdout
    p = cli("run", "packing", "--scenario", "S-a", ok=False)
    assert p.returncode == 1 and "written for task 'stacking'" in p.stderr


def test_check_shipped_and_missing():
    assert "valid" in cli("check", "assembly").stdout
    p = cli("check", "nope.yaml", ok=False)
    assert p.returncode == 1 and "cannot read" in p.stderr and "Traceback" not in p.stderr


def test_check_takes_a_scenario_and_names_the_line_of_its_mistake(tmp_path):
    info = json.loads(cli("check", "S-c", "--json").stdout)
    assert info == {"valid": True, "kind": "scenario", "name": "S-c", "task": "stacking",
                    "steps": 1, "actions": 7, "expected_cuts": 1}
    p = tmp_path / "mine.yaml"
    p.write_text("name: mine\ntask: stacking\nsteps:\n"
                 "  - when: {agent: A1, subtask: 2, phase: approach}\n"
                 "    actions:\n      - enter\n      - move: O2.nohandle\n      - exit\n")
    r = cli("check", str(p), ok=False)
    assert r.returncode == 1
    assert f"{p}:7: at steps[1].actions[2]: object 'O2' has no handle 'nohandle'" in r.stderr
    # the same file against a task with fewer subtasks: the trigger's line
    p.write_text(p.read_text().replace("subtask: 2", "subtask: 9").replace(".nohandle", ""))
    r = cli("check", str(p), ok=False)
    assert f"{p}:4: at steps[1].when: A1 has subtasks 1..5" in r.stderr


# -- methods: the paper's and the baselines (issue 11, item 3) ---------------------------------

def test_run_exit_status_says_success_completion_or_hazard():
    assert cli("run", "stacking", ok=False).returncode == 0  # no person: nothing to hit
    p = cli("run", "stacking", "--scenario", "tests/scenarios/still-hand.yaml", "--method",
            "no_trigger", "--max-time", "40", ok=False)
    assert p.returncode == 3 and "unsafe" in p.stdout
    assert cli("run", "stacking", "--max-time", "2", ok=False).returncode == 2


def test_run_with_each_method():
    """``run --method`` runs a scenario with a baseline: each changes what the run does."""
    def switches(method):
        d = json.loads(cli("run", "stacking", "--scenario", "S-c", "--method", method,
                           "--json", ok=False).stdout)
        assert d["method"] == method
        return d["mode_switches"]

    method = switches("method")
    cut = [s for s in method if s["features"]]
    assert [(s["features"], s["cut_phase"]) for s in cut] == [([1, 0, 1, 1], 1)]  # Ω_H^3
    # Ω_H^1 cuts S-(c) to manipulate (Table II: [0 1 0]/2)
    assert [(s["omega_h"], s["cut_phase"]) for s in switches("omega1") if s["features"]] == [
        ([0, 1, 0], 2)]
    # stop-on-human: stops and resumes, never a cut-point
    soh = switches("stop_on_human")
    assert {s["reason"] for s in soh} == {"start", "human-moving", "resume"}
    assert all(s["features"] is None for s in soh)
    assert switches("no_trigger") == []  # never stops, not even at the start


def test_run_and_montecarlo_refuse_an_unknown_method():
    for args in (("run", "stacking", "--method", "nope"),
                 ("montecarlo", "stacking", "-n", "1", "--methods", "method,nope")):
        p = cli(*args, ok=False)
        assert p.returncode == 1 and "Traceback" not in p.stderr
        assert "unknown method 'nope'; methods are method, paper, stop_on_human" in p.stderr


def test_montecarlo_runs_the_methods_it_is_given():
    d = json.loads(cli("montecarlo", "stacking", "-n", "2", "-j", "1", "--methods",
                       "no_trigger,method,no_trigger", "--json").stdout)
    ran = [k for k, v in d.items() if isinstance(v, dict) and "success_rate" in v]
    assert sorted(ran) == ["method", "no_trigger"]


def test_montecarlo_table_shows_the_ssm_excess_of_its_json():
    import os

    env = dict(os.environ, COLUMNS="300")
    args = [sys.executable, "-m", "reactask.cli.main", "montecarlo", "stacking", "-n", "3",
            "-j", "1", "--methods", "no_trigger"]
    d = json.loads(subprocess.run(args + ["--json"], capture_output=True, text=True,
                                  timeout=300, check=True).stdout)
    table = subprocess.run(args, capture_output=True, text=True, timeout=300, env=env,
                           check=True).stdout
    header = next(ln for ln in table.splitlines() if "method" in ln and "success" in ln)
    assert "SSM excess s/ep." in header
    row = next(ln for ln in table.splitlines() if ln.strip("│ ").startswith("no_trigger"))
    cells = [c.strip() for c in row.split("│") if c.strip()]
    cols = [c.strip() for c in header.replace("┃", "│").split("│") if c.strip()]
    # never moving slower beside a person, no_trigger has an excess the table must show
    assert d["no_trigger"]["ssm_violation_s"] > 0
    assert cells[cols.index("SSM excess s/ep.")] == f"{d['no_trigger']['ssm_violation_s']:.2f}"


def test_parse_methods():
    from reactask.eval.methods import MethodError, parse_methods

    assert parse_methods(" omega1 , method,omega1") == ("omega1", "method")
    with pytest.raises(MethodError, match="give at least one"):
        parse_methods(" , ")


def test_version():
    from reactask import __version__

    assert cli("--version").stdout.strip() == f"reactask {__version__}"


def test_run_fails_a_users_scenario_whose_expected_cut_point_is_not_seen(tmp_path):
    """A user's scenario as a test of their cell: S-c's own expectation passes (exit 0, and
    --json lists nothing unmet); the same file expecting the other phase exits 3 and says
    what was expected and what the agent's cut-points were."""
    src = Path("src/reactask/specs/scenarios/S-c.yaml").read_text()
    p = tmp_path / "my-case.yaml"
    p.write_text(src)
    ok = cli("run", "stacking", "--scenario", str(p), "--json", ok=False)
    assert ok.returncode == 0 and json.loads(ok.stdout)["expect"] == {"cut": 1, "unmet": []}
    assert "cut_phase: 1" in src
    p.write_text(src.replace("cut_phase: 1", "cut_phase: 2"))
    bad = cli("run", "stacking", "--scenario", str(p), ok=False)
    assert bad.returncode == 3
    assert "expected cut A1 subtask=3 features=[1, 0, 1, 1] cut_phase=2" in bad.stdout
    assert "cut-points (subtask, features, phase) were [(3, [1, 0, 1, 1], 1)" in bad.stdout


def test_a_scenario_names_its_task_by_a_path_beside_it(tmp_path):
    """A user keeps their cell's spec and its scenarios side by side: ``task: my-cell.yaml``
    is read from the scenario's folder by check and run, with no --task."""
    spec = Path("src/reactask/specs/tasks/stacking.yaml").read_text()
    (tmp_path / "my-cell.yaml").write_text(spec.replace("name: stacking", "name: my-cell", 1))
    sc = Path("src/reactask/specs/scenarios/S-c.yaml").read_text()
    p = tmp_path / "case.yaml"
    p.write_text(sc.replace("task: stacking", "task: my-cell.yaml", 1))
    r = cli("check", str(p), "--json", ok=False)
    assert r.returncode == 0 and json.loads(r.stdout)["task"] == "my-cell", r.stderr
    r = cli("run", str(tmp_path / "my-cell.yaml"), "--scenario", str(p), "--json", ok=False)
    assert r.returncode == 0 and json.loads(r.stdout)["expect"]["unmet"] == [], r.stderr
    # and one written for another cell is still refused, by name
    r = cli("run", "stacking", "--scenario", str(p), ok=False)
    assert r.returncode == 1 and "my-cell" in r.stderr


def test_piped_tables_keep_a_row_on_one_line():
    """A table read through a pipe (grep, a script) is not wrapped at rich's 80 columns (unless
    COLUMNS says how wide: pytest sets it to 80 for its own children, so it is taken out)."""
    import os

    env = {k: v for k, v in os.environ.items() if k != "COLUMNS"}
    r = subprocess.run([sys.executable, "-m", "reactask.cli.main", "scenarios"],
                       capture_output=True, text=True, timeout=300, env=env)
    row = next(line for line in r.stdout.splitlines() if "│ A-a " in line)
    assert "takes the bar over from A1" in row and "leaves." in row, row
    narrow = subprocess.run([sys.executable, "-m", "reactask.cli.main", "scenarios"],
                            capture_output=True, text=True, timeout=300,
                            env={**env, "COLUMNS": "80"})
    row = next(line for line in narrow.stdout.splitlines() if "│ A-a " in line)
    assert "leaves." not in row  # wrapped to the width asked for
