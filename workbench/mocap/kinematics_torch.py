"""Differentiable forward kinematics in PyTorch, built from a MuJoCo model's kinematic tree.

For models of hinge and slide joints (the ostrich, its root as three slides and
three hinges), batched over frames: joint positions (batch, nq) to body frames
(positions (batch, nbody, 3), rotations (batch, nbody, 3, 3)), inertial-frame
positions and site positions, in the world frame (m). It follows MuJoCo's
``mj_kinematics``: each body is placed by its ``body_pos``/``body_quat`` in its
parent, then its joints act in order: a slide moves it by (q - qpos0) along
the axis, a hinge turns it by (q - qpos0) about the axis through the joint's
anchor. Gradients flow to the joint positions (and to site offsets where they
are tensors), so inverse kinematics can fit both by gradient descent.
torch is imported here only: ``import workbench`` stays light.
"""

from __future__ import annotations

import mujoco
import numpy as np
import torch

from workbench.errors import WorkbenchError
from workbench.kinematics import quat_matrix


def _quat_matrix(quat: np.ndarray) -> np.ndarray:
    return quat_matrix(np.asarray(quat, float))


def axis_angle_matrices(axis: torch.Tensor, angle: torch.Tensor) -> torch.Tensor:
    """Rotation matrices (batch, 3, 3) about the unit ``axis`` (3,) by ``angle`` (batch,) rad
    (Rodrigues' formula)."""
    x, y, z = axis
    skew = torch.stack([torch.stack([0 * x, -z, y]), torch.stack([z, 0 * x, -x]),
                        torch.stack([-y, x, 0 * x])])
    eye = torch.eye(3, dtype=angle.dtype, device=angle.device)
    sin, cos = torch.sin(angle)[:, None, None], torch.cos(angle)[:, None, None]
    return eye + sin * skew + (1 - cos) * (skew @ skew)


class TorchKinematics:
    """Forward kinematics of ``model`` (module docstring); float64 by default."""

    def __init__(self, model: mujoco.MjModel, dtype=torch.float64):
        if model.nq != model.njnt or any(int(t) not in (2, 3) for t in model.jnt_type):
            raise WorkbenchError("TorchKinematics needs a model of hinge and slide joints only")
        self.model, self.dtype = model, dtype
        as_tensor = lambda values: torch.as_tensor(np.asarray(values, float), dtype=dtype)
        self.body_pos = as_tensor(model.body_pos)
        self.body_rot = as_tensor(np.array([_quat_matrix(q) for q in model.body_quat]))
        self.body_ipos = as_tensor(model.body_ipos)
        self.joint_axis, self.joint_pos = as_tensor(model.jnt_axis), as_tensor(model.jnt_pos)
        self.qpos0 = as_tensor(model.qpos0)

    def bodies(self, qpos: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """World positions (batch, nbody, 3) and rotations (batch, nbody, 3, 3) of the body
        frames (``xpos``/``xmat``); body 0 is the world."""
        positions, rotations, _, _ = self.frames(qpos)
        return positions, rotations

    def frames(self, qpos: torch.Tensor):
        """Body positions and rotations (as ``bodies``), and each joint's world axis and
        anchor (batch, njnt, 3) each (``xaxis``/``xanchor``)."""
        model, batch = self.model, qpos.shape[0]
        offset = qpos - self.qpos0
        positions = [torch.zeros(batch, 3, dtype=self.dtype)]
        rotations = [torch.eye(3, dtype=self.dtype).expand(batch, 3, 3)]
        axes, anchors = [None] * model.njnt, [None] * model.njnt
        for body in range(1, model.nbody):
            parent = model.body_parentid[body]
            rotation = rotations[parent] @ self.body_rot[body]
            position = positions[parent] + rotations[parent] @ self.body_pos[body]
            for joint in range(model.body_jntadr[body],
                               model.body_jntadr[body] + model.body_jntnum[body]):
                angle = offset[:, model.jnt_qposadr[joint]]
                axis = rotation @ self.joint_axis[joint]  # world axis, (batch, 3)
                anchor = position + rotation @ self.joint_pos[joint]
                axes[joint], anchors[joint] = axis, anchor
                if model.jnt_type[joint] == mujoco.mjtJoint.mjJNT_SLIDE:
                    position = position + axis * angle[:, None]
                    continue
                rotation = rotation @ axis_angle_matrices(self.joint_axis[joint], angle)
                position = anchor - rotation @ self.joint_pos[joint]
            positions.append(position)
            rotations.append(rotation)
        return (torch.stack(positions, dim=1), torch.stack(rotations, dim=1),
                torch.stack(axes, dim=1), torch.stack(anchors, dim=1))

    def moves(self, bodies: list[int]) -> np.ndarray:
        """(len(bodies), njnt) True where the joint moves the body (it is on the body or on
        one of its ancestors)."""
        model = self.model
        mask = np.zeros((len(bodies), model.njnt), dtype=bool)
        for row, body in enumerate(bodies):
            while body > 0:
                start = model.body_jntadr[body]
                mask[row, start:start + model.body_jntnum[body]] = True
                body = model.body_parentid[body]
        return mask

    def point_jacobian(self, qpos: torch.Tensor, bodies: list[int], offsets: torch.Tensor):
        """World positions (batch, k, 3) of points fixed on ``bodies`` at ``offsets`` and their
        Jacobian with respect to the joint positions (batch, k, 3, nq), analytically as MuJoCo's
        ``mj_jac``: a slide's world axis, or a hinge's axis crossed with the point's offset
        from its anchor, for the joints that move the point's body."""
        positions, rotations, axes, anchors = self.frames(qpos)
        index = torch.as_tensor(bodies)
        points = positions[:, index] + (rotations[:, index] @ offsets[None, :, :, None])[..., 0]
        hinge = torch.as_tensor(self.model.jnt_type == mujoco.mjtJoint.mjJNT_HINGE)
        lever = points[:, :, None, :] - anchors[:, None, :, :]  # (batch, k, njnt, 3)
        columns = torch.where(hinge[None, None, :, None],
                              torch.linalg.cross(axes[:, None].expand_as(lever), lever, dim=-1),
                              axes[:, None].expand_as(lever))
        columns = columns * torch.as_tensor(self.moves(bodies))[None, :, :, None]
        jacobian = torch.zeros(*points.shape, self.model.nq, dtype=self.dtype)
        jacobian[..., self.model.jnt_qposadr] = columns.transpose(2, 3)
        return points, jacobian

    def inertial_positions(self, qpos: torch.Tensor) -> torch.Tensor:
        """World positions of the bodies' centres of mass (``xipos``), (batch, nbody, 3)."""
        positions, rotations = self.bodies(qpos)
        return positions + (rotations @ self.body_ipos[None, :, :, None])[..., 0]

    def points(self, qpos: torch.Tensor, bodies: list[int], offsets: torch.Tensor) -> torch.Tensor:
        """World positions (batch, k, 3) of points fixed on ``bodies`` at ``offsets`` (k, 3)
        in their frames (markers, sites); ``offsets`` may require gradients."""
        positions, rotations = self.bodies(qpos)
        index = torch.as_tensor(bodies)
        return positions[:, index] + (rotations[:, index] @ offsets[None, :, :, None])[..., 0]
