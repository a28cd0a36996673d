"""The OpenSim bridge against OpenSim itself: small models built here with the opensim API,
and Rankin et al.'s (2016) ostrich with its walking kinematics."""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree
from pathlib import Path

import mujoco
import numpy as np
import opensim
import pandas as pd
import pytest
from conftest import exit_status

from workbench.build import build_model, load_source
from workbench.build.inertia_report import RANKIN_OSIM
from workbench.build.spec_rows import UnsupportedModelError
from workbench.errors import WorkbenchError
from workbench.opensim.cli import import_main
from workbench.opensim.importer import osim_to_spec, set_length_ranges
from workbench.opensim.stand_in_choice import choose_stand_ins
from workbench.opensim.validation import (
    _opensim_pose,
    compare,
    opensim_jumps,
    random_poses,
    summarise,
)
from workbench.opensim.wrap_stand_ins import StandIn
from workbench.osim_files import OsimError, load_osim, read_mot

WALK = RANKIN_OSIM.parent / "Ostrich_Walk.mot"
opensim.Logger.removeFileSink()  # no opensim.log in the working directory


def _thigh_and_shank(name: str):
    """A new OpenSim model ``name`` with a 2 kg thigh and a 1 kg shank (not yet jointed)."""
    model = opensim.Model()
    model.setName(name)
    thigh = opensim.Body("thigh", 2.0, opensim.Vec3(0, -0.2, 0), opensim.Inertia(0.02, 0.002, 0.02))
    shank = opensim.Body("shank", 1.0, opensim.Vec3(0, -0.2, 0), opensim.Inertia(0.01, 0.001, 0.01))
    model.addBody(thigh)
    model.addBody(shank)
    return model, thigh, shank


def _written(model, path: Path) -> Path:
    """``model`` written to ``path`` with every property, so OpenSim fills none from the
    <defaults> of a model loaded before in the process (Rankin's raise minimum_activation)."""
    model.finalizeConnections()
    opensim.OpenSimObject.setSerializeAllDefaults(True)
    try:
        model.printToXML(str(path))
    finally:
        opensim.OpenSimObject.setSerializeAllDefaults(False)
    return path


def _limb(path: Path, wrap: str | None = "cylinder", coupled: bool = False,
          special_points: bool = False, offsets: bool = False, spline: bool = True) -> Path:
    """A two-segment limb: a pin hip on ground, a CustomJoint knee (flexion and a locked
    varus), a muscle from thigh to shank wrapped around a knee cylinder or sphere. ``coupled``:
    the knee also slides along x by a spline of the flexion and turns about y by 0.3 x it;
    ``offsets``: that turn is 0.3 x + 0.25 (not 0 at 0) and the varus, locked at 0.1, stands
    between it and the flexion; ``spline=False``: no sliding."""
    model, thigh, shank = _thigh_and_shank("limb")
    model.addJoint(opensim.PinJoint("hip", model.getGround(), opensim.Vec3(0, 1, 0),
                                    opensim.Vec3(0.1, 0.2, 0.3), thigh, opensim.Vec3(0, 0, 0),
                                    opensim.Vec3(0, 0, 0)))
    transform = opensim.SpatialTransform()
    flexion, varus = opensim.ArrayStr(), opensim.ArrayStr()
    flexion.append("knee_flexion")
    varus.append("knee_varus")
    transform.updTransformAxis(0).setCoordinateNames(flexion)
    transform.updTransformAxis(0).set_function(opensim.LinearFunction(1.0, 0.0))
    transform.updTransformAxis(1).setCoordinateNames(varus)
    transform.updTransformAxis(1).set_function(opensim.LinearFunction(1.0, 0.0))
    if coupled and spline:
        slide = opensim.SimmSpline()
        for x in np.linspace(-2.0, 0.2, 12):
            slide.addPoint(float(x), float(0.01 * np.sin(x) + 0.004 * x * x + 0.002))
        transform.updTransformAxis(3).setCoordinateNames(flexion)
        transform.updTransformAxis(3).set_function(slide)
    if coupled:
        transform.updTransformAxis(2).setCoordinateNames(flexion)
        transform.updTransformAxis(2).set_function(opensim.LinearFunction(0.3, 0.25 if offsets
                                                                          else 0.0))
    knee = opensim.CustomJoint("knee", thigh, opensim.Vec3(0, -0.4, 0), opensim.Vec3(0, 0, 0.1),
                               shank, opensim.Vec3(0, 0.02, 0), opensim.Vec3(0.05, 0, 0), transform)
    model.addJoint(knee)
    knee.upd_coordinates(0).setRangeMin(-2.0)
    knee.upd_coordinates(0).setRangeMax(0.2)
    knee.upd_coordinates(1).setDefaultValue(0.1)
    knee.upd_coordinates(1).setDefaultLocked(not coupled or offsets)
    muscle = opensim.Millard2012EquilibriumMuscle("extensor", 1500.0, 0.12, 0.25, 0.1)
    muscle.addNewPathPoint("origin", thigh, opensim.Vec3(0.05, -0.1, 0.0))
    muscle.addNewPathPoint("insertion", shank, opensim.Vec3(0.04, -0.08, 0.0))
    if wrap == "cylinder":
        obstacle = opensim.WrapCylinder()
        obstacle.set_radius(0.04)
        obstacle.set_length(0.3)
    elif wrap == "sphere":
        obstacle = opensim.WrapSphere()
        obstacle.set_radius(0.04)
    if wrap:
        obstacle.setName("knee_wrap")
        obstacle.set_translation(opensim.Vec3(0.0, -0.4, 0.0))
        obstacle.set_quadrant("+x")
        thigh.addWrapObject(obstacle)
        muscle.getGeometryPath().addPathWrap(obstacle)
    model.addForce(muscle)
    flexor = opensim.Thelen2003Muscle("flexor", 800.0, 0.1, 0.2, 0.0)
    flexor.addNewPathPoint("origin", thigh, opensim.Vec3(-0.04, -0.05, 0.01))
    flexor.addNewPathPoint("via", thigh, opensim.Vec3(-0.05, -0.3, 0.0))
    flexor.addNewPathPoint("insertion", shank, opensim.Vec3(-0.03, -0.06, 0.0))
    model.addForce(flexor)
    if special_points:  # a third muscle through a conditional and a moving path point
        _add_special_muscle(model, thigh, shank)
    return _written(model, path)


def _add_special_muscle(model, thigh, shank) -> None:
    muscle = opensim.Millard2012EquilibriumMuscle("special", 600.0, 0.1, 0.15, 0.0)
    muscle.addNewPathPoint("origin", thigh, opensim.Vec3(0.02, -0.05, 0.03))
    points = muscle.updGeometryPath().updPathPointSet()
    conditional = opensim.ConditionalPathPoint()
    conditional.setName("special-conditional")
    conditional.setParentFrame(thigh)
    conditional.set_location(opensim.Vec3(0.03, -0.3, 0.03))
    conditional.setCoordinate(model.getCoordinateSet().get("knee_flexion"))
    conditional.setRangeMin(-2.0)
    conditional.setRangeMax(-0.5)
    points.adoptAndAppend(conditional)
    moving = opensim.MovingPathPoint()
    moving.setName("special-moving")
    moving.setParentFrame(shank)
    flexion = model.getCoordinateSet().get("knee_flexion")
    for setter, value in ((moving.set_x_location, 0.02), (moving.set_y_location, -0.05),
                          (moving.set_z_location, 0.03)):
        setter(opensim.LinearFunction(0.01, value))
    moving.setXCoordinate(flexion)
    moving.setYCoordinate(flexion)
    moving.setZCoordinate(flexion)
    points.adoptAndAppend(moving)
    muscle.addNewPathPoint("insertion", shank, opensim.Vec3(0.02, -0.15, 0.03))
    model.addForce(muscle)


def _converted(path: Path):
    converted = osim_to_spec(path)
    set_length_ranges(converted.spec, 200)
    return converted, converted.spec.compile()


@pytest.mark.parametrize("wrap", ["cylinder", "sphere", None])
def test_small_limb_matches_opensim(tmp_path, wrap):
    path = _limb(tmp_path / "limb.osim", wrap)
    converted, model = _converted(path)
    osim_model = load_osim(path)
    poses = random_poses(osim_model, list(converted.coordinates), 30, seed=1)
    bodies, muscles = compare(osim_model, model, poses)
    assert bodies.error_m.max() < 1e-9  # the kinematics are exact
    summary = summarise(muscles).set_index("muscle")
    assert summary.loc["flexor", "length_max_mm"] < 1e-3  # no wrapping: exact
    assert summary.loc["flexor", "moment_arm_max_mm"] < 1e-3
    goal = 1e-3 if wrap is None else 5.0
    assert summary.loc["extensor", "length_rms_mm"] < goal
    assert summary.loc["extensor", "moment_arm_rms_mm"] < goal
    assert any("knee_varus" in n and "locked" in n for n in converted.notes)
    assert "knee_flexion" in converted.coordinates and "knee_varus" not in converted.coordinates


def test_conditional_and_moving_points_are_approximated_and_named(tmp_path):
    path = _limb(tmp_path / "limb.osim", None, special_points=True)
    converted, model = _converted(path)
    notes = "\n".join(converted.notes)
    assert "'special-conditional': conditional path point kept on" in notes
    assert "'special-moving': moving path point fixed" in notes
    osim_model = load_osim(path)
    at_zero = pd.DataFrame({c: [0.0] for c in converted.coordinates})
    _, muscles = compare(osim_model, model, at_zero)
    special = muscles[muscles.muscle == "special"].iloc[0]
    # at the default pose the moving point is where MuJoCo fixed it: equal lengths; but OpenSim's
    # point moves 1 cm per rad with the knee, which MuJoCo's moment arm lacks
    assert abs(special.mujoco_length_m - special.opensim_length_m) < 1e-3
    arm = "arm:knee_flexion"
    assert abs(special[f"mujoco_{arm}"] - special[f"opensim_{arm}"]) > 5e-3
    bent = pd.DataFrame({c: [-1.0 if c == "knee_flexion" else 0.0] for c in converted.coordinates})
    _, muscles = compare(osim_model, model, bent)
    special = muscles[muscles.muscle == "special"].iloc[0]
    assert abs(special.mujoco_length_m - special.opensim_length_m) < 0.03


def test_moving_points_carried_by_slides_move_as_opensims(tmp_path):
    """``--moving-points slides``: the moving point rides three slides coupled (linearly, so
    exactly) to the knee flexion; with the knee bent within the conditional point's range (where
    OpenSim has it on, as MuJoCo always does) the special muscle's length is OpenSim's, and its
    moment arm is minus the derivative of OpenSim's length (by central differences in OpenSim).
    OpenSim's own computeMomentArm leaves the moving point's motion out (5-8 mm less here), so
    the check is against the length's derivative."""
    path = _limb(tmp_path / "limb.osim", None, special_points=True)
    converted = osim_to_spec(path, moving_points="slides")
    set_length_ranges(converted.spec, 200)
    model = converted.spec.compile()
    assert any("'special-moving': moving path point carried by 3 slide(s)" in n and "exact" in n
               for n in converted.notes)
    assert model.neq == 3 and model.body("special-moving_carrier").id > 0
    osim_model = load_osim(path)
    bent = pd.DataFrame({c: [-1.8 if c == "knee_flexion" else 0.0, -0.7 if c == "knee_flexion"
                             else 0.0] for c in converted.coordinates})
    _, muscles = compare(osim_model, model, bent)
    special = muscles[muscles.muscle == "special"]
    assert np.abs(special.mujoco_length_m - special.opensim_length_m).max() < 1e-6
    state = osim_model.initSystem()
    flexion = osim_model.getCoordinateSet().get("knee_flexion")
    path_of = osim_model.getMuscles().get("special").getGeometryPath()

    def length(q):
        flexion.setValue(state, q)
        osim_model.realizePosition(state)
        return path_of.getLength(state)

    derivative = [(length(q + 1e-6) - length(q - 1e-6)) / 2e-6 for q in (-1.8, -0.7)]
    assert np.allclose(special["mujoco_arm:knee_flexion"], -np.array(derivative), atol=1e-6)
    with pytest.raises(WorkbenchError, match="--moving-points"):
        osim_to_spec(path, moving_points="bent")


def test_a_kinked_moving_point_fits_closer_over_the_motions_range(tmp_path, capsys):
    """A moving point whose x follows a spline with a kink at -1.2 rad: one quartic over the
    knee's whole range misses it by millimetres; fitted over the range a motion covers (-1.0
    to -0.6 rad, given as ``fit_ranges``; the import passes its --motion frames' range), the
    muscle's length is OpenSim's there to within 0.2 mm, and the note says where it was fitted."""
    model = opensim.Model(str(_limb(tmp_path / "limb.osim", None, special_points=True)))
    points = model.getMuscles().get("special").getGeometryPath().getPathPointSet()
    moving = opensim.MovingPathPoint.safeDownCast(points.get("special-moving"))
    kinked = opensim.SimmSpline()
    for q in np.linspace(-2.0, 0.2, 23):
        kinked.addPoint(float(q), float(0.02 + 0.2 * max(0.0, -1.2 - q)))
    moving.set_x_location(kinked)
    path = _written(model, tmp_path / "kinked.osim")
    osim_model = load_osim(path)
    poses = pd.DataFrame({"knee_flexion": np.linspace(-1.0, -0.6, 9)})
    errors = {}
    for name, ranges in (("whole range", None), ("motion", {"knee_flexion": (-1.0, -0.6)})):
        converted = osim_to_spec(path, moving_points="slides", fit_ranges=ranges)
        set_length_ranges(converted.spec, 20)
        _, lengths = compare(osim_model, converted.spec.compile(), poses)
        errors[name] = summarise(lengths).set_index("muscle").loc["special", "length_max_mm"]
        note = next(n for n in converted.notes if "'special-moving'" in n)
        assert ("over the motions' range" in note) == (ranges is not None)
    assert errors["motion"] < 0.2 < errors["whole range"], errors  # measured: 0.007 and 0.78
    # the import fits over its --motion frames' range
    motion = tmp_path / "bend.mot"
    rows = "\n".join(f"{0.01 * k:.2f}\t0\t{q:.4f}"
                      for k, q in enumerate(np.linspace(-1.0, -0.6, 9)))
    motion.write_text("bend\nversion=1\nnRows=9\nnColumns=3\ninDegrees=no\nendheader\n"
                      f"time\thip_coord_0\tknee_flexion\n{rows}\n")
    assert import_main(["osim", str(path), "--out-tables", str(tmp_path / "t"), "--out-specs",
                        str(tmp_path / "s"), "--moving-points", "slides", "--motion", str(motion),
                        "--length-samples", "20"]) == 0
    printed = capsys.readouterr().out
    assert "'special-moving': moving path point carried by 3 slide(s)" in printed
    assert "over the motions' range" in printed


def test_architecture_comes_from_opensim(tmp_path):
    converted, model = _converted(_limb(tmp_path / "limb.osim"))
    extensor = converted.architecture["extensor"]
    assert extensor["optimal_fiber_length_m"] == pytest.approx(0.12)
    assert extensor["tendon_slack_length_m"] == pytest.approx(0.25)
    assert extensor["pennation_angle_rad"] == pytest.approx(0.1)
    assert model.actuator("extensor").gainprm[2] == pytest.approx(1500.0)
    assert model.actuator("flexor").gainprm[2] == pytest.approx(800.0)


def test_a_coupled_knee_is_coupled_by_joint_equalities(tmp_path, capsys):
    path = _limb(tmp_path / "limb.osim", None, coupled=True)
    converted, model = _converted(path)
    assert model.neq == 2 and any("fitted by a quartic" in n for n in converted.notes)
    assert any("exact (linear)" in n for n in converted.notes)
    osim_model = load_osim(path)
    poses = random_poses(osim_model, list(converted.coordinates), 30, seed=2)
    bodies, muscles = compare(osim_model, model, poses)
    assert bodies.error_m.max() < 1e-4  # the spline's quartic fit
    summary = summarise(muscles).set_index("muscle")
    assert summary.length_max_mm.max() < 0.1
    # the moment arms count the coupled slide and turn (30 mm off without their chain rule)
    assert summary.moment_arm_max_mm.max() < 0.1
    # through the tables: the couplings survive the import and the build
    tables, specs = tmp_path / "tables", tmp_path / "specs"
    assert import_main(["osim", str(path), "--out-tables", str(tables), "--out-specs", str(specs),
                        "--length-samples", "50"]) == 0
    built = build_model("full", load_source(tables, specs))
    assert built.neq == 2 and np.allclose(built.eq_data, model.eq_data)
    assert "coupled to 'knee_flexion'" in capsys.readouterr().out


def test_offset_couplings_and_a_locked_axis_between_driven_ones_match_opensim(tmp_path):
    """A coupled rotation that is not 0 at 0 (0.3 x flexion + 0.25 rad) after a coordinate
    locked at 0.1 rad between it and the flexion, and a spline translation not 0 at 0: the
    bodies sit where OpenSim puts them (the rotation is linear: exact; the spline's quartic fit
    within 0.1 mm) and the muscles' lengths agree."""
    path = _limb(tmp_path / "limb.osim", None, coupled=True, offsets=True)
    converted, model = _converted(path)
    assert "knee_varus" not in converted.coordinates and model.neq == 2
    osim_model = load_osim(path)
    poses = random_poses(osim_model, list(converted.coordinates), 40, seed=3)
    bodies, muscles = compare(osim_model, model, poses)
    assert bodies.error_m.max() < 1e-4
    summary = summarise(muscles).set_index("muscle")
    assert summary.length_max_mm.max() < 0.1
    exact = _limb(tmp_path / "exact.osim", None, coupled=True, offsets=True, spline=False)
    converted, model = _converted(exact)
    bodies, muscles = compare(load_osim(exact), model, poses)
    assert bodies.error_m.max() < 1e-9 and model.neq == 1  # linear coupling: exact
    assert summarise(muscles).length_max_mm.max() < 1e-6


@pytest.mark.parametrize("function", ["linear", "spline"])
def test_a_coordinate_coupler_constraint_becomes_a_joint_equality(tmp_path, function):
    """The knee's varus made a function of its flexion by a CoordinateCouplerConstraint (as
    the patella and knee translations of the common lower-limb models are): 0.2 x + 0.05 rad,
    or a spline through it plus a curve. Poses that obey the constraint put the bodies where
    OpenSim does: exactly for the linear function, within the quartic fit for the spline."""
    path = _limb(tmp_path / "limb.osim", None, coupled=True, spline=False)
    model = opensim.Model(str(path))
    if function == "linear":
        law = opensim.LinearFunction(0.2, 0.05)
    else:
        law = opensim.SimmSpline()
        for x in np.linspace(-2.0, 0.2, 10):
            law.addPoint(float(x), float(0.2 * x + 0.05 + 0.02 * np.sin(2 * x)))
    names = opensim.ArrayStr()
    names.append("knee_flexion")
    constraint = opensim.CoordinateCouplerConstraint()
    constraint.setName("varus_follows_flexion")
    constraint.setIndependentCoordinateNames(names)
    constraint.setDependentCoordinateName("knee_varus")
    constraint.setFunction(law)
    model.addConstraint(constraint)
    model.finalizeConnections()
    model.printToXML(str(path))
    converted, mujoco_model = _converted(path)
    note = next(n for n in converted.notes if "varus_follows_flexion" in n)
    assert "knee_varus = f(knee_flexion)" in note
    assert ("exact (linear)" in note) == (function == "linear")
    osim_model = load_osim(path)
    free = [c for c in converted.coordinates if c != "knee_varus"]
    poses = random_poses(osim_model, free, 30, seed=4)
    poses["knee_varus"] = [law.calcValue(opensim.Vector(1, float(q))) for q in poses.knee_flexion]
    bodies, _ = compare(osim_model, mujoco_model, poses)
    assert bodies.error_m.max() < (1e-9 if function == "linear" else 1e-4)


def _knee_and_extensor(name: str):
    """A thigh welded to ground, a shank on a pin knee about z (knee_angle, -1.5 to 0 rad) and
    an extensor from the thigh's front to the shank's (not yet added to the model)."""
    model, thigh, shank = _thigh_and_shank(name)
    model.addJoint(opensim.WeldJoint("hip", model.getGround(), opensim.Vec3(0, 1, 0),
                                     opensim.Vec3(0, 0, 0), thigh, opensim.Vec3(0, 0, 0),
                                     opensim.Vec3(0, 0, 0)))
    knee = opensim.PinJoint("knee", thigh, opensim.Vec3(0, -0.4, 0), opensim.Vec3(0, 0, 0),
                            shank, opensim.Vec3(0, 0, 0), opensim.Vec3(0, 0, 0))
    model.addJoint(knee)
    knee.upd_coordinates(0).setName("knee_angle")
    knee.upd_coordinates(0).setRangeMin(-1.5)
    knee.upd_coordinates(0).setRangeMax(0.0)
    muscle = opensim.Millard2012EquilibriumMuscle("extensor", 1500.0, 0.12, 0.25, 0.1)
    muscle.addNewPathPoint("origin", thigh, opensim.Vec3(0.03, -0.1, 0.0))
    muscle.addNewPathPoint("insertion", shank, opensim.Vec3(0.03, -0.15, 0.0))
    return model, thigh, shank, muscle


def _planar_knee(path: Path, wraps: int = 2, ellipsoid: tuple | None = None,
                 quadrant: str = "+x") -> Path:
    """A planar knee (a pin about z) with an extensor round the front of two z cylinders, one on
    the thigh above the knee and one on the shank below it (``wraps=1``: the thigh's alone;
    ``ellipsoid``: the thigh's is an ellipsoid of these semi-axes (m), on ``quadrant``)."""
    model, thigh, shank, muscle = _knee_and_extensor("knee")
    for body, name, y, radius in ((thigh, "femur_wrap", -0.36, 0.04),
                                  (shank, "tibia_wrap", -0.05, 0.035))[:wraps]:
        if ellipsoid and body is thigh:
            cylinder = opensim.WrapEllipsoid()
            cylinder.set_dimensions(opensim.Vec3(*ellipsoid))
        else:
            cylinder = opensim.WrapCylinder()
            cylinder.set_radius(radius)
            cylinder.set_length(0.2)
        cylinder.setName(name)
        cylinder.set_translation(opensim.Vec3(0.0, y, 0.0))
        cylinder.set_quadrant(quadrant)
        body.addWrapObject(cylinder)
        muscle.getGeometryPath().addPathWrap(cylinder)
    model.addForce(muscle)
    return _written(model, path)


def _cuts_femur_cylinder(path: Path, angle: float) -> bool:
    """Whether OpenSim's extensor path at knee ``angle`` runs closer to the femur cylinder's axis
    than its radius (0.04 m) on a straight run: OpenSim wraps one object after the other, so a
    later wrap can pull the path back through an earlier one."""
    model = opensim.Model(str(path))
    state = model.initSystem()
    model.getCoordinateSet().get("knee_angle").setValue(state, angle)
    model.realizePosition(state)
    current = model.getMuscles().get("extensor").getGeometryPath().getCurrentPath(state)
    thigh = model.getBodySet().get("thigh")
    points = []
    for index in range(current.getSize()):
        local = model.getGround().findStationLocationInAnotherFrame(
            state, current.get(index).getLocationInGround(state), thigh)
        points.append(np.array([local.get(0), local.get(1)]))
    axis = np.array([0.0, -0.36])
    runs = [(a, b) for a, b in zip(points, points[1:])]
    closest = min(np.linalg.norm(a + np.clip(np.dot(axis - a, b - a) / np.dot(b - a, b - a), 0, 1)
                                 * (b - a) - axis) for a, b in runs)
    return bool(closest < 0.04 - 1e-3)  # a wrap point itself lies on the surface


def test_two_wraps_on_one_segment_become_a_wrapping_chain(tmp_path):
    """Two parallel cylinders on the extensor's one segment: a MuJoCo wrapping chain in
    OpenSim's order (non-parallel ones keep the first, noted). Straight, the length is OpenSim's;
    flexed, the chain is never shorter than the path round the femur cylinder alone (an obstacle
    only lengthens a taut path), while OpenSim's own path there cuts through the femur cylinder,
    which is why the two differ (by up to 17 mm at 1.5 rad)."""
    path = _planar_knee(tmp_path / "knee.osim")
    converted, model = _converted(path)
    assert any("wrapping chain" in n for n in converted.notes)
    tendon = model.tendon("extensor_tendon").id
    start, count = model.tendon_adr[tendon], model.tendon_num[tendon]
    assert list(model.wrap_type[start:start + count]).count(mujoco.mjtWrap.mjWRAP_CYLINDER) == 2
    osim_model = load_osim(path)
    poses = pd.DataFrame({"knee_angle": np.linspace(-1.5, 0.0, 16)})
    _, chain = compare(osim_model, model, poses)
    _, one_model = _converted(_planar_knee(tmp_path / "one.osim", wraps=1))
    _, femur_only = compare(osim_model, one_model, poses)
    ours = chain[chain.muscle == "extensor"].mujoco_length_m.to_numpy()
    first = femur_only[femur_only.muscle == "extensor"].mujoco_length_m.to_numpy()
    theirs = chain[chain.muscle == "extensor"].opensim_length_m.to_numpy()
    assert abs(ours[-1] - theirs[-1]) < 1e-6  # straight: both paths the same
    assert np.all(ours >= first - 1e-9) and ours[0] > first[0] + 1e-3
    assert _cuts_femur_cylinder(path, -1.5) and not _cuts_femur_cylinder(path, 0.0)
    tilted = opensim.Model(str(path))
    opensim.WrapCylinder.safeDownCast(tilted.getBodySet().get("shank").getWrapObjectSet().get(
        "tibia_wrap")).set_xyz_body_rotation(opensim.Vec3(0.3, 0.0, 0.0))
    tilted.finalizeConnections()
    tilted.printToXML(str(tmp_path / "tilted.osim"))
    notes = osim_to_spec(tmp_path / "tilted.osim").notes
    assert any("wrap 'tibia_wrap' shares a segment with 'femur_wrap'; left out" in n for n in notes)


def test_an_ellipsoid_stand_in_takes_its_quadrant_in_the_ellipsoids_own_frame(tmp_path):
    """An ellipsoid long along y becomes a cylinder along y (the rule); its "+z" quadrant's side
    site lies 1.5 radii along the ellipsoid's own +z from its centre (hand-computed), and a
    quadrant along the cylinder's own axis picks no side (no site)."""
    path = _planar_knee(tmp_path / "knee.osim", 1, ellipsoid=(0.03, 0.2, 0.03), quadrant="+z")
    spec = osim_to_spec(path).spec
    assert np.allclose(spec.site("femur_wrap_side").pos, [0.0, -0.36, 1.5 * 0.03])
    geom = spec.geom("femur_wrap")
    assert geom.type == mujoco.mjtGeom.mjGEOM_CYLINDER and geom.size[0] == pytest.approx(0.03)
    axis = np.zeros(9)
    mujoco.mju_quat2Mat(axis, np.asarray(geom.quat, float))
    assert np.allclose(np.abs(axis.reshape(3, 3)[:, 2]), [0, 1, 0])  # its z axis along y
    along = _planar_knee(tmp_path / "along.osim", 1, ellipsoid=(0.03, 0.2, 0.03), quadrant="y")
    assert "femur_wrap_side" not in {s.name for s in osim_to_spec(along).spec.sites}


def test_ellipsoid_stand_ins_are_chosen_by_length_against_opensim(tmp_path, capsys):
    """An elliptical knee (semi-axes 25 and 60 mm across, long along the knee's axis): the
    stand-in chosen over random poses is no further from OpenSim's lengths than the rule's
    cylinder over other poses, within the 5 mm goal, and the import prints each muscle's error."""
    path = _planar_knee(tmp_path / "knee.osim", 1, ellipsoid=(0.025, 0.06, 0.2))
    osim_model = load_osim(path)
    chosen = choose_stand_ins(path, random_poses(osim_model, ["knee_angle"], 20, seed=3), "20")
    stand_in, reason = chosen["femur_wrap"]
    assert "extensor" in reason and "mm" in reason
    poses = pd.DataFrame({"knee_angle": np.linspace(-1.5, 0.0, 31)})
    errors = {}
    for name, given in (("rule", None), ("chosen", chosen)):
        converted = osim_to_spec(path, stand_ins=given)
        set_length_ranges(converted.spec, 20)
        _, lengths = compare(osim_model, converted.spec.compile(), poses)
        errors[name] = summarise(lengths).set_index("muscle").loc["extensor", "length_rms_mm"]
    assert errors["chosen"] <= errors["rule"] + 1e-6 and errors["chosen"] < 5.0, errors
    assert import_main(["osim", str(path), "--out-tables", str(tmp_path / "t"), "--out-specs",
                        str(tmp_path / "s"), "--stand-ins", "chosen", "--random-poses", "20",
                        "--length-samples", "20"]) == 0
    printed = capsys.readouterr()
    assert f"approximated by {stand_in.describe()}; chosen of" in printed.out
    assert "stand-ins: trying 13 for 'femur_wrap' (extensor)" in printed.err  # progress
    assert exit_status(import_main, ["osim", str(path), "--out-tables", str(tmp_path / "t2"),
                                     "--out-specs", str(tmp_path / "s2"), "--stand-ins", "chosen",
                                     "--torus-via-points"]) == 2


def _ring_knee(path: Path) -> Path:
    """The planar knee with its extensor through a torus on the thigh (inner radius 10 mm,
    axis along the thigh, 10 mm in front of the straight path at full extension)."""
    model, thigh, shank, muscle = _knee_and_extensor("ring")
    torus = opensim.WrapTorus()
    torus.setName("ansa")
    torus.set_inner_radius(0.01)
    torus.set_outer_radius(0.03)
    torus.set_translation(opensim.Vec3(0.04, -0.36, 0.0))
    torus.set_xyz_body_rotation(opensim.Vec3(np.pi / 2, 0, 0))
    thigh.addWrapObject(torus)
    muscle.getGeometryPath().addPathWrap(torus)
    model.addForce(muscle)
    return _written(model, path)


def test_a_torus_stand_in_is_chosen_by_length_against_opensim(tmp_path):
    """Through a ring: left out (the rule), the path is up to 64 mm shorter than OpenSim's; a
    via point at the centre forces it 5 mm off the ring's edge; a sphere of the inner radius
    wrapped from inside (side site at its centre) lets it pass where OpenSim's does. The chosen
    stand-in is the one closest to OpenSim over other poses than those it was chosen on."""
    path = _ring_knee(tmp_path / "ring.osim")
    osim_model = load_osim(path)
    chosen = choose_stand_ins(path, random_poses(osim_model, ["knee_angle"], 12, seed=5), "12")
    assert chosen["ansa"][0].kind == "ring" and chosen["ansa"][0].radius_m == pytest.approx(0.01)
    poses = pd.DataFrame({"knee_angle": np.linspace(-1.5, 0.0, 16)})
    errors = {}
    for name, given in (("rule", None), ("via", {"ansa": (StandIn("via_point"), "")}),
                        ("chosen", chosen)):
        converted = osim_to_spec(path, stand_ins=given)
        set_length_ranges(converted.spec, 20)
        _, lengths = compare(osim_model, converted.spec.compile(), poses)
        errors[name] = summarise(lengths).length_rms_mm.iloc[0]
    assert errors["chosen"] < 5.0 < errors["via"] < errors["rule"], errors


def test_jumps_of_opensims_own_path_are_found_between_motion_frames():
    """Hand-made lengths (m): MuJoCo's smooth, OpenSim's the same but 0.43 m longer over frames
    10-12 (its wrapping failing); a real change of both together is no jump; a motion that
    starts inside a jump is flagged at its start, not everywhere else."""
    mujoco_m = 0.4 + 0.05 * np.sin(np.linspace(0, 3, 30))
    opensim_m = mujoco_m.copy()
    opensim_m[10:13] += 0.43
    assert np.flatnonzero(opensim_jumps(opensim_m, mujoco_m)).tolist() == [10, 11, 12]
    moving = mujoco_m.copy()
    moving[20:] += 0.03  # both lengthen by 30 mm in one frame: no jump of OpenSim's alone
    assert not opensim_jumps(moving, moving).any()
    opensim_m = mujoco_m.copy()
    opensim_m[:4] += 0.2
    assert np.flatnonzero(opensim_jumps(opensim_m, mujoco_m)).tolist() == [0, 1, 2, 3]
    frame = pd.DataFrame({"muscle": "m", "opensim_length_m": opensim_m,
                          "mujoco_length_m": mujoco_m})
    row = summarise(frame, ordered=True).iloc[0]
    assert row.opensim_jump_frames == 4 and row.length_rms_mm_outside_jumps == pytest.approx(0)
    assert row.length_rms_mm == pytest.approx(1000 * np.sqrt(4 * 0.2 ** 2 / 30))


def test_a_function_of_two_coordinates_is_refused_by_name(tmp_path):
    path = _limb(tmp_path / "limb.osim", None)
    text = path.read_text().replace("<coordinates>knee_varus</coordinates>",
                                    "<coordinates>knee_varus knee_flexion</coordinates>", 1)
    path.write_text(text)
    with pytest.raises(UnsupportedModelError, match=r"joint 'knee'.*2 coordinates"):
        osim_to_spec(path)


def test_rankin_imports_into_tables_that_build_and_match_opensim(tmp_path, capsys):
    tables, specs, report = tmp_path / "tables", tmp_path / "specs", tmp_path / "report"
    assert import_main(["osim", str(RANKIN_OSIM), "--out-tables", str(tables), "--out-specs", str(specs),
                        "--group", "R_femur=leg", "--length-samples", "200", "--report",
                        str(report), "--motion", str(WALK), "--random-poses", "5",
                        "--stand-ins", "chosen"]) == 0
    out = capsys.readouterr().out
    for fragment in ("34 muscles", "9 motors", "WrapTorus", "ellipsoid", "moving path point",
                     "locked in OpenSim", "chosen of 13 stand-ins", "R_ILa "):
        assert fragment in out
    model = build_model("full", load_source(tables, specs))
    assert model.nu == 43 and model.body_mass.sum() == pytest.approx(78.64, abs=0.01)
    muscles = pd.read_csv(tables / "muscles.csv").set_index("name")
    written = {m.get("name"): float(m.find("optimal_fiber_length").text)
               for m in ElementTree.parse(RANKIN_OSIM).iter("Millard2012EquilibriumMuscle")
               if m.get("name") != "default"}  # <defaults> holds a template
    for name, length in written.items():
        assert muscles.loc[name, "optimal_fiber_length_m"] == pytest.approx(length)
    # the model built from the written tables, against OpenSim over part of the walk
    osim_model = load_osim(RANKIN_OSIM)
    translational = {c.getName() for c in osim_model.getCoordinateSet() if c.getMotionType() == 2}
    joints = [model.joint(i).name for i in range(model.njnt)]
    poses = read_mot(WALK, translational)[joints].iloc[::30]
    bodies, lengths = compare(osim_model, model, poses)
    assert bodies.error_m.max() < 1e-9
    summary = summarise(lengths).set_index("muscle")
    unwrapped = [m.getName() for m in osim_model.getMuscles()
                 if m.getGeometryPath().getWrapSet().getSize() == 0
                 and m.getName() != "R_FCM"]  # R_FCM's moving points are fixed (noted)
    assert len(unwrapped) >= 5
    assert summary.loc[unwrapped, "length_rms_mm"].max() < 1.0
    assert summary.loc[unwrapped, "moment_arm_rms_mm"].max() < 1.0
    wrapped = summary.drop(index=unwrapped)
    misses = set(wrapped.index[wrapped.length_rms_mm >= 5.0])
    # measured: all but the torus's two muscles and R_FCM (the rule's ellipsoids: 24 of 29)
    assert misses <= {"R_ILFBa", "R_ILFBp", "R_FCM"} and len(wrapped) == 29, misses
    validation = pd.read_csv(report / "validation.csv")
    assert set(validation.poses) >= {"Ostrich_Walk"} and len(validation.muscle.unique()) == 34
    assert (report / "validation.png").exists()
    # each muscle that misses the 5 mm goal over the walk has its reason in the report: an
    # approximation of its path that the import names
    walk = validation[validation.poses == "Ostrich_Walk"].set_index("muscle")
    missing = walk[walk.length_rms_mm >= 5.0]
    assert len(missing) and missing.approximations.fillna("").str.len().gt(0).all(), missing
    assert "moving path point" in walk.loc["R_FCM", "approximations"]
    # R_ILFBa's 0.1 m: OpenSim's own path over its torus jumps by 0.43 m at some walk frames
    assert walk.loc["R_ILFBa", "opensim_jump_frames"] > 0
    assert walk.loc["R_ILFBa", "length_rms_mm_outside_jumps"] < walk.loc["R_ILFBa", "length_rms_mm"] / 3


def test_read_mot_converts_degrees_and_names_bad_files(tmp_path):
    frame = read_mot(WALK, {"pelvis_tx", "pelvis_ty", "pelvis_tz"})
    raw = pd.read_csv(WALK, sep=r"\s+", skiprows=6)
    assert np.allclose(frame.R_knee_angle, np.radians(raw.R_knee_angle))
    assert np.allclose(frame.pelvis_ty, raw.pelvis_ty)
    bad = tmp_path / "bad.mot"
    bad.write_text("name\nendheader\ntime\ta\n0.0\t1.0\n0.1\n")
    with pytest.raises(OsimError, match=r"bad.mot, line 5: 1 values for 2 columns"):
        read_mot(bad)
    bad.write_text("no header here\n")
    with pytest.raises(OsimError, match="endheader"):
        read_mot(bad)


def test_import_osim_refuses_bad_input_and_writes_nothing(tmp_path, refused):
    tables, specs = tmp_path / "tables", tmp_path / "specs"
    refused(exit_status(import_main, ["osim", str(tmp_path / "none.osim"), "--out-tables", str(tables),
                         "--out-specs", str(specs)]), "none.osim: file not found")
    (tmp_path / "junk.osim").write_text("<OpenSimDocument><Model>")
    refused(exit_status(import_main, ["osim", str(tmp_path / "junk.osim"), "--out-tables", str(tables),
                         "--out-specs", str(specs)]), "junk.osim: OpenSim cannot load it")
    refused(exit_status(import_main, ["osim", str(RANKIN_OSIM)]), "required: --out-tables, --out-specs")
    assert not tables.exists() and not specs.exists()


def test_an_opensim_motion_becomes_a_clip_whose_bodies_match_opensim(tmp_path, capsys):
    tables, specs = tmp_path / "tables", tmp_path / "specs"
    assert import_main(["osim", str(RANKIN_OSIM), "--out-tables", str(tables), "--out-specs", str(specs),
                        "--length-samples", "50"]) == 0
    clip_path = tmp_path / "walk.npz"
    assert import_main(["mot", str(WALK), "--tables", str(tables), "--specs", str(specs),
                        "--out-file", str(clip_path)]) == 0
    assert "frames at 40 Hz" in capsys.readouterr().out
    with np.load(clip_path) as clip:
        qpos, xipos, names = clip["qpos"], clip["xipos"], list(clip["body_names"])
        joints, timestep = list(clip["joint_names"]), float(clip["timestep_s"])
    assert timestep == 0.025
    osim_model = load_osim(RANKIN_OSIM)
    state = osim_model.initSystem()
    motion = read_mot(WALK, {"pelvis_tx", "pelvis_ty", "pelvis_tz"})
    for frame in (0, 10, 30):
        row = motion.iloc[(motion.time_s - (motion.time_s.iloc[0] + frame * timestep)).abs().argmin()]
        assert np.allclose(qpos[frame], row[joints].to_numpy(float), atol=1e-9)
        for joint in joints:
            osim_model.getCoordinateSet().get(joint).setValue(state, float(row[joint]), False)
        osim_model.realizePosition(state)
        for body in osim_model.getBodySet():
            com = body.findStationLocationInGround(state, body.getMassCenter())
            assert np.allclose(xipos[frame, names.index(body.getName())],
                               [com.get(i) for i in range(3)], atol=1e-9)
    # never over an existing clip
    assert import_main(["mot", str(WALK), "--tables", str(tables), "--specs", str(specs),
                        "--out-file", str(clip_path)]) == 2


def test_committed_rankin_model_and_clips_agree():
    from workbench.clips import load_clip

    root = RANKIN_OSIM.parents[2] / "models" / "rankin2016"
    model = build_model("full", load_source(root / "tables", root / "specs"))
    data = mujoco.MjData(model)
    for name, seconds in (("rankin2016_walk", 1.35), ("rankin2016_run", 0.75)):
        clip = load_clip(name, "Rankin2016_Ostrich")
        assert clip.duration_s == pytest.approx(seconds) and clip.joint_names == tuple(
            model.joint(i).name for i in range(model.njnt))
        data.qpos[:] = clip.qpos[10]
        mujoco.mj_kinematics(model, data)
        assert np.allclose(data.xipos[1:], clip.xipos[10], atol=1e-12)


def test_static_optimisation_runs_on_the_imported_bird_with_y_up(tmp_path):
    from workbench.inverse.stage import StaticOptimizationConfig, run

    root = RANKIN_OSIM.parents[2] / "models" / "rankin2016"
    result = run(StaticOptimizationConfig(clip="rankin2016_walk", tables=root / "tables",
                                          specs=root / "specs", feet=["R_pes", "L_pes"],
                                          stance_height_m=0.2))
    assert result.stance.any(axis=0).all()  # each foot has a stance phase
    up = result.contact_forces[..., 1]  # OpenSim's y is up; gravity along -y
    assert (up >= -1e-6).all() and up[result.stance].max() > 100.0
    assert np.abs(result.contact_forces[..., 2][~result.stance]).max() == 0.0
    weight = 78.64 * 9.80665
    assert np.median(np.linalg.norm(result.residuals[:, :3], axis=1)) < 0.2 * weight


def test_stance_from_the_clip_finds_rankins_walking_duty_factor():
    from workbench.inverse.stage import StaticOptimizationConfig, run

    root = RANKIN_OSIM.parents[2] / "models" / "rankin2016"
    result = run(StaticOptimizationConfig(clip="rankin2016_walk", tables=root / "tables",
                                          specs=root / "specs", feet=["R_pes", "L_pes"],
                                          stance_from_clip=True))
    # Rankin et al. report a duty factor of 0.66 for this walk (1.2 m/s); the clip is 1.35 s,
    # about one stride, so its stance fraction is near but not exactly the duty factor
    assert 0.5 < result.stance.mean(axis=0).min() and result.stance.mean(axis=0).max() < 0.75


def test_the_coordinates_a_path_crosses_come_from_the_models_structure(tmp_path):
    """``crossed_coordinates`` on the small limb with a ground-to-shank muscle, a muscle on the
    shank alone and a thigh muscle whose moving point follows the knee, and the hip tied to the
    knee's flexion by a coupler in a copy: the sets by hand; on that limb and on Rankin's
    ostrich, OpenSim's own moment arms about every coordinate left out are below 1e-9 m."""
    from workbench.opensim.crossings import crossed_coordinates

    model = opensim.Model(str(_limb(tmp_path / "limb.osim", special_points=True)))
    thigh, shank = model.getBodySet().get("thigh"), model.getBodySet().get("shank")
    hip = model.getJointSet().get("hip").get_coordinates(0).getName()
    for name, points in (("biarticular", ((model.getGround(), 0.1), (shank, -0.1))),
                         ("shank_only", ((shank, -0.05), (shank, -0.2)))):
        muscle = opensim.Millard2012EquilibriumMuscle(name, 300.0, 0.1, 0.1, 0.0)
        for index, (body, y) in enumerate(points):
            muscle.addNewPathPoint(f"{name}_{index}", body, opensim.Vec3(0.03, y, 0.0))
        model.addForce(muscle)
    follower = opensim.Millard2012EquilibriumMuscle("follower", 300.0, 0.1, 0.1, 0.0)
    follower.addNewPathPoint("follower_0", thigh, opensim.Vec3(0.03, -0.05, 0.0))
    moving = opensim.MovingPathPoint()
    moving.setName("follower_1")
    moving.setParentFrame(thigh)
    flexion = model.getCoordinateSet().get("knee_flexion")
    for axis, (slope, value) in zip("XYZ", ((0.02, 0.03), (0.0, -0.1), (0.0, 0.0))):
        getattr(moving, f"set_{axis.lower()}_location")(opensim.LinearFunction(slope, value))
        getattr(moving, f"set{axis}Coordinate")(flexion)
    follower.updGeometryPath().updPathPointSet().adoptAndAppend(moving)
    model.addForce(follower)
    model.finalizeConnections()
    knee = {"knee_flexion", "knee_varus"}
    crossed = crossed_coordinates(model)
    assert crossed == {"extensor": knee, "flexor": knee, "special": knee,
                       "biarticular": knee | {hip}, "shank_only": set(),
                       "follower": {"knee_flexion"}}
    names = opensim.ArrayStr()
    names.append("knee_flexion")
    coupler = opensim.CoordinateCouplerConstraint()
    coupler.setName("hip_follows_knee")
    coupler.setIndependentCoordinateNames(names)
    coupler.setDependentCoordinateName(hip)
    coupler.setFunction(opensim.LinearFunction(0.5, 0.0))
    coupled = opensim.Model(model)
    coupled.addConstraint(coupler)
    coupled.finalizeConnections()
    assert crossed_coordinates(coupled)["follower"] == {"knee_flexion", hip}
    # Rankin's muscles are the right leg's: none crosses the pelvis's or the left leg's
    rankin_model = load_osim(RANKIN_OSIM)
    rankin = crossed_coordinates(rankin_model)
    assert len(rankin) == 34 and all(names and not any(n.startswith(("pelvis", "L_"))
                                                       for n in names) for names in rankin.values())
    for osim_model, sets in ((model, crossed), (rankin_model, rankin)):
        state, coordinates = osim_model.initSystem(), osim_model.getCoordinateSet()
        names = [coordinates.get(i).getName() for i in range(coordinates.getSize())]
        for _, pose in random_poses(osim_model, names, 3, seed=2).iterrows():
            _opensim_pose(osim_model, state, pose)
            for muscle in osim_model.getMuscles():
                left_out = [n for n in names if n not in sets[muscle.getName()]]
                arms = [muscle.getGeometryPath().computeMomentArm(state, coordinates.get(n))
                        for n in left_out]
                assert np.abs(arms).max(initial=0.0) < 1e-9, (muscle.getName(), left_out, arms)
