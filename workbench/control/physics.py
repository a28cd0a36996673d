"""``OstrichPhysics``: the dm_control Physics of a built model, with named quantities.

Every observation and reward reads the model through these methods, so a
task and its test compute a quantity the same way. Units: metres, seconds,
newtons, radians; positions in the world frame, x forward. Heights are along
the up direction, against gravity: z for the ostrich, y for a model imported
from OpenSim.
"""

from __future__ import annotations

import copy

import mujoco
import numpy as np
from dm_control import mujoco as dm_mujoco
from dm_control.mujoco.wrapper import core

from workbench.kinematics import up_direction


class OstrichPhysics(dm_mujoco.Physics):
    """Physics with the ostrich's named quantities (see module docstring)."""

    ROOT_BODY = "ostrich"
    """The body carrying the root joints (torso)."""
    PELVIS_SITE = "root"
    """Site whose height is the pelvis height; None: the root body's origin."""
    FEET = ("r_pes", "l_pes")

    @classmethod
    def from_built(cls, model: mujoco.MjModel) -> OstrichPhysics:
        """Wrap a model from ``workbench.build.build_model`` (it is copied)."""
        return cls.from_model(core.MjModel(copy.deepcopy(model)))

    # Muscles -----------------------------------------------------------
    def muscle_ids(self) -> np.ndarray:
        """Actuator ids of the muscles, in actuator order."""
        # The model's structure never changes, so index arrays are computed once.
        if getattr(self, "_muscle_ids", None) is None:
            self._muscle_ids = np.flatnonzero(
                self.model.actuator_dyntype == mujoco.mjtDyn.mjDYN_MUSCLE)
        return self._muscle_ids

    def muscle_lengths(self) -> np.ndarray:
        """Muscle-tendon lengths, m."""
        return self.data.actuator_length[self.muscle_ids()].copy()

    def muscle_velocities(self) -> np.ndarray:
        """Muscle-tendon lengthening velocities, m/s."""
        return self.data.actuator_velocity[self.muscle_ids()].copy()

    def muscle_forces(self) -> np.ndarray:
        """Muscle forces, N (negative: muscles pull)."""
        return self.data.actuator_force[self.muscle_ids()].copy()

    def muscle_activations(self) -> np.ndarray:
        """Muscle activations in [0, 1]."""
        return self.data.act[self.model.actuator_actadr[self.muscle_ids()]].copy()

    # Bodies and sites --------------------------------------------------
    def up(self) -> np.ndarray:
        """Unit vector against gravity (world frame)."""
        return up_direction(self.model)

    def body_height(self, body: str) -> float:
        """Height of ``body``'s origin above the world origin, along ``up()``, m."""
        return float(self.named.data.xpos[body] @ self.up())

    def head_height(self) -> float:
        """Height of the head body's origin above the floor, m."""
        return self.body_height("head")

    def pelvis_height(self) -> float:
        """Height of the pelvis (site ``root``), m."""
        if self.PELVIS_SITE is None:
            return self.body_height(self.ROOT_BODY)
        return float(self.named.data.site_xpos[self.PELVIS_SITE] @ self.up())

    def feet_contact_forces(self) -> np.ndarray:
        """Normal contact force on each foot's subtree (``FEET`` order), N; empty
        for a model without feet (the neck variant)."""
        model, data = self.model.ptr, self.data.ptr
        feet = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, foot) for foot in self.FEET]
        if min(feet) < 0:
            return np.zeros(0)
        totals, force = np.zeros(len(feet)), np.zeros(6)
        for index in range(data.ncon):
            contact = data.contact[index]
            for side in (contact.geom1, contact.geom2):
                body = model.geom_bodyid[side]
                while body not in feet and body != 0:
                    body = model.body_parentid[body]
                if body in feet:
                    mujoco.mj_contactForce(model, data, index, force)
                    totals[feet.index(body)] += abs(force[0])
        return totals

    def feet_heights(self) -> np.ndarray:
        """Heights of the foot bodies (``FEET``: right then left pes for the ostrich), m."""
        return np.array([self.body_height(foot) for foot in self.FEET])

    def torso_pitch(self) -> float:
        """Angle of the torso's forward (x) axis above the horizontal, rad."""
        forward = self.named.data.xmat[self.ROOT_BODY].reshape(3, 3)[:, 0]
        return float(np.arcsin(np.clip(forward @ self.up(), -1.0, 1.0)))

    def center_of_mass_velocity(self) -> np.ndarray:
        """Linear velocity of the whole body's centre of mass, m/s (world frame)."""
        mujoco.mj_subtreeVel(self.model.ptr, self.data.ptr)
        return self.named.data.subtree_linvel[self.ROOT_BODY].copy()

    def forward_velocity(self) -> float:
        """Centre-of-mass velocity along the world x axis, m/s."""
        return float(self.center_of_mass_velocity()[0])

    def beak_position(self) -> np.ndarray:
        """Position of the beak site, m."""
        return self.named.data.site_xpos["beak"].copy()

    def target_position(self) -> np.ndarray:
        """Position of the reaching target site, m."""
        return self.named.data.site_xpos["target"].copy()

    def beak_to_target(self) -> np.ndarray:
        """Vector from the beak to the target, m."""
        return self.target_position() - self.beak_position()

    def joint_positions(self, skip: tuple[str, ...] = ()) -> np.ndarray:
        """qpos of every joint (hinge/slide: one value each) except ``skip``."""
        cache = self.__dict__.setdefault("_joint_columns", {})
        if skip not in cache:
            names = [self.model.id2name(j, "joint") for j in range(self.model.njnt)]
            cache[skip] = np.array([self.model.jnt_qposadr[j] for j, name in enumerate(names)
                                    if name not in skip], dtype=int)
        return self.data.qpos[cache[skip]].copy()

    def joint_velocities(self) -> np.ndarray:
        return self.data.qvel.copy()

    def root_joints(self) -> np.ndarray:
        """Whether each joint moves the root body (the free-floating base), joint order."""
        root = self.model.name2id(self.ROOT_BODY, "body")
        return self.model.jnt_bodyid == root


class CassiePhysics(OstrichPhysics):
    """The Cassie biped's Physics: same quantities, Cassie's body names."""

    ROOT_BODY, PELVIS_SITE, FEET = "cassie", None, ("right-foot", "left-foot")


def physics_class(root_body: str, feet: tuple[str, ...], pelvis_site: str | None = None,
                  name: str = "ImportedPhysics") -> type[OstrichPhysics]:
    """The Physics of another model (e.g. one imported from OpenSim): the same quantities,
    read through that model's root body, foot bodies and (optional) pelvis site."""
    return type(name, (OstrichPhysics,), {"ROOT_BODY": root_body, "FEET": tuple(feet),
                                          "PELVIS_SITE": pelvis_site})
