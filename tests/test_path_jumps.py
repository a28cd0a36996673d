"""The path-jump scan of ``ostrich-calibrate`` against hand-built wraps whose jumps are known in
closed form, and on the ostrich's published gastrocnemius path."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from workbench.calibrate.anatomy import muscle_joints, parse_pose
from workbench.calibrate.jumps import jumps_at, scan_jumps

# A tendon from a fixed site A round a fixed cylinder (radius 0.05 at the origin; with the side
# site below it, -y, the path goes under the pulley) to a site B on an arm hinged at (0.1, 0, 0);
# |B| = 0.1 * sqrt(2 (1 + cos q)).
WRAP = """<mujoco><compiler angle="radian"/><worldbody>
<site name="a" pos="-0.2 0 0"/><site name="side" pos="0 {side_y} 0"/>
<geom name="pulley" type="cylinder" size="0.05 0.1" contype="0" conaffinity="0"/>
<body name="arm" pos="0.1 0 0"><joint name="q" axis="0 0 1" range="0 {high}"/>
<geom type="sphere" size="0.01" contype="0" conaffinity="0"/><site name="b" pos="0.1 0 0"/>
</body></worldbody>
<tendon><spatial name="t"><site site="a"/><geom geom="pulley" {sidesite}/><site site="b"/>
</spatial></tendon>
<actuator><muscle name="m" tendon="t" lengthrange="0.1 0.5"/></actuator></mujoco>"""


def wrap_model(high: float, side: bool = True) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(WRAP.format(
        high=high, side_y=-0.2, sidesite='sidesite="side"' if side else ""))


def length(model, q: float) -> float:
    data = mujoco.MjData(model)
    data.qpos[0] = q
    mujoco.mj_forward(model, data)
    return float(data.ten_length[0])


def test_jump_where_the_path_end_enters_the_cylinder():
    """B, which the path reaches from under the pulley, enters the circle (MuJoCo then stops
    wrapping) where 0.02 (1 + cos q) = 0.05², q* = acos(-0.875): the scan finds the jump there,
    with MuJoCo's own size (13 cm: the path under the pulley becomes a straight line)."""
    model = wrap_model(3.0)
    table = scan_jumps(model, muscle_joints(model), base_poses=2, steps=50)
    expected = math.acos(-0.875)
    assert len(table) == 2  # once from each base pose (a one-joint model: the same jump)
    row = table.iloc[0]
    assert row.joint == "q" and row.wrap_geoms == "pulley" and row.cause == "end inside"
    assert row.joint_before == pytest.approx(expected, abs=1e-6)
    size = length(model, expected + 1e-6) - length(model, expected - 1e-6)
    assert row.jump_m == pytest.approx(size, abs=1e-5) and size < -0.1  # wrapped is longer
    assert jumps_at(model, 0, [0], np.array([expected - 2e-4])) == ["q"]
    assert jumps_at(model, 0, [0], np.array([1.0])) == []


def test_no_jump_where_wrapping_starts_smoothly():
    """Without a side site and with B always outside (q <= 2: |B| >= 0.108), wrapping begins
    where the straight path touches the circle, continuously: nothing is reported, though the
    moment arm changes abruptly there."""
    model = wrap_model(2.0, side=False)
    assert scan_jumps(model, muscle_joints(model), base_poses=3, steps=40).empty


def test_steep_continuous_length_is_not_a_jump():
    """A 2 m lever makes the length change fast but smoothly: bisection clears every
    candidate (a continuous length changes by ~1e-7 m over the final interval)."""
    model = mujoco.MjModel.from_xml_string("""<mujoco><compiler angle="radian"/>
    <worldbody><site name="a" pos="0 0 0"/>
    <body pos="3 0 0"><joint name="q" axis="0 0 1" range="-1.5 1.5"/>
    <geom type="sphere" size="0.01"/><site name="b" pos="0 2 0"/></body></worldbody>
    <tendon><spatial name="t"><site site="a"/><site site="b"/></spatial></tendon>
    <actuator><muscle name="m" tendon="t" lengthrange="1 5"/></actuator></mujoco>""")
    assert scan_jumps(model, muscle_joints(model), base_poses=2, steps=5).empty


def _gl_lengths(model) -> dict[float, float]:
    gl = [m for m in muscle_joints(model) if m.muscle == "l_gl"]
    at = {}
    for ankle in (-2.125, -2.13):
        pose = parse_pose(model, f"l_knee_y=1.2 l_knee_z=-0.5 l_ankle_y={ankle}")
        data = mujoco.MjData(model)
        data.qpos[:] = pose
        mujoco.mj_forward(model, data)
        at[ankle] = data.ten_length[gl[0].tendon]
    return at


def test_the_published_gastrocnemius_jump_at_the_ankle(models):
    """The issue's example: l_gl's length at (l_knee_y, l_knee_z, l_ankle_y) = (1.2, -0.5,
    -2.125) is 0.794 m and at ankle -2.13 it is 0.700 m (MuJoCo directly) in the published
    wrapping (variant ``published``); the scan from other base poses finds that jump along
    l_ankle_y between the two. The repaired ``full`` changes by under a millimetre there."""
    model = models["published"]
    gl = [m for m in muscle_joints(model) if m.muscle == "l_gl"]
    at = _gl_lengths(model)
    assert at[-2.125] == pytest.approx(0.794, abs=5e-4) and \
        at[-2.13] == pytest.approx(0.700, abs=5e-4)
    repaired = _gl_lengths(models["full"])
    assert abs(repaired[-2.125] - repaired[-2.13]) < 1e-3
    table = scan_jumps(model, gl, base_poses=2, steps=100, seed=1)
    ankle = table[table.joint == "l_ankle_y"]
    assert len(ankle) >= 1 and ankle.joint_before.between(-2.13, -2.125).all()
    assert ankle.wrap_geoms.eq("l_gastroc_ankle").all()
    # both path points stay outside: MuJoCo gives up the wrap (tangent lines cross past 180°)
    assert ankle.cause.eq("wrap dropped").all()
    assert ankle.jump_m.abs().min() > 0.05
