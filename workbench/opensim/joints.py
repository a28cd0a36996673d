"""OpenSim joints' transform axes, for ``osim_import``.

Each axis of a CustomJoint's SpatialTransform (or of a Pin/Slider/Weld joint)
is constant, the identity of one coordinate (a MuJoCo joint named after it),
or a function of one coordinate: a *coupled* axis, which becomes a MuJoCo joint
of its own tied to the coordinate's joint by a joint equality constraint,
``q_axis = p(q_coordinate) - f(0)`` with ``p`` a polynomial of degree <= 4 fitted
to the function over the coordinate's range (exact for a LinearFunction; the
fit error is noted otherwise) and ``f(0)`` built into the body's placement (a
translation's into its position, a rotation's into its orientation, see
``rotation_frames``).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from workbench.build.spec_rows import UnsupportedModelError
from workbench.osim_files import vec3

FIT_POINTS = 201
FIT_DEGREE = 4  # MuJoCo's joint coupling is a quartic


def axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    quat = np.zeros(4)
    mujoco.mju_axisAngle2Quat(quat, axis / np.linalg.norm(axis), angle)
    matrix = np.zeros(9)
    mujoco.mju_quat2Mat(matrix, quat)
    return matrix.reshape(3, 3)


def pose(transform) -> tuple[np.ndarray, np.ndarray]:
    """(position, rotation matrix) of a SimTK Transform."""
    rotation = transform.R()
    return vec3(transform.p()), np.array([[rotation.get(i, j) for j in range(3)] for i in range(3)])


def xyz_body_fixed(angles) -> np.ndarray:
    """The rotation of body-fixed x, y, z turns (OpenSim's ``xyz_body_rotation``)."""
    out = np.eye(3)
    for axis, angle in zip(np.eye(3), angles):
        out = out @ axis_rotation(axis, float(angle))
    return out


def polynomial_range(coefficients: np.ndarray, low: float, high: float) -> list[float]:
    """The range of a coupling polynomial over a coordinate's [``low``, ``high``] (clipped to
    ±π), a coupled joint's limits."""
    values = np.polynomial.polynomial.polyval(
        np.linspace(max(low, -np.pi), min(high, np.pi), 101), coefficients)
    return [float(values.min()), float(values.max()) + 1e-9]


def add_joint_coupling(spec, name: str, coupled: str, driver: str,
                       coefficients: np.ndarray) -> None:
    """A MuJoCo joint equality ``name``: joint ``coupled`` = the quartic ``coefficients``
    (a0..a4) of joint ``driver`` (both measured from 0, MuJoCo's reference pose)."""
    equality = spec.add_equality(name=name, type=mujoco.mjtEq.mjEQ_JOINT, name1=coupled,
                                 name2=driver)
    data = list(equality.data)
    data[:5] = np.asarray(coefficients, float).tolist()
    equality.data = data


@dataclass
class Axis:
    kind: str  # "rotation" or "translation"
    axis: np.ndarray
    coordinate: str | None  # None: constant
    value: float  # the constant, or a coupled function's value at 0
    name: str = ""  # the transform axis (rotation1 ... translation3)
    polynomial: np.ndarray | None = None  # coupled: coefficients a0..a4, a0 = p(0) - f(0)
    fit_error: float = 0.0




def transform_axes(joint, opensim, locked: dict[str, float], ranges: dict) -> list[Axis]:
    """The joint's axes (see module docstring); a locked coordinate counts as a constant."""
    name = joint.getConcreteClassName()
    if name == "CustomJoint":
        transform = opensim.CustomJoint.safeDownCast(joint).getSpatialTransform()
        axes = [_custom_axis(joint, transform.getTransformAxis(k), k, opensim, ranges)
                for k in range(6)]
        return [Axis(a.kind, a.axis, None, locked[a.coordinate], a.name)
                if a.coordinate in locked and a.polynomial is None else a for a in axes]
    coordinates = [joint.get_coordinates(i).getName() for i in range(joint.numCoordinates())]
    if name == "PinJoint":
        return [Axis("rotation", np.array([0.0, 0.0, 1.0]), coordinates[0], 0.0, "rotation1")]
    if name == "SliderJoint":
        return [Axis("translation", np.array([1.0, 0.0, 0.0]), coordinates[0], 0.0, "translation1")]
    if name == "WeldJoint":
        return []
    raise UnsupportedModelError(f"joint {joint.getName()!r}: {name} is not supported "
                                "(CustomJoint, PinJoint, SliderJoint and WeldJoint are)")


def _custom_axis(joint, transform_axis, index: int, opensim, ranges: dict) -> Axis:
    kind = "rotation" if index < 3 else "translation"
    axis, label = vec3(transform_axis.getAxis()), transform_axis.getName()
    names = transform_axis.getCoordinateNamesInArray()
    coordinates = [names.get(i) for i in range(names.getSize())]
    function = transform_axis.get_function()
    form = function.getConcreteClassName()
    if form == "Constant" or not coordinates:
        value = opensim.Constant.safeDownCast(function).getValue() if form == "Constant" else 0.0
        return Axis(kind, axis, None, float(value), label)
    if len(coordinates) != 1:
        raise UnsupportedModelError(f"joint {joint.getName()!r}, {label}: a function of "
                                    f"{len(coordinates)} coordinates is not supported")
    if form == "LinearFunction":
        linear = opensim.LinearFunction.safeDownCast(function)
        slope, intercept = linear.getSlope(), linear.getIntercept()
        if slope == 1.0 and intercept == 0.0:
            return Axis(kind, axis, coordinates[0], 0.0, label)
        return Axis(kind, axis, coordinates[0], intercept, label,
                    np.array([0.0, slope, 0.0, 0.0, 0.0]))
    coefficients, error = quartic(function, opensim, *ranges[coordinates[0]])
    at_zero = float(function.calcValue(opensim.Vector(1, 0.0)))
    coefficients[0] -= at_zero
    return Axis(kind, axis, coordinates[0], at_zero, label, coefficients, error)


def quartic(function, opensim, low: float, high: float) -> tuple[np.ndarray, float]:
    """Coefficients a0..a4 of the quartic in one coordinate that fits the OpenSim ``function``
    over [``low``, ``high``] (clipped to ±π), and its largest error there (0 for a
    LinearFunction, represented exactly)."""
    if function.getConcreteClassName() == "LinearFunction":
        linear = opensim.LinearFunction.safeDownCast(function)
        return np.array([linear.getIntercept(), linear.getSlope(), 0.0, 0.0, 0.0]), 0.0
    x = np.linspace(max(low, -np.pi), min(high, np.pi), FIT_POINTS)
    y = np.array([function.calcValue(opensim.Vector(1, float(v))) for v in x])
    coefficients = np.polynomial.polynomial.polyfit(x, y, FIT_DEGREE)
    return coefficients, float(np.abs(np.polynomial.polynomial.polyval(x, coefficients) - y).max())


def coupler(constraint, opensim, ranges: dict) -> tuple[str, str, np.ndarray, float]:
    """A CoordinateCouplerConstraint (dependent = f(independent)) as (dependent, independent,
    the quartic's coefficients, its largest error); MuJoCo's joint equality holds one
    independent joint, so a function of several is refused by name."""
    names = constraint.getIndependentCoordinateNames()
    independent = [names.get(i) for i in range(names.getSize())]
    if len(independent) != 1:
        raise UnsupportedModelError(f"constraint {constraint.getName()!r}: a coupling to "
                                    f"{len(independent)} coordinates is not supported (one is)")
    coefficients, error = quartic(constraint.getFunction(), opensim, *ranges[independent[0]])
    return constraint.getDependentCoordinateName(), independent[0], coefficients, error


def rotation_frames(rotations: list[Axis]) -> tuple[np.ndarray, np.ndarray, list]:
    """The joint's rotations as MuJoCo hinges: the constant rotation before the first driven
    one (``leading``), the constant rotation moved past the last (``trailing``) and each driven
    rotation's axis in the joint's frame after ``leading`` (None for a constant one).

    OpenSim turns the child by R1 R2 R3, each about its axis in the frame the ones before turned
    (as MuJoCo's hinges of one body do). A constant turn C standing before a driven one moves
    past it by turning that one's axis: C R(a, t) = R(C a, t) C. So constants anywhere (a locked
    coordinate between driven ones) and a coupled rotation that is not 0 at 0 (its value at 0,
    R(a, f(q)) = R(a, f(q) - f(0)) R(a, f(0))) all end in ``trailing``, which the child frame
    takes; the hinges stay exact."""
    driven = [i for i, a in enumerate(rotations) if a.coordinate is not None]
    first = driven[0] if driven else len(rotations)
    leading, pending, axes = np.eye(3), np.eye(3), []
    for index, item in enumerate(rotations):
        if item.coordinate is None:
            axes.append(None)
            if item.value == 0.0:
                continue
            if index < first:
                leading = leading @ axis_rotation(item.axis, item.value)
            else:
                pending = pending @ axis_rotation(item.axis, item.value)
            continue
        axes.append(pending @ item.axis)
        if item.polynomial is not None and item.value != 0.0:  # the coupled turn's value at 0
            pending = pending @ axis_rotation(item.axis, item.value)
    return leading, pending, axes
