"""Headless rendering of a MuJoCo episode: PNG frames and/or an H.264 MP4 (``--video``/``--frames``).

    world = MujocoWorld(spec, scenario)
    with Recorder(world, video="out.mp4", frames="frames/") as rec:
        result = run_episode(spec, scenario, world=world, on_tick=rec.on_tick)
    print(rec.frames_written, "frames")

**MUJOCO_GL.** MuJoCo picks its OpenGL back end from the environment variable ``MUJOCO_GL``
once, when ``mujoco`` is first imported; setting it later has no effect. Without a display (a
server, CI, a container) set it before Python starts, or before anything imports ``mujoco``:

- ``MUJOCO_GL=egl``: EGL, headless; on a GPU driver or, without a GPU, Mesa's software
  rasteriser (Debian/Ubuntu: ``libegl1`` and ``libegl-mesa0``). The CLI sets this by default on
  Linux when ``--video`` or ``--frames`` is given.
- ``MUJOCO_GL=osmesa``: OSMesa, software only (``libosmesa6``); slower.
- unset (or ``glfw``): a window-system context, which needs a display (``$DISPLAY``).

A :class:`Recorder` that cannot create a context raises :class:`RenderError` saying so.

Frames are taken every ``round(1 / (fps * dt))`` control ticks, so the video's frame rate is
the nearest one that is a whole number of ticks (30 fps at ``dt = 0.01`` → every 3 ticks →
33.3 fps): the video plays at the speed of simulated time. The MP4 is H.264 in yuv420p (what
browsers and Foxglove play), written with PyAV (the ``sim`` extra), with its index at the front
(``faststart``). Floor reflections are off by default (the floor's reflectance is 0.05: no
visible difference, about 10 % of the frame time); shadows are on, and cost most of the frame
time on a software rasteriser (``shadows=False`` renders 2-3× faster).
"""

from __future__ import annotations

import os
import re
import warnings
from fractions import Fraction
from pathlib import Path
from typing import Any, Self

import mujoco
import numpy as np

FRAME_NAME = "frame_{:05d}.png"
_FRAME_RE = re.compile(r"frame_\d{5,}\.png")


class RenderError(RuntimeError):
    """No OpenGL context for rendering, or no H.264 encoder: the environment, not the call."""


def camera_names(model: mujoco.MjModel) -> list[str]:
    """The model's named cameras, in model order."""
    return [model.camera(i).name for i in range(model.ncam)]


def _gl_hint() -> str:
    backend = os.environ.get("MUJOCO_GL")
    now = f"MUJOCO_GL={backend}" if backend else "MUJOCO_GL is not set"
    return (f"{now}; for headless rendering set MUJOCO_GL=egl (or MUJOCO_GL=osmesa) before "
            f"mujoco is imported, e.g. `MUJOCO_GL=egl reactask run ...`")


class Recorder:
    """Renders a MuJoCo world from one camera, every few control ticks, to PNGs and/or an MP4.

    ``source`` is a :class:`~.world.MujocoWorld` (its model, data, control period and default
    camera are used) or an ``MjModel``, with ``data`` and ``dt`` then given. ``video`` is the MP4
    to write, ``frames`` a directory for ``frame_00000.png``, ``frame_00001.png``, … (files of
    that name already there are removed first, so that the directory holds this run only).
    Neither is needed: :meth:`capture` returns each frame as an ``(height, width, 3)`` array.

    Use it as a context manager, or call :meth:`close` to finish the files.
    """

    def __init__(self, source: Any, data: mujoco.MjData | None = None, *,
                 dt: float | None = None, video: str | os.PathLike | None = None,
                 frames: str | os.PathLike | None = None, fps: float = 30.0,
                 width: int = 640, height: int = 480, camera: str | None = None,
                 overlay: bool = True, shadows: bool = True,
                 reflections: bool = False) -> None:
        if isinstance(source, mujoco.MjModel):
            if data is None:
                raise TypeError("Recorder(model, data, dt=...): data is needed with a model")
            self.model, self.data = source, data
            self.world = None
            dt = dt if dt is not None else float(source.opt.timestep)
            default_camera = None
        else:
            self.world = source
            self.model, self.data = source.model, source.data
            dt = dt if dt is not None else float(source.dt)
            default_camera = getattr(getattr(source, "scene", None), "camera", None)
        if not fps > 0:
            raise ValueError(f"fps must be positive, got {fps}")
        if width < 1 or height < 1:
            raise ValueError(f"the frame size must be positive, got {width}x{height}")
        if video is not None and (width % 2 or height % 2):
            raise ValueError(f"an H.264 (yuv420p) video needs an even width and height, got "
                             f"{width}x{height}")
        cams = camera_names(self.model)
        self.camera = camera if camera is not None else default_camera or (cams[0] if cams
                                                                          else None)
        if self.camera is None:
            raise ValueError("the model has no camera")
        if self.camera not in cams:
            raise ValueError(f"unknown camera {self.camera!r}; the model has: "
                             + ", ".join(cams))
        self.dt = dt
        self.width, self.height = int(width), int(height)
        self.stride = max(1, round(1.0 / (fps * dt)))
        self.rate = 1 / (self.stride * Fraction(dt).limit_denominator(1_000_000))
        self.overlay = overlay
        self.frames_written = 0
        self.video_path = Path(video) if video is not None else None
        self.frames_dir = Path(frames) if frames is not None else None
        self._ticks = 0
        self._closed = False
        self._renderer: mujoco.Renderer | None = None
        self._container = self._stream = None
        self._font = None

        # The offscreen buffer is sized by the model (<visual><global offwidth offheight>);
        # grow it for a larger frame. It changes nothing in the physics.
        vis = self.model.vis.global_
        vis.offwidth = max(vis.offwidth, self.width)
        vis.offheight = max(vis.offheight, self.height)
        try:
            with warnings.catch_warnings():  # GLFW's "not initialized" warning, then the error
                warnings.simplefilter("ignore")
                self._renderer = mujoco.Renderer(self.model, self.height, self.width)
        except Exception as e:  # mujoco.FatalError, ImportError, GLFW/EGL errors
            raise RenderError(f"cannot create an OpenGL context for rendering ({e}); "
                              f"{_gl_hint()}") from e
        flags = self._renderer.scene.flags
        flags[mujoco.mjtRndFlag.mjRND_SHADOW] = bool(shadows)
        flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = bool(reflections)
        try:
            if self.frames_dir is not None:
                self.frames_dir.mkdir(parents=True, exist_ok=True)
                for p in self.frames_dir.iterdir():
                    if _FRAME_RE.fullmatch(p.name):
                        p.unlink()
            if self.video_path is not None:
                self._open_video()
        except BaseException:
            self.close()
            raise

    # -- output ----------------------------------------------------------------------------

    def _open_video(self) -> None:
        try:
            import av
        except ImportError as e:
            raise RenderError(f"writing an MP4 needs PyAV (pip install 'reactask[sim]'): {e}"
                              ) from e
        try:
            av.codec.Codec("libx264", "w")
        except Exception as e:
            raise RenderError(f"this PyAV build has no H.264 encoder (libx264): {e}") from e
        assert self.video_path is not None
        self.video_path.parent.mkdir(parents=True, exist_ok=True)
        self._container = av.open(str(self.video_path), mode="w", format="mp4",
                                  options={"movflags": "+faststart"})
        stream = self._container.add_stream("libx264", rate=self.rate)
        stream.width, stream.height = self.width, self.height
        stream.pix_fmt = "yuv420p"
        stream.options = {"crf": "20", "preset": "fast"}
        self._stream = stream

    def _write_video(self, img: np.ndarray) -> None:
        import av

        frame = av.VideoFrame.from_ndarray(img, format="rgb24")
        frame.pts = self.frames_written
        assert self._container is not None and self._stream is not None
        for packet in self._stream.encode(frame):
            self._container.mux(packet)

    def _draw_overlay(self, img: np.ndarray, t: float) -> np.ndarray:
        from PIL import Image, ImageDraw, ImageFont

        if self._font is None:
            size = max(10, self.height // 28)
            try:
                self._font = ImageFont.load_default(size=size)
            except (TypeError, OSError, ImportError):  # an old Pillow or no FreeType
                self._font = ImageFont.load_default()
        im = Image.fromarray(img)
        draw = ImageDraw.Draw(im)
        text = f"t = {t:.2f} s"
        x0, y0, x1, y1 = draw.textbbox((0, 0), text, font=self._font)
        pad = max(3, self.height // 120)
        draw.rectangle((0, 0, x1 - x0 + 3 * pad, y1 - y0 + 3 * pad), fill=(0, 0, 0))
        draw.text((pad * 1.5 - x0, pad * 1.5 - y0), text, font=self._font, fill=(255, 255, 255))
        return np.asarray(im)

    # -- capture ---------------------------------------------------------------------------

    @property
    def fps(self) -> float:
        """The frame rate written: the requested one, rounded to a whole number of ticks."""
        return float(self.rate)

    def render(self) -> np.ndarray:
        """The current state from the camera, as an ``(height, width, 3)`` uint8 array."""
        if self._renderer is None:
            raise RuntimeError("the recorder is closed")
        self._renderer.update_scene(self.data, camera=self.camera)
        return self._renderer.render()

    def capture(self, t: float | None = None) -> np.ndarray:
        """Render a frame now and write it; ``t`` (for the overlay) defaults to the world's
        time. Returns the frame as written."""
        if self._closed:
            raise RuntimeError("the recorder is closed")
        img = self.render()
        if self.overlay:
            if t is None:
                t = float(self.world.time) if self.world is not None else float(self.data.time)
            img = self._draw_overlay(img, t)
        if self.frames_dir is not None:
            from PIL import Image

            Image.fromarray(img).save(self.frames_dir / FRAME_NAME.format(self.frames_written),
                                      compress_level=1)
        if self._stream is not None:
            self._write_video(img)
        self.frames_written += 1
        return img

    def maybe_capture(self, tick_index: int, t: float | None = None) -> bool:
        """Capture if ``tick_index`` (0, 1, 2, … per control tick) is a frame's tick."""
        if tick_index % self.stride:
            return False
        self.capture(t)
        return True

    def on_tick(self, t: float, tick: Any = None) -> None:
        """For ``run_episode(..., on_tick=recorder.on_tick)``: counts the ticks itself."""
        self.maybe_capture(self._ticks, t)
        self._ticks += 1

    # -- lifecycle -------------------------------------------------------------------------

    def close(self) -> None:
        """Finish the video (flush the encoder, write the index) and free the GL context."""
        if self._closed:
            return
        self._closed = True
        try:
            if self._container is not None:
                try:
                    if self._stream is not None:
                        for packet in self._stream.encode():
                            self._container.mux(packet)
                finally:
                    self._container.close()
        finally:
            self._container = self._stream = None
            if self._renderer is not None:
                self._renderer.close()
                self._renderer = None

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
