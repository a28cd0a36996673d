"""Offscreen pictures of a built model, on the CPU (Mesa EGL or OSMesa).

``workbench`` selects ``MUJOCO_GL=egl`` on a Linux machine without a display
before MuJoCo is imported; set ``MUJOCO_GL=osmesa`` yourself to use OSMesa.
"""

from __future__ import annotations

import io
import os
import sys
from pathlib import Path

import mujoco
import numpy as np

from workbench.errors import WorkbenchError
from workbench.outputs import write_files_atomically

WRAPPING_GROUP = 5
MISSING_GL_HELP = (
    "offscreen rendering needs Mesa: on Debian/Ubuntu `apt-get install libegl1 libgl1-mesa-dri` "
    "(MUJOCO_GL=egl, the default here) or `apt-get install libosmesa6` and MUJOCO_GL=osmesa"
)


class RenderError(WorkbenchError, RuntimeError):
    """Rendering is not possible on this machine (says what is missing)."""


def render_image(model: mujoco.MjModel, camera: str | int = "side", width: int = 960,
                 height: int = 720, qpos: np.ndarray | None = None,
                 show_wrapping: bool = True) -> np.ndarray:
    """An RGB image (height, width, 3) of ``model`` at ``qpos`` (default: qpos0).

    Muscle paths (tendons) are always drawn; wrapping geoms (group 5) when
    ``show_wrapping``. ``camera`` is a camera name or id, or -1 for a free
    camera looking at the model from its side (-y).
    """
    data = mujoco.MjData(model)
    if qpos is not None:
        data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    option = mujoco.MjvOption()
    option.geomgroup[WRAPPING_GROUP] = int(show_wrapping)
    renderer = offscreen_renderer(model, width, height)
    try:
        renderer.update_scene(data, camera=scene_camera(model, data, camera), scene_option=option)
        return renderer.render().copy()
    finally:
        renderer.close()


def _use_egl_if_headless() -> None:
    """Switch MuJoCo to EGL when it was imported before ``workbench`` chose it.

    MuJoCo picks its GL backend once, at import; with ``MUJOCO_GL`` unset on a
    machine without a display that backend (GLFW) cannot open a context.
    """
    try:
        from mujoco.rendering.classic import gl_context
    except ImportError:
        return
    headless = sys.platform.startswith("linux") and not os.environ.get("DISPLAY")
    if headless and getattr(gl_context, "_MUJOCO_GL", None) == "":
        try:
            from mujoco.egl import GLContext
        except (ImportError, OSError, AttributeError):
            return
        gl_context.GLContext = GLContext


def offscreen_renderer(model: mujoco.MjModel, width: int, height: int) -> mujoco.Renderer:
    """A ``mujoco.Renderer`` of at least ``width`` x ``height``; RenderError if GL is missing."""
    _use_egl_if_headless()
    frame = model.vis.global_
    saved = frame.offwidth, frame.offheight
    frame.offwidth, frame.offheight = max(width, saved[0]), max(height, saved[1])
    try:
        return mujoco.Renderer(model, height, width)
    except Exception as error:  # GL loading errors come in several types
        raise RenderError(f"{MISSING_GL_HELP} (MUJOCO_GL={os.environ.get('MUJOCO_GL', '')!r}: "
                          f"{error})") from None
    finally:
        frame.offwidth, frame.offheight = saved


def scene_camera(model: mujoco.MjModel, data: mujoco.MjData, camera: str | int):
    """A camera for ``update_scene``: a model camera name/id, or -1 for a free side view."""
    if camera != -1:
        if isinstance(camera, str) and mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera) < 0:
            raise WorkbenchError(f"no camera {camera!r} in the model; use -1 for a free side view")
        return camera
    free = mujoco.MjvCamera()
    free.lookat[:] = data.subtree_com[0] + np.array([0.1, 0.0, 0.25])
    free.distance, free.azimuth, free.elevation = 3.6, 90.0, -8.0
    return free


def write_png(image: np.ndarray, path: Path | str) -> Path:
    """Write an RGB array as a PNG file (atomically)."""
    from PIL import Image

    buffer = io.BytesIO()
    Image.fromarray(image).save(buffer, format="PNG")
    path = Path(path)
    write_files_atomically({path: buffer.getvalue()})
    return path
