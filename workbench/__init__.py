"""OstrichRL Workbench: a muscle-driven ostrich built from anatomical tables.

Stages: ``workbench.build``, ``workbench.calibrate``, ``workbench.control``,
``workbench.mocap``, ``workbench.emg``. Importing ``workbench`` itself is cheap;
each stage loads its heavy dependencies when imported.
"""

import os
import sys

__version__ = "0.1.0"

# Offscreen rendering on a headless Linux machine goes through Mesa's EGL;
# MuJoCo reads this variable once, when it is first imported.
if sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")
