"""Headless rendering of MuJoCo episodes: PNG frames, an H.264 MP4, and the CLI's options."""

import os
import re
import subprocess
import sys

import pytest
from typer.testing import CliRunner

from reactask.cli.main import app


def _plain(text: str) -> str:
    """Rich's error panel without its box, on one line."""
    return " ".join(re.sub(r"[│╭╮╰╯─]", " ", text).split())


def test_video_and_frames_need_the_mujoco_world(tmp_path):
    runner = CliRunner()
    for args in (["--video", str(tmp_path / "out.mp4")], ["--frames", str(tmp_path / "f")]):
        r = runner.invoke(app, ["run", "stacking", "--world", "kinematic", *args])
        assert r.exit_code == 2, r.output
        assert "rendering needs --world mujoco" in _plain(r.output)
        assert "Traceback" not in r.output
    assert list(tmp_path.iterdir()) == []  # nothing ran, nothing written


# -- in MuJoCo ------------------------------------------------------------------------------

FPS, W, H, MAX_TIME = 10, 320, 240, 1.0


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    """One short stacking run, rendered to PNGs and an MP4 at once (10 fps, 320x240)."""
    pytest.importorskip("mujoco")
    pytest.importorskip("mink")
    pytest.importorskip("av")
    from reactask.eval.runner import run_episode
    from reactask.specs import find_task
    from reactask.worlds.mujoco.render import Recorder, RenderError
    from reactask.worlds.mujoco.world import MujocoWorld

    out = tmp_path_factory.mktemp("render")
    frames = out / "frames"
    frames.mkdir()
    (frames / "frame_00099.png").write_bytes(b"stale")  # from an earlier, longer run
    (frames / "notes.txt").write_text("mine")
    spec = find_task("stacking")
    world = MujocoWorld(spec)
    try:
        rec = Recorder(world, video=out / "run.mp4", frames=frames, fps=FPS, width=W, height=H)
    except RenderError as e:  # no EGL on this machine
        pytest.skip(str(e))
    with rec:
        result = run_episode(spec, world=world, max_time=MAX_TIME, on_tick=rec.on_tick)
    return rec, result, out


@pytest.mark.slow
def test_png_frames_have_the_size_and_show_the_arm_moving(rendered):
    import numpy as np
    from PIL import Image

    rec, result, out = rendered
    assert rec.stride == 10 and rec.fps == FPS and rec.camera == "overview"
    assert rec.frames_written == result.ticks // rec.stride == 10
    names = sorted(p.name for p in (out / "frames").iterdir())
    assert names == [f"frame_{i:05d}.png" for i in range(10)] + ["notes.txt"]
    imgs = []
    for name in names[:-1]:
        with Image.open(out / "frames" / name) as im:
            assert im.size == (W, H) and im.mode == "RGB"
            imgs.append(np.asarray(im, dtype=float))
    assert all(a.var() > 100 for a in imgs)  # a scene, not a blank
    assert np.abs(imgs[-1] - imgs[0]).mean() > 0.5  # the arm has moved in a second


@pytest.mark.slow
def test_mp4_is_h264_yuv420p_and_reads_back(rendered):
    import av

    rec, _, out = rendered
    video = out / "run.mp4"
    assert video.stat().st_size > 1000
    with av.open(str(video)) as c:
        s = c.streams.video[0]
        assert s.codec_context.name == "h264" and s.codec_context.pix_fmt == "yuv420p"
        assert (s.width, s.height) == (W, H) and s.average_rate == FPS
        decoded = [f.to_ndarray(format="rgb24") for f in c.decode(video=0)]
    assert len(decoded) == rec.frames_written
    assert decoded[0].shape == (H, W, 3) and decoded[-1].var() > 100


@pytest.mark.slow
def test_recorder_rejects_an_unknown_camera_and_an_odd_video_size(tmp_path):
    pytest.importorskip("mujoco")
    pytest.importorskip("mink")
    from reactask.specs import find_task
    from reactask.worlds.mujoco.render import Recorder
    from reactask.worlds.mujoco.world import MujocoWorld

    world = MujocoWorld(find_task("stacking"))
    with pytest.raises(ValueError, match="unknown camera 'side'; the model has: overview, "
                                         "front, top"):
        Recorder(world, camera="side")
    with pytest.raises(ValueError, match="even width and height"):
        Recorder(world, video=tmp_path / "x.mp4", width=641, height=480)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_no_gl_context_says_to_set_mujoco_gl():
    pytest.importorskip("mujoco")
    pytest.importorskip("mink")
    code = """
import mujoco
from reactask.worlds.mujoco.render import Recorder, RenderError
m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><camera name="c"/></worldbody></mujoco>')
try:
    Recorder(m, mujoco.MjData(m), dt=0.01)
except RenderError as e:
    print(e)
"""
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["MUJOCO_GL"] = "glfw"  # a window-system context, with no display
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                       timeout=120, check=False)
    assert p.returncode == 0, p.stderr
    assert "MUJOCO_GL=glfw" in p.stdout and "MUJOCO_GL=egl" in p.stdout, p.stdout


@pytest.mark.slow
def test_cli_renders_a_short_run_and_reports_it(tmp_path):
    import json

    pytest.importorskip("mujoco")
    pytest.importorskip("mink")
    pytest.importorskip("av")
    if not os.environ.get("MUJOCO_GL"):
        pytest.skip("no headless OpenGL back end (MUJOCO_GL) on this machine")
    r = CliRunner().invoke(app, ["run", "stacking", "--world", "mujoco", "--max-time", "0.2",
                                 "--frames", str(tmp_path / "f"), "--video",
                                 str(tmp_path / "v.mp4"), "--camera", "front", "--size",
                                 "160x120", "--json"])
    assert r.exit_code == 2, r.output  # 0.2 s is too short to finish: the frames are written
    d = json.loads(r.stdout)
    assert d["video"] == str(tmp_path / "v.mp4") and d["frames"] == str(tmp_path / "f")
    assert d["render"] == {"frames_written": 7, "fps": 33.333, "camera": "front",
                           "width": 160, "height": 120}
    assert len(list((tmp_path / "f").glob("frame_*.png"))) == 7
    assert (tmp_path / "v.mp4").stat().st_size > 0
