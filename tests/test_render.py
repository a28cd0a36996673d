"""Offscreen pictures on the CPU, with muscle paths and wrapping geoms."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from workbench.build import render_image
from workbench.build.cli import build_main


def test_picture_shows_the_model_and_the_wrapping_geoms(models):
    with_wraps = render_image(models["full"], -1, 160, 120, show_wrapping=True)
    without = render_image(models["full"], -1, 160, 120, show_wrapping=False)
    assert with_wraps.shape == (120, 160, 3) and with_wraps.std() > 10
    # Wrapping geoms are blue: switching them off removes blue pixels.
    blue = lambda image: int(np.sum((image[..., 2] > 150) & (image[..., 0] < 80)))
    assert blue(with_wraps) > blue(without) + 50


def test_muscle_paths_are_drawn(models):
    model = models["neck"]
    drawn = render_image(model, -1, 160, 120)
    width = model.tendon_width.copy()
    model.tendon_width[:] = 0
    try:
        hidden = render_image(model, -1, 160, 120)
    finally:
        model.tendon_width[:] = width
    changed = np.abs(drawn.astype(int) - hidden.astype(int)).max(axis=2) > 30
    assert changed.sum() > 100  # the tendons are lines across the picture, not a stray pixel


def test_unknown_camera_is_refused(models):
    with pytest.raises(ValueError, match="no camera 'top'"):
        render_image(models["full"], "top", 32, 24)


def test_build_cli_writes_xml_meshes_and_picture(tmp_path, capsys):
    out, picture = tmp_path / "model", tmp_path / "ostrich.png"
    assert build_main(["--variant", "legs-torque", "--out", str(out), "--render", str(picture),
                       "--width", "200", "--height", "150"]) == 0
    assert (out / "ostrich.xml").is_file() and (out / "meshes" / "pelvis.stl").is_file()
    assert not (out / "meshes" / "vertebra1.stl").exists()  # only the meshes it uses
    assert Image.open(picture).size == (200, 150)
    assert "wrote" in capsys.readouterr().out
