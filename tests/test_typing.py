"""The typed layers stay typed: mypy finds nothing in the core, the spec layer and the static
analysis (`make check` runs the same; this keeps CI honest about it)."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TYPED = ["src/reactask/core", "src/reactask/specs", "src/reactask/analysis"]


def test_mypy_is_clean_on_the_typed_layers(tmp_path):
    if shutil.which("mypy", path=str(Path(sys.executable).parent)) is None:
        pytest.skip("mypy is not installed (the test extra)")
    p = subprocess.run([sys.executable, "-m", "mypy", "--cache-dir", str(tmp_path / "cache"),
                        *TYPED], capture_output=True, text=True, cwd=ROOT)
    assert p.returncode == 0, p.stdout[-4000:]


def test_the_package_says_it_is_typed():
    assert (ROOT / "src" / "reactask" / "py.typed").is_file()
    assert '"py.typed"' in (ROOT / "pyproject.toml").read_text()
