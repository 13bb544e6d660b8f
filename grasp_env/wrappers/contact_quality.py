"""One step's analytic grasp quality of any MuJoCo hand-object scene, the env's way.

:class:`ContactQuality` runs the same chain as our envs' step (``envs.engine``), on ids it
is given instead of our scene's: the hand-object contacts with each contact's own friction,
condim and solver force (``envs.features.hand_object_contacts``), the wrench residual and the
object-frame contact key (``envs.contact_summary.contact_metrics``), epsilon, force closure
and the least grip for the object's weight (``envs.grasp_mechanics.GraspMechanics``, with its
cache) and the applied forces' load margin (``GraspMechanics.applied``). Nothing here is a
second copy of a formula: on our own envs the figures equal their ``info`` bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from grasp_env.envs.contact_summary import contact_metrics
from grasp_env.envs.features import hand_object_contacts
from grasp_env.envs.grasp_mechanics import CONE_EDGES, GraspMechanics
from grasp_env.mechanics.checks import check_num_edges

__all__ = ["ContactQuality", "QualityReading"]

_NO_SITES = np.zeros(0, dtype=np.int64)
_NO_SITES.flags.writeable = False


@dataclass(frozen=True)
class QualityReading:
    """The analytic quality of one instant (the wrapper's ``info`` keys, unprefixed)."""

    epsilon: float
    force_closure: bool
    min_grip_force: float
    wrench_residual: float
    load_margin: float
    contact_count: int

    def as_info(self, prefix: str) -> dict[str, float | bool | int]:
        """``{prefix + field: value}`` in field order."""
        return {prefix + k: v for k, v in self.__dict__.items()}


class ContactQuality:
    """The grasp quality of ``object_body`` held by the geoms of ``hand_geom`` (0 for the
    hand's geoms, -1 elsewhere) in ``model``, with ``num_edges`` friction-cone edges per
    contact (our envs': ``CONE_EDGES``).

    :meth:`start` reads the object's mass and gravity (call it whenever the model's object
    or physics may have changed, e.g. on reset) and forgets the mechanics cache."""

    def __init__(self, model: mujoco.MjModel, object_body: int, object_mask: np.ndarray,
                 hand_geom: np.ndarray, num_edges: int = CONE_EDGES) -> None:
        self._model = model
        self._body = int(object_body)
        self._object_mask = object_mask
        self._hand_geom = hand_geom
        self._mechanics = GraspMechanics.contacts_only(model, check_num_edges(num_edges))
        self._mass = 0.0
        self._gravity = np.zeros(3)
        self._weight_force = np.zeros(3)
        self._length = 1.0

    @property
    def object_mask(self) -> np.ndarray:
        """(ngeom,) bool: the object's geoms."""
        return self._object_mask

    @property
    def hand_geom(self) -> np.ndarray:
        """(ngeom,) int64: 0 for the hand's geoms, -1 elsewhere."""
        return self._hand_geom

    def start(self, torque_scale: float) -> None:
        """A new episode: the object's current mass, the model's gravity, ``torque_scale``."""
        m = self._model
        self._mass = float(m.body_mass[self._body])
        self._gravity = m.opt.gravity.copy()
        self._weight_force = self._mass * self._gravity
        self._length = float(torque_scale)
        self._mechanics.reset()

    def measure(self, data: mujoco.MjData) -> QualityReading:
        """The quality of the contacts in ``data`` (after ``mj_step``/``mj_forward``)."""
        m, d = self._model, data
        contacts = hand_object_contacts(m, d, self._object_mask, self._hand_geom)
        residual, _, _, p_local, n_local = contact_metrics(
            contacts.positions, contacts.forces, contacts.normals, contacts.fingers, 1, d.xipos,
            d.xmat, d.xpos, self._body, self._mass, self._gravity, self._length, d.site_xpos,
            _NO_SITES, 0.0, 0.0)
        com = d.xipos[self._body]
        grasp = self._mechanics.evaluate(d, contacts, com, p_local, n_local,
                                         self._weight_force, self._length)
        forces = self._mechanics.applied(contacts, com, self._weight_force)
        return QualityReading(
            epsilon=grasp.epsilon, force_closure=grasp.force_closure,
            min_grip_force=grasp.min_grip_force, wrench_residual=residual,
            load_margin=forces.load_margin, contact_count=contacts.count)
