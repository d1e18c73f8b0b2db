"""Each extra works alone: a fresh virtual environment with only ``reactask[sim]`` (no viz, no
deploy, no test tools) runs the MuJoCo world and renders frames (issue 13)."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_the_sim_extra_alone_renders_frames(tmp_path):
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = str(venv / "bin" / "python")
    pip = subprocess.run([py, "-m", "pip", "install", "--quiet", "--disable-pip-version-check",
                          f"{ROOT}[sim]"], capture_output=True, text=True)
    assert pip.returncode == 0, pip.stderr[-2000:]
    # only what [sim] asks for: the plotting, deploy and test extras are absent
    absent = subprocess.run([py, "-c", "import importlib.util as u; print([m for m in "
                             "('matplotlib', 'zenoh', 'mcap', 'pytest', 'py_trees') "
                             "if u.find_spec(m)])"], capture_output=True, text=True, check=True)
    assert absent.stdout.strip() == "[]"
    frames = tmp_path / "frames"
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH",)}
    env.setdefault("MUJOCO_GL", "egl")
    run = subprocess.run([str(venv / "bin" / "reactask"), "run", "stacking", "--world", "mujoco",
                          "--frames", str(frames), "--fps", "5", "--size", "160x120",
                          "--max-time", "1.0", "--json"],
                         capture_output=True, text=True, env=env, cwd=tmp_path)
    # 1 s of a 20 s task: not completed (exit 2), but rendered, and no traceback
    assert run.returncode == 2, run.stderr[-2000:]
    assert "Traceback" not in run.stderr
    pngs = sorted(frames.glob("frame_*.png"))
    assert len(pngs) >= 5
    assert all(p.stat().st_size > 1000 and p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
               for p in pngs)
