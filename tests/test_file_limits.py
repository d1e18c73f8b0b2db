"""Hostile or broken files: an alias bomb, a cyclic alias, deep nesting, a huge file, a fifo, a
400-digit number, an expression nested 970 deep. Each is refused with one located SpecError
(``file:line: reason``) in well under a second, never a traceback, a hang or gigabytes.

Each test is built so that it fails if its limit is removed: the file is one that loads (or
hangs, or crashes) without the limit, and the test asserts the limit's own message.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from reactask.core import SpecError
from reactask.core.expr import MAX_LENGTH, MAX_NESTING, ExprError, parse
from reactask.specs.loader import MAX_BYTES, MAX_DEPTH, MAX_VALUES, load_task, read_document
from reactask.specs.scenario import load_scenario

FAST = 2.0  # s: "within a second", loosely, on a loaded 2-core machine

TASK = """\
name: tiny
objects:
  O1: {position: [0.0, 0.1, 0.02]}
robots:
  A1:
    home: [0.0, -0.1, 0.3]
    subtasks:
      - {object: O1, target: [0.1, 0.1, 0.02], leave: {until: "at_home(A1.1)"}}
"""

SCENARIO = """\
name: mine
task: stacking
steps:
  - when: {time: 0.5}
    actions: [enter, {move: O1}, exit]
"""


def bomb(levels: int, indent: str = "") -> str:
    """A "billion laughs": each line an anchor of nine aliases to the line above."""
    names = "abcdefghij"
    out = [f"{indent}a: &a [x, x, x, x, x, x, x, x, x]\n"]
    for i in range(1, levels):
        out.append(f"{indent}{names[i]}: &{names[i]} [" + ", ".join([f"*{names[i - 1]}"] * 9)
                   + "]\n")
    return "".join(out)


def write(tmp_path: Path, name: str, text: str) -> Path:
    p = tmp_path / f"{name}.yaml"
    p.write_text(text, encoding="utf-8")
    return p


def line_of(text: str, snippet: str) -> int:
    """1-based line of the (unique) snippet in text."""
    assert text.count(snippet) == 1, snippet
    return text[: text.index(snippet)].count("\n") + 1


def refused(load, path: Path) -> SpecError:
    """The SpecError of ``load(path)``, which must come fast and be one line."""
    t = time.monotonic()
    with pytest.raises(SpecError) as e:
        load(path)
    took = time.monotonic() - t
    assert took < FAST, f"{took:.2f} s"
    assert "\n" not in str(e.value)
    return e.value


def refused_without_hanging(load, path: Path) -> SpecError:
    """Like :func:`refused`, for a file that may block the reader: a hang fails the test."""
    result: list[BaseException | None] = []

    def run() -> None:
        try:
            load(path)
            result.append(None)
        except BaseException as e:  # noqa: BLE001 - handed to the test
            result.append(e)

    t = threading.Thread(target=run, daemon=True)
    t.start()
    t.join(FAST)
    if t.is_alive():  # blocked opening the fifo: give it a writer, so that the thread ends
        os.close(os.open(path, os.O_WRONLY | os.O_NONBLOCK))
        t.join(FAST)
        pytest.fail(f"loading {path.name} hung")
    assert isinstance(result[0], SpecError), result
    return result[0]


# --------------------------------------------------------------------------------------------
# The base files load
# --------------------------------------------------------------------------------------------


def test_the_base_files_load(tmp_path):
    assert load_task(write(tmp_path, "task", TASK)).name == "tiny"
    assert load_scenario(write(tmp_path, "sc", SCENARIO)).name == "mine"


# --------------------------------------------------------------------------------------------
# 1. Alias bomb
# --------------------------------------------------------------------------------------------


def test_alias_bomb_is_refused_by_the_value_limit(tmp_path):
    # Six levels expand to 9^6 = 531 441 values: loadable (slowly) without the limit, so it is
    # the limit, not memory, that refuses it. About 8 300 values come before 'e', whose first
    # alias (to 'd', 7 381 values) goes past 10 000.
    assert MAX_VALUES == 10_000
    text = TASK + "workspace:\n" + bomb(6, "  ")
    p = write(tmp_path, "bomb", text)
    err = refused(load_task, p)
    line = line_of(text, "  e: &e")
    assert str(err) == (f"{p}:{line}: at workspace.e[1]: more than {MAX_VALUES} values "
                        "(YAML aliases expand too far)")


def test_alias_line_is_where_the_alias_is_written(tmp_path):
    # A block list of aliases: the error is on the alias's line, not the anchor's.
    text = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "b:\n" + "  - *a\n" * (MAX_VALUES // 10)
    p = write(tmp_path, "aliaslines", text)
    err = refused(load_task, p)
    assert err.path == f"b[{MAX_VALUES // 10 - 1}]"
    assert err.line == 2 + MAX_VALUES // 10 - 1, str(err)


def test_scenario_alias_bomb(tmp_path):
    # (the nine-level one, 9^9 values, is in the CLI tests, in a process with a memory limit)
    text = SCENARIO + "expect:\n  cut:\n" + bomb(6, "    ")
    p = write(tmp_path, "sbomb", text)
    err = refused(load_scenario, p)
    assert str(err) == (f"{p}:{line_of(text, 'e: &e')}: at expect.cut.e[1]: more than "
                        f"{MAX_VALUES} values (YAML aliases expand too far)")


def test_a_file_of_many_values_is_refused_while_it_is_read(tmp_path):
    # Without aliases: PyYAML would take 10 s to compose the 1 MiB list this once was.
    text = TASK + "workspace: {many: [" + ", ".join(["1"] * (MAX_VALUES + 10)) + "]}\n"
    p = write(tmp_path, "many", text)
    err = refused(load_task, p)
    assert str(err) == f"{p}:{line_of(text, 'workspace:')}: more than {MAX_VALUES} values"


# --------------------------------------------------------------------------------------------
# 2. An alias inside its own anchor
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("loop, path", [("&a [*a]", "workspace.loop[1]"),
                                        ("&a {again: *a}", "workspace.loop.again"),
                                        ("&a [1, [2, *a]]", "workspace.loop[2][2]")])
def test_self_referencing_alias(tmp_path, loop, path):
    text = TASK + f"workspace:\n  loop: {loop}\n"
    p = write(tmp_path, "cycle", text)
    err = refused(load_task, p)
    assert str(err) == f"{p}:{line_of(text, 'loop:')}: at {path}: an alias refers to itself"


# --------------------------------------------------------------------------------------------
# 3. Nesting
# --------------------------------------------------------------------------------------------


def test_nesting_limit_is_exact(tmp_path):
    # The root mapping is the first level.
    ok = write(tmp_path, "deep64", "x: " + "[" * (MAX_DEPTH - 1) + "]" * (MAX_DEPTH - 1) + "\n")
    data, _ = read_document(ok, "")
    assert "x" in data
    bad = write(tmp_path, "deep65", "x: " + "[" * MAX_DEPTH + "]" * MAX_DEPTH + "\n")
    assert str(refused(lambda f: read_document(f, ""), bad)) == \
        f"{bad}:1: nested deeper than {MAX_DEPTH} levels"


def test_ten_thousand_brackets_are_not_a_recursion_error(tmp_path):
    text = TASK + "workspace: {deep: " + "[" * 10_000 + "]" * 10_000 + "}\n"
    p = write(tmp_path, "brackets", text)
    err = refused(load_task, p)
    assert str(err) == f"{p}:{line_of(text, 'workspace:')}: nested deeper than {MAX_DEPTH} levels"


def test_block_nesting(tmp_path):
    text = TASK + "workspace:\n" + "".join("  " * (i + 1) + f"k{i}:\n" for i in range(100)) \
        + "  " * 101 + "end\n"
    p = write(tmp_path, "blockdeep", text)
    err = refused(load_task, p)
    # the root is level 1, the value of workspace level 2: level 65 is the mapping of k63
    assert str(err) == f"{p}:{line_of(text, ' k63:')}: nested deeper than {MAX_DEPTH} levels"


def test_nesting_made_by_aliases(tmp_path):
    # Each anchor nests 40 deep, within the limit as written; expanded, it is 80 deep.
    inner = "[" * 40 + "1" + "]" * 40
    outer = "[" * 40 + "*a" + "]" * 40
    text = TASK + f"workspace:\n  a: &a {inner}\n  b: {outer}\n"
    p = write(tmp_path, "aliasdeep", text)
    err = refused(load_task, p)
    # named by the alias that nests it so deep
    assert str(err) == (f"{p}:{line_of(text, '  b: ')}: at workspace.b" + "[1]" * 40
                        + f": nested deeper than {MAX_DEPTH} levels")


# --------------------------------------------------------------------------------------------
# 4. Size
# --------------------------------------------------------------------------------------------


def test_size_limit_is_exact(tmp_path):
    # A valid task padded with a comment: it loads at the limit, and one byte more is refused.
    pad = MAX_BYTES - len(TASK.encode()) - 2
    ok = write(tmp_path, "atlimit", TASK + "#" + "x" * pad + "\n")
    assert ok.stat().st_size == MAX_BYTES
    assert load_task(ok).name == "tiny"
    bad = write(tmp_path, "overlimit", TASK + "#" + "x" * (pad + 1) + "\n")
    assert str(refused(load_task, bad)) == \
        f"{bad}: file of {MAX_BYTES + 1} bytes is larger than the {MAX_BYTES >> 10} KiB limit"


@pytest.mark.parametrize("load", [load_task, load_scenario], ids=["task", "scenario"])
def test_ten_megabytes_are_refused_before_parsing(tmp_path, load):
    p = tmp_path / "huge.yaml"
    base = TASK if load is load_task else SCENARIO
    p.write_text(base + "workspace: [" + "1, " * 3_500_000 + "1]\n")
    size = p.stat().st_size
    assert str(refused(load, p)) == \
        f"{p}: file of {size} bytes is larger than the {MAX_BYTES >> 10} KiB limit"


# --------------------------------------------------------------------------------------------
# 5. Regular files only
# --------------------------------------------------------------------------------------------

needs_fifo = pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no fifos here")


@needs_fifo
@pytest.mark.parametrize("load", [load_task, load_scenario], ids=["task", "scenario"])
def test_fifo_is_refused_without_hanging(tmp_path, load):
    p = tmp_path / "pipe.yaml"
    os.mkfifo(p)
    assert str(refused_without_hanging(load, p)) == f"{p}: not a regular file"


def test_directory_is_refused(tmp_path):
    p = tmp_path / "dir.yaml"
    p.mkdir()
    assert str(refused(load_task, p)) == f"{p}: not a regular file"


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="no /dev/zero")
def test_endless_device_is_refused():
    assert str(refused(load_task, Path("/dev/zero"))) == "/dev/zero: not a regular file"


def test_missing_file_still_cannot_be_read(tmp_path):
    p = tmp_path / "nope.yaml"
    assert str(refused(load_task, p)) == f"{p}: cannot read the file: No such file or directory"


# --------------------------------------------------------------------------------------------
# 6. Numbers
# --------------------------------------------------------------------------------------------

BIG = "1" + "0" * 400


@pytest.mark.parametrize("old, new, path", [
    ("name: tiny\n", f"name: tiny\ntolerances: {{engage: {BIG}}}\n", "tolerances.engage"),
    ("position: [0.0, 0.1", f"position: [{BIG}, 0.1", "objects.O1.position[1]"),
    ("home: [0.0, -0.1, 0.3]", f"home: [0.0, -{BIG}, 0.3]", "robots.A1.home[2]"),
    ("home: [0.0, -0.1, 0.3]", f"home: [0.0, 0x{'f' * 300}, 0.3]", "robots.A1.home[2]"),
    # past Python's 4300-digit limit of int(), a ValueError rather than an OverflowError
    ("home: [0.0, -0.1, 0.3]", f"home: [0.0, 1{'0' * 5000}, 0.3]", "robots.A1.home[2]"),
], ids=["tolerance", "position", "negative", "hex", "5000-digits"])
def test_number_out_of_range(tmp_path, old, new, path):
    assert TASK.count(old) == 1
    text = TASK.replace(old, new)
    p = write(tmp_path, "bignum", text)
    err = refused(load_task, p)
    assert str(err) == f"{p}:{line_of(text, new.splitlines()[-1])}: at {path}: number out of range"


@pytest.mark.parametrize("value, message", [
    ("!!bool maybe", "cannot read 'maybe' as bool"),
    ("2024-13-01", "cannot read '2024-13-01' as timestamp: month must be in 1..12"),
])
def test_scalar_that_yaml_cannot_construct(tmp_path, value, message):
    p = write(tmp_path, "scalar", TASK + f"workspace: {{x: {value}}}\n")
    assert str(refused(load_task, p)) == f"{p}:9: at workspace.x: {message}"


@pytest.mark.parametrize("key", ["[1, 2]", "[*d, *d]", "{a: 1}"])
def test_key_that_is_a_list_is_never_built(tmp_path, key):
    # named for what it is (it was "got []"), and an alias bomb there is never expanded
    p = write(tmp_path, "listkey", bomb(4) + f"? {key}\n: 1\n")
    got = "a mapping" if key.startswith("{") else "a list"
    assert str(refused(load_task, p)) == f"{p}:5: keys must be names, got {got}"


def test_scenario_number_out_of_range(tmp_path):
    text = SCENARIO.replace("{move: O1}", f"{{move: O1, speed: {BIG}}}")
    p = write(tmp_path, "sbig", text)
    assert str(refused(load_scenario, p)) == \
        f"{p}:5: at steps[1].actions[2].speed: number out of range"


@pytest.mark.parametrize("old, new, line, path, got", [
    ("{move: O1}", "{move: O1, speed: fast}", 5, "steps[1].actions[2].speed", "'fast'"),
    ("{move: O1}", "{move: O1, speed: [1]}", 5, "steps[1].actions[2].speed", "[1]"),
    ("task: stacking\n", "task: stacking\nspeed: .nan\n", 3, "speed", "nan"),
    ("task: stacking\n", "task: stacking\nspeed: 0\n", 3, "speed", "0"),
], ids=["word", "list", "nan", "zero"])
def test_scenario_speed_must_be_a_number(tmp_path, old, new, line, path, got):
    # float() of these was a traceback (or a hand that never arrives)
    p = write(tmp_path, "speed", SCENARIO.replace(old, new))
    assert str(refused(load_scenario, p)) == \
        f"{p}:{line}: at {path}: expected a speed in m/s (a number > 0), got {got}"


@pytest.mark.parametrize("action", ["{wait: .inf}", "{move: [0.0, .nan, 0.1]}",
                                    "{move: [0.0, a, 0.1]}"])
def test_scenario_wait_and_point_must_be_finite_numbers(tmp_path, action):
    p = write(tmp_path, "finite", SCENARIO.replace("{move: O1}", action))
    err = refused(load_scenario, p)
    assert err.line == 5 and err.path.startswith("steps[1].actions[2]."), str(err)


# --------------------------------------------------------------------------------------------
# 7. Expressions
# --------------------------------------------------------------------------------------------


def _with_until(expr: str) -> str:
    return TASK.replace('"at_home(A1.1)"', f'"{expr}"')


def test_expression_nesting_limit_is_exact(tmp_path):
    ok = "not " * MAX_NESTING + "at_home(A1.1)"
    assert load_task(write(tmp_path, "ok", _with_until(ok))).name == "tiny"


@pytest.mark.parametrize("expr, column", [
    ("not " * (MAX_NESTING + 1) + "at_home(A1.1)", 4 * MAX_NESTING + 1),
    ("(" * (MAX_NESTING + 1) + "at_home(A1.1)" + ")" * (MAX_NESTING + 1), MAX_NESTING + 1),
    ("not (" * 17 + "at_home(A1.1)" + ")" * 17, 5 * 16 + 1),  # level 33: the 17th 'not'
], ids=["not", "parentheses", "both"])
def test_expression_nesting_limit(tmp_path, expr, column):
    p = write(tmp_path, "deepexpr", _with_until(expr))
    err = refused(load_task, p)
    assert str(err).startswith(f"{p}:8: at robots.A1.subtasks[1].leave.until: bad expression ")
    assert str(err).endswith(f" at column {column}: nested deeper than {MAX_NESTING} levels of "
                             "not and parentheses"), str(err)[-200:]


@pytest.mark.parametrize("expr", ["not " * 970 + "at_home(A1.1)",
                                  "(" * 970 + "at_home(A1.1)" + ")" * 970],
                         ids=["970-not", "970-parentheses"])
def test_expression_nested_970_deep_is_not_a_recursion_error(tmp_path, expr):
    p = write(tmp_path, "deepexpr", _with_until(expr))
    err = refused(load_task, p)
    assert str(err).startswith(f"{p}:8: at robots.A1.subtasks[1].leave.until: bad expression ")
    assert re.search(r"at column \d+: (nested deeper than|longer than)", str(err))


def test_expression_length_limit(tmp_path):
    expr = " or ".join(["at_home(A1.1)"] * 200)  # valid, and 3 400 characters
    assert len(expr) > MAX_LENGTH
    p = write(tmp_path, "longexpr", _with_until(expr))
    err = refused(load_task, p)
    assert str(err).startswith(f"{p}:8: at robots.A1.subtasks[1].leave.until: bad expression ")
    assert str(err).endswith(f" at column {MAX_LENGTH + 1}: longer than {MAX_LENGTH} characters")
    fits = " or ".join(["at_home(A1.1)"] * 100)
    assert len(fits) <= MAX_LENGTH and parse(fits)


def test_expression_limits_in_the_parser():
    with pytest.raises(ExprError) as e:
        parse("a(x) and " + "not " * (MAX_NESTING + 1) + "a(x)")
    assert e.value.column == len("a(x) and " + "not " * MAX_NESTING)
    parse("not (a(x)) and " * 100 + "a(x)")  # many levels one after another are not deep
    with pytest.raises(ExprError) as e:
        parse("a(x)" + " " * MAX_LENGTH)
    assert e.value.column == MAX_LENGTH


# --------------------------------------------------------------------------------------------
# CLI: reactask check FILE
# --------------------------------------------------------------------------------------------


def _cli(*args: str, memory: int | None = None) -> subprocess.CompletedProcess:
    env = dict(os.environ, COLUMNS="400", NO_COLOR="1")

    def limit() -> None:  # a regressed alias bomb fails with a MemoryError, not the machine
        import resource

        resource.setrlimit(resource.RLIMIT_AS, (memory, memory))

    # the timeout is the "no hang": a fifo read would block forever
    return subprocess.run([sys.executable, "-m", "reactask.cli.main", *args],
                          capture_output=True, text=True, env=env, timeout=60,
                          preexec_fn=limit if memory and sys.platform == "linux" else None)


def _one_error_line(r: subprocess.CompletedProcess, prefix: str) -> str:
    assert r.returncode == 1, r
    assert "Traceback" not in r.stderr + r.stdout, r.stderr[-2000:]
    assert r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr[:2000]
    assert lines[0].startswith(f"error: {prefix}"), lines[0]
    return lines[0]


def test_cli_check_alias_bomb(tmp_path):
    text = bomb(9)
    p = write(tmp_path, "laughs", text)
    line = _one_error_line(_cli("check", str(p), memory=1 << 30), f"{p}:{line_of(text, 'e: &e')}: ")
    assert line.endswith("(YAML aliases expand too far)")


def test_cli_check_scenario_alias_bomb(tmp_path):
    text = SCENARIO + "expect:\n  cut:\n" + bomb(9, "    ")
    p = write(tmp_path, "sbomb", text)
    line = _one_error_line(_cli("check", str(p), memory=1 << 30), f"{p}:{line_of(text, 'e: &e')}: ")
    assert line.endswith("(YAML aliases expand too far)")


@needs_fifo
def test_cli_check_fifo(tmp_path):
    p = tmp_path / "pipe.yaml"
    os.mkfifo(p)
    assert _one_error_line(_cli("check", str(p)), "") == f"error: {p}: not a regular file"


def test_cli_check_400_digit_number(tmp_path):
    text = TASK.replace("home: [0.0, -0.1, 0.3]", f"home: [0.0, {BIG}, 0.3]")
    p = write(tmp_path, "bignum", text)
    assert _one_error_line(_cli("check", str(p)), "") == \
        f"error: {p}:{line_of(text, 'home:')}: at robots.A1.home[2]: number out of range"


@pytest.mark.parametrize("kind", ["task", "scenario"])
def test_cli_check_deep_nesting(tmp_path, kind):
    # `check` first peeks at the file to tell a scenario from a task: the peek has the limits too
    text = (TASK if kind == "task" else SCENARIO) + "workspace: " + "[" * 10_000 + "\n"
    p = write(tmp_path, "deep", text)
    assert _one_error_line(_cli("check", str(p)), "") == \
        f"error: {p}:{line_of(text, 'workspace:')}: nested deeper than {MAX_DEPTH} levels"


def test_cli_check_huge_file(tmp_path):
    p = tmp_path / "huge.yaml"
    p.write_text(SCENARIO + "#" + "x" * MAX_BYTES + "\n")
    assert _one_error_line(_cli("check", str(p)), "") == \
        f"error: {p}: file of {p.stat().st_size} bytes is larger than the " \
        f"{MAX_BYTES >> 10} KiB limit"
