"""MuJoCo's and OpenSim's cylinder-wrap rules in the cross-section (``wrap_rules``) against the
two engines themselves, on random planar configurations."""

from __future__ import annotations

import mujoco
import numpy as np
import opensim
import pytest

from workbench.opensim.export import export_osim
from workbench.opensim.wrap_rules import (
    consistent_length,
    fit_active_direction,
    mujoco_orientation,
    opensim_arc,
)

RADIUS = 0.05
opensim.Logger.removeFileSink()


def _outside(rng, count, low=0.2):
    points = rng.uniform(-low, low, (4 * count, 2))
    return points[np.linalg.norm(points, axis=1) > 1.05 * RADIUS][:count]


def _spatial(index: int, first, second, side) -> tuple[str, str]:
    f = lambda v: f"{v[0]} {v[1]} 0"  # noqa: E731
    sites = (f'<site name="a{index}" pos="{f(first)}"/><site name="b{index}" pos="{f(second)}"/>'
             f'<site name="s{index}" pos="{f(side)}"/>')
    tendon = (f'<spatial name="t{index}"><site site="a{index}"/><geom geom="c" '
              f'sidesite="s{index}"/><site site="b{index}"/></spatial>')
    return sites, tendon


def test_mujoco_rule_gives_mujocos_own_tendon_lengths():
    rng = np.random.default_rng(4)
    first, second, side = (_outside(rng, 300) for _ in range(3))
    parts = [_spatial(i, first[i], second[i], side[i]) for i in range(len(first))]
    xml = (f'<mujoco><worldbody><body><geom name="c" type="cylinder" size="{RADIUS} 0.1"/>'
           + "".join(p[0] for p in parts) + "</body></worldbody><tendon>"
           + "".join(p[1] for p in parts) + "</tendon></mujoco>")
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    orientation = mujoco_orientation(first, second, side, RADIUS)
    assert 0.2 < np.mean(orientation != 0) < 0.9 and {-1, 1} <= set(orientation)
    expected = consistent_length(first, second, RADIUS, orientation)
    assert np.allclose(expected, data.ten_length, atol=1e-12)


LIMB = """<mujoco model="limb"><worldbody><body name="base">
<inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
<geom name="c" type="cylinder" size="{r} 0.1" contype="0" conaffinity="0"/>
<site name="a" pos="{a} 0"/><site name="s" pos="{s} 0"/>
<body name="arm" pos="{p} 0"><joint name="j" type="hinge" axis="0 0 1" range="-3.1 3.1"/>
<inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/><site name="b" pos="{b} 0"/></body>
</body></worldbody><tendon><spatial name="t"><site site="a"/><geom geom="c" sidesite="s"/>
<site site="b"/></spatial></tendon><actuator><muscle name="m" tendon="t" lengthrange="0.1 1"/>
</actuator></mujoco>"""


def _active_direction(limb) -> np.ndarray:
    """The +x axis (cross-section) of the limb's quadrant copy, as OpenSim holds it."""
    from scipy.spatial.transform import Rotation

    wraps = limb.getBodySet().get("base").getWrapObjectSet()
    turned = [wraps.get(i) for i in range(wraps.getSize()) if "_side" in wraps.get(i).getName()]
    angles = turned[0].get_xyz_body_rotation()
    return Rotation.from_euler("XYZ", [angles[i] for i in range(3)]).as_matrix()[:2, 0]


def test_opensim_rule_gives_opensims_own_lengths(tmp_path):
    """A one-hinge limb exported with a quadrant; OpenSim's lengths over the hinge's range
    against the rule's for the quadrant OpenSim holds. Wherever OpenSim wraps less than half
    the cylinder they agree; over half, OpenSim's tangent-point iteration can leave its path
    slack (longer than the taut one), which the rule does not model."""
    rng = np.random.default_rng(1)
    f = lambda v: " ".join(map(str, v))  # noqa: E731
    short = long = matched_long = 0
    for k in range(25):
        a, s = _outside(rng, 2)
        p, b = rng.uniform(-0.1, 0.1, 2), rng.uniform(-0.2, 0.2, 2)
        model = mujoco.MjModel.from_xml_string(LIMB.format(r=RADIUS, a=f(a), s=f(s), p=f(p), b=f(b)))
        export_osim(model, tmp_path / f"limb{k}.osim")
        limb = opensim.Model(str(tmp_path / f"limb{k}.osim"))
        state = limb.initSystem()
        data, active = mujoco.MjData(model), _active_direction(limb)
        for angle in np.linspace(-3.0, 3.0, 13):
            data.qpos[0] = angle
            mujoco.mj_kinematics(model, data)
            second = data.site_xpos[model.site("b").id, :2].copy()
            if np.linalg.norm(second) < 1.02 * RADIUS:
                continue
            limb.getCoordinateSet().get(0).setValue(state, float(angle), False)
            limb.realizePosition(state)
            found = limb.getMuscles().get(0).getLength(state)
            arc, tangents = opensim_arc(a, second, active, RADIUS)
            expected = tangents[0] + RADIUS * arc[0]
            if arc[0] <= np.pi:
                short += 1
                assert found == pytest.approx(expected, abs=1e-6)
            else:
                long += 1
                matched_long += abs(found - expected) < 1e-6
                assert found > expected - 1e-6
    assert short > 200 and long > 30 and matched_long > 0


def test_fitted_direction_lowers_the_disagreement():
    """Path points on two arcs, like two segments about a joint: the side site's own direction
    disagrees with MuJoCo somewhere; the fitted turn is never worse and here fixes it."""
    angles = np.linspace(-2.5, 0.5, 200)
    first = np.tile([[0.02, 0.12]], (200, 1))
    second = 0.1 * np.column_stack([np.cos(angles), np.sin(angles)])
    side = np.tile([[-0.1, 0.0]], (200, 1))
    start = np.array([-1.0, 0.0])
    direction, before, after = fit_active_direction(first, second, side, RADIUS, start)
    assert after <= before
    assert before > 1e-3 and after < 1e-4
    assert np.linalg.norm(direction) == pytest.approx(1.0)
