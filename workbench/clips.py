"""Motion clips: joint trajectories with the body poses they produce, by name.

A clip file (``clips/<model>/<name>.npz``) holds:

- ``qpos`` (frames, nq) and ``qvel`` (frames, nv): joint positions (m, rad)
  and velocities (m/s, rad/s), columns in the order of ``joint_names``;
- ``body_names`` (B,), ``xipos`` (frames, B, 3) and ``ximat`` (frames, B, 3, 3):
  each body's inertial-frame position (m) and orientation in the world frame;
- ``timestep_s``: seconds between frames (0.025: 40 Hz).

Bodies are stored by name, so a task pairs the right bodies even if a model's
body order changes. ``import_ostrichrl_clips`` converts the published
OstrichRL clips (``.npy`` per quantity, bodies by position from body 2 on).
"""

from __future__ import annotations

import dataclasses
import io
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from workbench.errors import WorkbenchError
from workbench.kinematics import apply_joint_couplings, reordered_qpos
from workbench.npz_files import read_npz
from workbench.outputs import write_files_atomically

CLIPS_DIR = Path(__file__).resolve().parents[1] / "clips"


@dataclass(frozen=True)
class Clip:
    """One motion clip (see module docstring for the units)."""

    name: str
    qpos: np.ndarray
    qvel: np.ndarray
    joint_names: tuple[str, ...]
    body_names: tuple[str, ...]
    xipos: np.ndarray
    ximat: np.ndarray
    timestep_s: float

    @property
    def frames(self) -> int:
        return len(self.qpos)

    @property
    def duration_s(self) -> float:
        return (self.frames - 1) * self.timestep_s


def list_clips(model_name: str = "ostrich", folder: Path | None = None,
               model: mujoco.MjModel | None = None) -> list[str]:
    """Names of the clips vendored for ``model_name``; with ``model``, only those whose joints
    are its own in its order (not, e.g., a clip of another hinge order of the same bird)."""
    paths = sorted(((folder or CLIPS_DIR) / model_name).glob("*.npz"))
    if model is not None:
        joints = _names(model, mujoco.mjtObj.mjOBJ_JOINT, model.njnt)
        kept = []
        for path in paths:
            if tuple(read_npz(path, ["joint_names"], "a clip")["joint_names"]) == joints:
                kept.append(path)
        paths = kept
    return [p.stem for p in paths]


def published_clips() -> list[str]:
    """Names of the published motion-capture clips of the ostrich (numbered): not ``cyclic``,
    made from one of them, nor clips this workbench made (e.g. the retargeted rankin2016_*)."""
    return [name for name in list_clips() if name.isdigit()]


def load_clip(name: str, model_name: str = "ostrich", folder: Path | None = None) -> Clip:
    """Load ``clips/<model_name>/<name>.npz``, or the clip file ``name`` if it ends in .npz."""
    if name.endswith(".npz"):  # a clip file, e.g. written by ostrich-mocap ik
        path = Path(name)
        if not path.is_file():
            raise WorkbenchError(f"no clip file {path}")
        name = path.stem
    elif not name or Path(name).name != name or name.startswith("."):
        raise WorkbenchError(f"clip name {name!r} must be a plain name (no folders) or a .npz file; "
                             "see list_clips()")
    else:
        path = (folder or CLIPS_DIR) / model_name / f"{name}.npz"
    if not path.is_file():
        known = ", ".join(list_clips(model_name, folder)) or "none"
        raise WorkbenchError(f"no clip {name!r} for {model_name}; known: {known}")
    return checked_clip(name, path, read_npz(path, CLIP_ARRAYS, "a clip"))


CLIP_ARRAYS = ("qpos", "qvel", "joint_names", "body_names", "xipos", "ximat", "timestep_s")
"""The arrays of a clip file (``clip_bytes``)."""


def checked_clip(name: str, path: Path, data: dict[str, np.ndarray]) -> Clip:
    """The clip of a file's arrays, refused (naming the file) unless their shapes agree and
    their values are finite."""
    qpos, frames = data["qpos"], len(data["qpos"])
    bodies = len(data["body_names"])
    shapes = {"qpos": (frames, len(data["joint_names"])), "qvel": (frames, None),
              "xipos": (frames, bodies, 3), "ximat": (frames, bodies, 3, 3)}
    for key, shape in shapes.items():
        array = data[key]
        fits = array.ndim == len(shape) and all(n in (None, m) for n, m in zip(shape, array.shape))
        if array.dtype.kind not in "fiu" or not fits or not np.isfinite(array).all():
            wanted = str(shape).replace("None", "velocities")
            raise WorkbenchError(f"{path}: {key} must be finite numbers of shape {wanted}, got "
                                 f"{array.dtype} {array.shape}")
    step = data["timestep_s"]
    if step.shape != () or step.dtype.kind != "f" or not (np.isfinite(step) and step > 0):
        raise WorkbenchError(f"{path}: timestep_s must be one positive number of seconds")
    if frames < 1:
        raise WorkbenchError(f"{path}: no frames")
    return Clip(name, qpos, data["qvel"], tuple(map(str, data["joint_names"])),
                tuple(map(str, data["body_names"])), data["xipos"], data["ximat"], float(step))


def clip_bytes(clip: Clip) -> bytes:
    buffer = io.BytesIO()
    np.savez_compressed(buffer, qpos=clip.qpos, qvel=clip.qvel,
                        joint_names=np.array(clip.joint_names), body_names=np.array(clip.body_names),
                        xipos=clip.xipos, ximat=clip.ximat, timestep_s=np.float64(clip.timestep_s))
    return buffer.getvalue()


def _names(model: mujoco.MjModel, kind: mujoco.mjtObj, count: int) -> tuple[str, ...]:
    return tuple(mujoco.mj_id2name(model, kind, i) for i in range(count))


def root_offset(model: mujoco.MjModel, clip: Clip) -> tuple[np.ndarray, float]:
    """Translation (m) that moves the model's root so that forward kinematics at
    the clip's ``qpos`` meets the clip's stored body positions, and the largest
    remaining position error (m) once it is applied."""
    data = mujoco.MjData(model)
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n) for n in clip.body_names]
    differences = []
    for frame in range(clip.frames):
        data.qpos[:] = clip.qpos[frame]
        mujoco.mj_kinematics(model, data)
        differences.append(clip.xipos[frame] - data.xipos[ids])
    differences = np.array(differences)
    offset = differences.reshape(-1, 3).mean(axis=0)
    return offset, float(np.abs(differences - offset).max())


def _align_root(model: mujoco.MjModel, clip: Clip, roots=("root_x", "root_y", "root_z")) -> Clip:
    offset, _ = root_offset(model, clip)
    qpos = clip.qpos.copy()
    for axis, joint in enumerate(roots):
        qpos[:, model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)]] += offset[axis]
    return Clip(clip.name, qpos, clip.qvel, clip.joint_names, clip.body_names, clip.xipos,
                clip.ximat, clip.timestep_s)


def import_ostrichrl_clips(folder: Path | str, model: mujoco.MjModel, out: Path | str,
                           first_body: int = 2, timestep_s: float = 0.025,
                           align_root: bool = False) -> list[str]:
    """Convert published clips (``qpos/ qvel/ xipos/ ximat/`` of ``.npy``) to clip files.

    ``model`` is the model the clips were made for (same joints and body order);
    body ``first_body + k`` names column ``k``. ``align_root`` shifts the root
    slide joints (``root_x/y/z``) by :func:`root_offset`, for clips recorded
    with the model's root elsewhere. Returns the clip names written.
    """
    folder, out = Path(folder), Path(out)
    joints = _names(model, mujoco.mjtObj.mjOBJ_JOINT, model.njnt)
    if model.nq != model.njnt:
        raise WorkbenchError("clip import needs a model of hinge and slide joints only")
    files, names = {}, []
    for qpos_file in sorted((folder / "qpos").glob("*.npy")):
        name = qpos_file.stem
        qpos, qvel = np.load(qpos_file), np.load(folder / "qvel" / qpos_file.name)
        xipos, ximat = np.load(folder / "xipos" / qpos_file.name), np.load(folder / "ximat" / qpos_file.name)
        if qpos.shape[1] != model.nq or qvel.shape[1] != model.nv:
            raise WorkbenchError(f"clip {name}: {qpos.shape[1]} qpos columns, the model has {model.nq}")
        bodies = _names(model, mujoco.mjtObj.mjOBJ_BODY, model.nbody)[first_body:first_body + xipos.shape[1]]
        if len(bodies) != xipos.shape[1]:
            raise WorkbenchError(f"clip {name}: {xipos.shape[1]} bodies, the model has {len(bodies)}")
        clip = Clip(name, qpos, qvel, joints, bodies, xipos, ximat.reshape(len(ximat), -1, 3, 3),
                    timestep_s)
        files[out / f"{name}.npz"] = clip_bytes(_align_root(model, clip) if align_root else clip)
        names.append(name)
    write_files_atomically(files)
    return names


def motion_clip(model: mujoco.MjModel, motion, name: str, timestep_s: float = 0.025) -> Clip:
    """A clip of ``model`` from a coordinate motion (a DataFrame with ``time_s`` and one column
    per joint, m or rad, e.g. from ``workbench.osim_files.read_mot``), resampled by cubic
    splines at ``timestep_s`` (40 Hz by default); velocities are the splines' derivatives.
    Every joint of the model needs a column (hinge and slide joints only), except joints that
    a joint equality couples to another: they follow their driver."""
    from scipy.interpolate import CubicSpline

    if model.nq != model.njnt:
        raise WorkbenchError("a motion clip needs a model of hinge and slide joints only")

    joints = _names(model, mujoco.mjtObj.mjOBJ_JOINT, model.njnt)
    coupled = {joints[model.eq_obj1id[i]] for i in range(model.neq)
               if model.eq_type[i] == mujoco.mjtEq.mjEQ_JOINT}
    motion = motion.copy()
    for joint in coupled - set(motion.columns):
        motion[joint] = 0.0  # set from its driver below
    missing = [j for j in joints if j not in motion.columns]
    if missing:
        raise WorkbenchError(f"the motion has no column for joint {missing[0]!r} "
                             f"({len(missing)} of {len(joints)} missing)")
    time = motion["time_s"].to_numpy(float)
    if len(time) < 4 or np.any(np.diff(time) <= 0):
        raise WorkbenchError("the motion needs at least 4 frames at increasing times")
    values = motion[list(joints)].to_numpy(float)
    for row in values:
        apply_joint_couplings(model, row)
    spline = CubicSpline(time, values, axis=0)
    grid = np.arange(time[0], time[-1] + 1e-9, timestep_s)
    return _clip_of(model, name, spline(grid), spline(grid, 1), joints, timestep_s)


def _clip_of(model, name: str, qpos, qvel, joints, timestep_s: float) -> Clip:
    """A clip with the body positions and orientations of ``model`` at each ``qpos``."""
    data = mujoco.MjData(model)
    xipos = np.empty((len(qpos), model.nbody - 1, 3))
    ximat = np.empty((len(qpos), model.nbody - 1, 3, 3))
    for frame, values in enumerate(qpos):
        data.qpos[:] = values
        mujoco.mj_kinematics(model, data)
        xipos[frame], ximat[frame] = data.xipos[1:], data.ximat[1:].reshape(-1, 3, 3)
    bodies = _names(model, mujoco.mjtObj.mjOBJ_BODY, model.nbody)[1:]
    return Clip(name, qpos, qvel, tuple(joints), bodies, xipos, ximat, timestep_s)


def clip_from_qpos(model: mujoco.MjModel, name: str, qpos: np.ndarray,
                   timestep_s: float = 0.025) -> Clip:
    """A clip of ``model`` (hinge/slide joints) at joint positions ``qpos`` (frames, nq):
    velocities by central differences, body poses by ``model``'s kinematics."""
    if model.nq != model.njnt or qpos.ndim != 2 or qpos.shape[1] != model.nq or len(qpos) < 2:
        raise WorkbenchError("clip_from_qpos needs a hinge/slide model and qpos (frames >= 2, nq)")
    joints = _names(model, mujoco.mjtObj.mjOBJ_JOINT, model.njnt)
    return _clip_of(model, name, qpos, np.gradient(qpos, timestep_s, axis=0), joints, timestep_s)


def with_qpos(model: mujoco.MjModel, clip: Clip, qpos: np.ndarray) -> Clip:
    """``clip`` moved to new joint positions (hinge/slide models): velocities by central
    differences, body positions and orientations by ``model``'s kinematics."""
    if model.nq != model.njnt or qpos.shape != clip.qpos.shape:
        raise WorkbenchError("with_qpos needs a hinge/slide model and qpos of the clip's shape")
    check_clip_joints(model, clip)  # body poses of another hinge order would be wrong
    moved = dataclasses.replace(clip_from_qpos(model, clip.name, qpos, clip.timestep_s),
                                joint_names=clip.joint_names)
    keep = [moved.body_names.index(name) for name in clip.body_names]  # the clip's own bodies
    return dataclasses.replace(moved, body_names=clip.body_names, xipos=moved.xipos[:, keep],
                               ximat=moved.ximat[:, keep])


def check_clip_joints(model: mujoco.MjModel, clip: Clip) -> None:
    """Raise ValueError unless ``clip``'s columns are ``model``'s joints, in its order: a clip
    of the same joints in another order (another hinge order of a body) holds angles of
    another parametrisation, which ``reordered_clip`` converts."""
    joints = _names(model, mujoco.mjtObj.mjOBJ_JOINT, model.njnt)
    if tuple(clip.joint_names) == joints:
        return
    if sorted(clip.joint_names) == sorted(joints):
        first = next(k for k, (a, b) in enumerate(zip(clip.joint_names, joints)) if a != b)
        raise WorkbenchError(f"clip {clip.name}'s joints are the model's in another order (column "
                             f"{first}: {clip.joint_names[first]}, the model's {joints[first]}): its "
                             "angles belong to another hinge order; convert it with "
                             "workbench.clips.reordered_clip")
    missing = [name for name in joints if name not in clip.joint_names]
    raise WorkbenchError(f"clip {clip.name} is not a clip of this model: "
                         + (f"it lacks the joint {missing[0]}" if missing else
                        f"{len(clip.joint_names)} joints against the model's {len(joints)}"))


def clip_of_fewer_joints(model: mujoco.MjModel, clip: Clip) -> Clip:
    """``clip`` for ``model``, a variant with some of the clip's joints removed (e.g. ``legs``:
    the neck welded): the model's joints' columns, in its order; the reference body poses stay
    the clip's, so a welded body is still scored against where the clip had it. ValueError
    naming a joint the clip lacks, or for joints in another order."""
    joints = _names(model, mujoco.mjtObj.mjOBJ_JOINT, model.njnt)
    missing = [name for name in joints if name not in clip.joint_names]
    if missing or model.nq != model.njnt:
        raise WorkbenchError(f"clip {clip.name} is not a clip of this model: "
                             + (f"it lacks the joint {missing[0]}" if missing else
                            "the model has joints other than hinges and slides"))
    columns = [clip.joint_names.index(name) for name in joints]
    if columns != sorted(columns):
        raise WorkbenchError(f"clip {clip.name}'s joints are the model's in another order")
    return dataclasses.replace(clip, qpos=clip.qpos[:, columns], qvel=clip.qvel[:, columns],
                               joint_names=joints)


def reordered_clip(source: mujoco.MjModel, target: mujoco.MjModel, clip: Clip) -> Clip:
    """``clip`` of ``source`` as a clip of ``target``, the same model with some bodies' hinges
    in another order (``workbench.build.hinge_order``): positions and velocities converted
    (``workbench.kinematics.reordered_qpos``), body poses unchanged. Angles outside
    ``target``'s limits are kept as they are."""
    check_clip_joints(source, clip)
    qpos, qvel = reordered_qpos(source, target, clip.qpos, clip.qvel)
    return dataclasses.replace(clip, qpos=qpos, qvel=qvel,
                               joint_names=_names(target, mujoco.mjtObj.mjOBJ_JOINT, target.njnt))


def clip_for_model(model: mujoco.MjModel, clip: Clip, base: mujoco.MjModel | None) -> Clip:
    """``clip`` as a clip of ``model``: as it is, or, if it is a clip of ``base`` (the variant
    that ``model``'s derives from by another hinge order, e.g. ``full`` for ``flexion-first``),
    converted by ``reordered_clip``."""
    names = _names(model, mujoco.mjtObj.mjOBJ_JOINT, model.njnt)
    if base is None or tuple(clip.joint_names) == names:
        return clip
    if tuple(clip.joint_names) == _names(base, mujoco.mjtObj.mjOBJ_JOINT, base.njnt):
        return reordered_clip(base, model, clip)
    return clip
