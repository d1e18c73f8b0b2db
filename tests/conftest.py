"""Test-session set-up shared by every test module."""

import ctypes.util
import os
import sys

# MuJoCo picks its OpenGL back end once, when it is first imported (by whichever test module
# is collected first): headless EGL for the rendering tests, where the machine has libEGL.
if sys.platform.startswith("linux") and ctypes.util.find_library("EGL"):
    os.environ.setdefault("MUJOCO_GL", "egl")
