"""Monte-Carlo campaigns with a resumable store, inline and on Ray (issue 14, item 5).

Kinematic world, stacking, 8 episodes of seed 2 with the method and ssm: the whole module runs
in well under two minutes on the 2-core VM, Ray's start included.
"""

import fcntl
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("pyarrow")  # the store; Ray only where a test says so

from reactask.eval import montecarlo as mc
from reactask.eval.campaign import (
    LOCK,
    MANIFEST,
    ROW_COLUMNS,
    ROWS,
    CampaignError,
    _rows_of,
    _write_episode,
    load_manifest,
    load_records,
    load_result,
    load_rows,
    run_campaign,
    stored_episodes,
)
from reactask.specs import task_path

TASK, SEED, EPISODES, METHODS = "stacking", 2, 8, ("method", "ssm")
MC_KEYS = {"task", "episodes", "seed", "world", "interventions", "failures"}
METHOD_KEYS = {"success_rate", "success_ci95", "successes", "completed_rate",
               "completed_ci95", "unsafe_contacts", "episodes_with_unsafe_contact",
               "midair_releases", "tugs", "order_violations", "contacts", "min_separation_p05",
               "ssm_violation_s", "mean_idle_s", "mean_idle_ci95", "mean_cycle_s",
               "mean_cycle_ci95", "stuck", "toppled", "dropped", "by_kind",
               "by_kind_completed"}


def campaign(out, episodes=EPISODES, **kw):
    kw.setdefault("methods", METHODS)
    kw.setdefault("workers", 1)
    return run_campaign(TASK, episodes, kw.pop("seed", SEED), out, **kw)


def without_store(result):
    return {k: v for k, v in result.items() if k != "store"}


def cli(*args, timeout=180):
    return subprocess.run([sys.executable, "-m", "reactask.cli.main", *args],
                          capture_output=True, text=True, timeout=timeout, check=False)


@pytest.fixture(scope="module")
def reference():
    """What `montecarlo` gives for the campaign's arguments."""
    return mc.montecarlo(TASK, EPISODES, SEED, workers=1, methods=METHODS)


@pytest.fixture(scope="module")
def full(tmp_path_factory):
    """The store of an uninterrupted inline campaign."""
    out = tmp_path_factory.mktemp("full") / "store"
    run = campaign(out)
    assert run.ran == tuple(range(EPISODES)) and run.backend == "inline"
    return out


# -- the store -------------------------------------------------------------------------------


def test_the_stored_rows_give_montecarlos_result(full, reference):
    m, records = load_records(full)
    assert [r["episode"] for r in records] == list(range(EPISODES))
    assert records[:3] == [mc.run_one(TASK, e, SEED, "kinematic", METHODS, 120.0)
                           for e in range(3)]
    assert mc.summarize(records, METHODS) == {k: reference[k] for k in METHODS}
    got = load_result(full)
    assert without_store(got) == reference  # summary, interventions and failures alike
    assert got["store"]["episodes_stored"] == got["store"]["episodes_requested"] == EPISODES
    assert (m.task_name, m.seed, m.world, m.methods, m.episodes) == (
        "stacking", SEED, "kinematic", METHODS, EPISODES)


def test_one_row_per_episode_and_method_with_the_metrics(full):
    rows = load_rows(full)
    assert len(rows) == EPISODES * len(METHODS)
    assert [(r["episode"], r["method"]) for r in rows] == [
        (e, m) for e in range(EPISODES) for m in METHODS]
    for r in rows:
        assert tuple(r) == ROW_COLUMNS
        metrics = json.loads(r["metrics_json"])
        for k in ("unsafe_contacts", "midair_releases", "tugs", "order_violations",
                  "min_separation", "ssm_violation_time", "cycle_time", "stuck",
                  "toppled_objects", "dropped_objects", "success", "completed"):
            assert r[k] == metrics[k], k
        assert r["idle_time"] == pytest.approx(sum(metrics["idle_time"].values()))
        scenario = json.loads(r["scenario_json"])
        assert scenario["name"] == f"mc-{SEED}-{r['episode']}-{r['kind']}"
        assert (r["failure"] == "") == r["success"]
    files = sorted(p.name for p in (full / ROWS).iterdir())
    assert files == [f"episode-{e:06d}.parquet" for e in range(EPISODES)]


def test_a_record_comes_back_exactly_as_run_one_gave_it(tmp_path):
    """Nested metrics, None, unicode, a hazard list: the JSON columns carry them unchanged."""
    out = tmp_path / "s"
    campaign(out, episodes=1)
    rec = {"episode": 5, "kind": "hand_over",
           "scenario": {"name": "mc-2-5-hand_over", "description": "hands O2 — at 0.4 s",
                        "steps": [{"when": {"time": 1.5}, "actions": ["enter", {"move": [
                            0.1, -0.25, 0.3]}]}]},
           "methods": {name: {"success": False, "completed": i == 0,
                              "failure": "completed, but 1 unsafe contacts",
                              "metrics": {"success": False, "completed": i == 0,
                                          "unsafe_contacts": 1, "midair_releases": 0, "tugs": 2,
                                          "order_violations": 0, "human_robot_contacts": 3,
                                          "min_separation": -0.0358, "ssm_violation_time": 1.46,
                                          "peak_contact_force": {"hand": {"force_n": 100.4}},
                                          "dropped_objects": 0, "toppled_objects": 1,
                                          "stuck": False, "cycle_time": None,
                                          "idle_time": {"A1": 5.8, "A2": 0.1}},
                              "hazards": [{"kind": "contact", "time": 9.72, "unsafe": True,
                                           "reason": "A1's wrist touched H's hand"}]}
                       for i, name in enumerate(METHODS)}}
    _write_episode(out, rec, METHODS)
    _, records = load_records(out)
    assert records[-1] == rec
    row = next(r for r in load_rows(out) if r["episode"] == 5)
    assert row["cycle_time"] is None and row["idle_time"] == pytest.approx(5.9)
    assert len(_rows_of(rec, METHODS)) == len(METHODS)


# -- kill and resume -------------------------------------------------------------------------


def test_a_stopped_campaign_resumes_only_the_missing_episodes(tmp_path, monkeypatch, full,
                                                             reference):
    out = tmp_path / "s"

    def stop_after_three(done, total):
        if done == 3:
            raise KeyboardInterrupt  # as Ctrl-C would, after the third episode is stored

    with pytest.raises(KeyboardInterrupt):
        campaign(out, progress=stop_after_three)
    assert stored_episodes(out) == {0, 1, 2}
    ran = []
    real = mc.run_one
    monkeypatch.setattr(mc, "run_one",
                        lambda task, e, *a, **k: ran.append(e) or real(task, e, *a, **k))
    calls = []
    run = campaign(out, progress=lambda d, n: calls.append((d, n)))
    assert ran == list(range(3, EPISODES)) == list(run.ran) and run.skipped == 3
    assert calls[0] == (3, EPISODES) and calls[-1] == (EPISODES, EPISODES)
    assert without_store(load_result(out)) == reference
    assert load_rows(out) == load_rows(full)
    # and once everything is stored, nothing runs again
    ran.clear()
    assert campaign(out).ran == () and ran == []


def test_a_killed_cli_campaign_resumes_to_the_same_table(tmp_path, full, reference):
    """The issue's "done when": SIGKILL the command half-way, run it again, same table."""
    out = tmp_path / "killed"
    args = ["campaign", TASK, "--episodes", str(EPISODES), "--seed", str(SEED), "--methods",
            ",".join(METHODS), "--workers", "1", "--out", str(out)]
    with subprocess.Popen([sys.executable, "-m", "reactask.cli.main", *args],
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE) as p:
        deadline = time.monotonic() + 120
        while len(stored_episodes(out)) < 2 and p.poll() is None \
                and time.monotonic() < deadline:
            time.sleep(0.02)
        p.send_signal(signal.SIGKILL)
        _, stderr = p.communicate(timeout=30)
    assert p.returncode == -signal.SIGKILL, stderr.decode()
    killed_with = stored_episodes(out)
    assert 2 <= len(killed_with) < EPISODES
    resumed = cli(*args, "--json")
    assert resumed.returncode == 0, resumed.stderr
    r = json.loads(resumed.stdout)
    assert r["store"]["skipped"] == len(killed_with)
    assert r["store"]["ran"] == EPISODES - len(killed_with)
    assert without_store(r) == reference
    # the table the command prints, from the resumed store and from the uninterrupted one
    a, b = cli("campaign", "--out", str(out)), cli("campaign", "--out", str(full))
    assert a.returncode == b.returncode == 0, a.stderr + b.stderr
    assert a.stdout.splitlines()[:-1] == b.stdout.splitlines()[:-1]  # the last: the store
    assert "success rate by intervention kind" in a.stdout


def test_a_killed_write_leaves_no_row_and_is_redone(tmp_path, full):
    out = tmp_path / "s"
    shutil.copytree(full, out)
    (out / ROWS / "episode-000004.parquet").unlink()
    # what a kill during the write of episode 4 leaves: a half-written hidden temporary
    half = out / ROWS / ".episode-000004.parquet.tmp-12345"
    half.write_bytes((full / ROWS / "episode-000004.parquet").read_bytes()[:100])
    assert stored_episodes(out) == set(range(EPISODES)) - {4}
    assert len(load_rows(out)) == (EPISODES - 1) * len(METHODS)
    run = campaign(out)
    assert run.ran == (4,) and not half.exists()
    assert load_rows(out) == load_rows(full)


# -- Ray -------------------------------------------------------------------------------------


def test_ray_with_two_workers_gives_the_same_rows(tmp_path, full):
    pytest.importorskip("ray")
    out = tmp_path / "ray"
    run = campaign(out, workers=2)
    assert run.backend == "ray" and run.workers == 2
    assert sorted(run.ran) == list(range(EPISODES))

    def key(r):
        return r["episode"], r["method"]

    assert sorted(load_rows(out), key=key) == sorted(load_rows(full), key=key)
    assert load_result(out)["store"]["manifest"]["spec_sha256"] == \
        load_manifest(full).spec_sha256


def test_without_ray_the_message_says_what_to_install(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray now raises ImportError
    with pytest.raises(CampaignError, match=r"reactask\[campaign\].*--workers 1"):
        campaign(tmp_path / "s", episodes=2, workers=2)
    assert load_manifest(tmp_path / "s").episodes == 2 and not stored_episodes(tmp_path / "s")


# -- refusals --------------------------------------------------------------------------------


@pytest.fixture
def small(tmp_path):
    out = tmp_path / "small"
    campaign(out, episodes=2)
    return out


@pytest.mark.parametrize("change, message", [
    ({"seed": 3}, "seed 2 there, 3 asked"),
    ({"world": "mujoco"}, "world 'kinematic' there, 'mujoco' asked"),
    ({"methods": ("method", "paper")}, "methods method,ssm there, method,paper asked"),
    ({"max_time": 60.0}, "max_time 120.0 there, 60.0 asked"),
    ({"episodes": 1}, "episodes 2 there, 1 asked (a campaign may only grow)"),
])
def test_a_resume_with_other_parameters_is_refused(small, change, message):
    before = sorted(p.name for p in (small / ROWS).iterdir())
    with pytest.raises(CampaignError) as e:
        campaign(small, **{"episodes": 2, **change})
    assert message in str(e.value) and "another --out" in str(e.value)
    assert sorted(p.name for p in (small / ROWS).iterdir()) == before
    assert load_manifest(small).episodes == 2


def test_the_same_campaign_resumes_and_may_grow(small):
    assert campaign(small, episodes=2, methods=("ssm", "method")).ran == ()  # any order
    run = campaign(small, episodes=3)
    assert run.ran == (2,) and load_manifest(small).episodes == 3
    assert load_manifest(small).methods == METHODS


def test_a_changed_spec_is_refused_but_a_comment_is_not(tmp_path):
    spec = tmp_path / "stacking.yaml"
    text = task_path("stacking").read_text(encoding="utf-8")
    spec.write_text(text, encoding="utf-8")
    out = tmp_path / "s"
    run_campaign(str(spec), 1, SEED, out, methods=METHODS, workers=1)
    assert load_manifest(out).task == str(spec.resolve())
    spec.write_text("# a note on the cell\n" + text, encoding="utf-8")
    assert run_campaign(str(spec), 2, SEED, out, methods=METHODS, workers=1).ran == (1,)
    assert "speed: 0.3\n" in text
    spec.write_text(text.replace("speed: 0.3\n", "speed: 0.25\n"), encoding="utf-8")
    with pytest.raises(CampaignError, match=r"the spec of task 'stacking' changed since the "
                                            r"campaign .* began"):
        run_campaign(str(spec), 3, SEED, out, methods=METHODS, workers=1)
    assert stored_episodes(out) == {0, 1}


def test_a_store_is_never_written_into_something_else(tmp_path, small):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(CampaignError, match="is a file"):
        campaign(f, episodes=1)
    d = tmp_path / "notes"
    d.mkdir()
    (d / "mine.txt").write_text("x")
    with pytest.raises(CampaignError, match="other files and no campaign.json"):
        campaign(d, episodes=1)
    assert sorted(p.name for p in d.iterdir()) == ["mine.txt"]  # not even a lock file
    # one writer at a time: a second campaign on a store that is being written is refused
    fd = os.open(small / LOCK, os.O_RDWR)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        with pytest.raises(CampaignError, match="another campaign is writing"):
            campaign(small, episodes=3)
    finally:
        os.close(fd)
    assert campaign(small, episodes=3).ran == (2,)


def test_a_damaged_manifest_or_row_is_a_clear_error(tmp_path, small):
    bad = tmp_path / "bad"
    shutil.copytree(small, bad)
    (bad / ROWS / "episode-000001.parquet").write_bytes(b"not parquet")
    with pytest.raises(CampaignError, match="episode-000001.parquet: not a readable episode"):
        load_records(bad)
    (bad / MANIFEST).write_text("{}")
    with pytest.raises(CampaignError, match="not a reactask campaign manifest"):
        load_records(bad)


# -- the command -----------------------------------------------------------------------------


def test_cli_help_says_how_to_join_a_cluster():
    p = cli("campaign", "--help")
    assert p.returncode == 0, p.stderr
    text = " ".join(p.stdout.split())
    assert "ray start --head" in text and "--address HOST:6379" in text
    assert "reactask[campaign]" in text


def test_cli_json_is_montecarlos_plus_the_store(tmp_path):
    out = tmp_path / "s"
    p = cli("campaign", TASK, "--episodes", "3", "--seed", "1", "--methods", "method,ssm",
            "--workers", "1", "--out", str(out), "--json")
    assert p.returncode == 0, p.stderr
    r = json.loads(p.stdout)
    assert MC_KEYS | {"store"} <= set(r)
    assert METHOD_KEYS <= set(r["method"]) and METHOD_KEYS <= set(r["ssm"])
    assert without_store(r) == mc.montecarlo(TASK, 3, 1, workers=1, methods=METHODS)
    assert r["store"]["ran"] == 3 and r["store"]["backend"] == "inline"
    assert r["store"]["path"] == str(out)
    # the store alone: read back, nothing run
    again = cli("campaign", "--out", str(out), "--json")
    assert again.returncode == 0, again.stderr
    r2 = json.loads(again.stdout)
    assert r2["store"]["ran"] == 0 and without_store(r2) == without_store(r)


@pytest.mark.parametrize("args, message", [
    ((TASK,), "--out DIR is required"),
    ((TASK, "--out", "{file}"), "is a file"),
    ((TASK, "--out", "{dir}"), "other files and no campaign.json"),
    (("--out", "{empty}"), "give the TASK"),
    ((TASK, "--out", "{new}", "--episodes", "0"), "--episodes must be at least 1"),
    ((TASK, "--out", "{new}", "--methods", "nope"), "unknown method 'nope'"),
    ((TASK, "--out", "{store}", "--seed", "5", "--workers", "1"), "seed 1 there, 5 asked"),
])
def test_cli_errors_are_one_line_exit_1(tmp_path, args, message):
    (tmp_path / "file").write_text("x")
    (tmp_path / "dir").mkdir()
    (tmp_path / "dir" / "x.txt").write_text("x")
    (tmp_path / "empty").mkdir()
    if "{store}" in args:
        run_campaign(TASK, 1, 1, tmp_path / "store", methods=METHODS, workers=1)
    names = {k: str(tmp_path / k) for k in ("file", "dir", "empty", "new", "store")}
    p = cli("campaign", *[a.format(**names) for a in args])
    assert p.returncode == 1, (p.stdout, p.stderr)
    assert message in p.stderr and p.stderr.startswith("error:")
    assert "Traceback" not in p.stderr
    assert not Path(names["new"]).exists()


def test_cli_prints_montecarlos_table(full):
    mc_text = cli("montecarlo", TASK, "--episodes", str(EPISODES), "--seed", str(SEED),
                  "--methods", ",".join(METHODS), "--workers", "1")
    shown = cli("campaign", "--out", str(full))
    assert mc_text.returncode == shown.returncode == 0, mc_text.stderr + shown.stderr
    lines = shown.stdout.splitlines()
    assert lines[:-1] == mc_text.stdout.splitlines()
    assert lines[-1] == f"store {full}: {EPISODES} of {EPISODES} episodes; nothing to run"


def test_montecarlo_reads_a_campaigns_store(full):
    """`reactask montecarlo --store DIR` prints the table the same episodes give when run, and
    its JSON is the store's result; a store of another task is refused."""
    run = cli("montecarlo", TASK, "--episodes", str(EPISODES), "--seed", str(SEED),
              "--methods", ",".join(METHODS), "--workers", "1")
    read = cli("montecarlo", "--store", str(full))
    assert run.returncode == read.returncode == 0, run.stderr + read.stderr
    assert read.stdout == run.stdout
    d = json.loads(cli("montecarlo", TASK, "--store", str(full), "--json").stdout)
    assert d["episodes"] == EPISODES and d["store"]["episodes_stored"] == EPISODES
    other = cli("montecarlo", "packing", "--store", str(full))
    assert other.returncode == 1 and f"is a campaign of task {TASK!r}" in other.stderr
    assert "Traceback" not in other.stderr


def test_the_report_takes_a_tasks_comparison_from_a_store(tmp_path, full):
    """`reactask report --store DIR --episodes 0`: the Monte-Carlo section is the store's."""
    out = tmp_path / "rep"
    p = cli("report", "--out", str(out), "--task", TASK, "--cases", "S-a", "--episodes", "0",
            "--store", str(full), "--json")
    assert p.returncode == 0, p.stderr
    assert "montecarlo" not in json.loads(p.stdout)["missing"]
    page = (out / "index.html").read_text()
    assert "Monte-Carlo comparison: not available" not in page
    bad = cli("report", "--out", str(out), "--task", "packing", "--cases", "P-a",
              "--episodes", "0", "--store", str(full))
    assert bad.returncode == 1 and "which this report is not on" in bad.stderr
