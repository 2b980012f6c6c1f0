"""The arm as a Drake ``MultibodyPlant``, and the map between Drake's ordering and the report's.

See :mod:`arm_drake.model.urdf` for the frames and the rotor model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.systems.framework import DiagramBuilder

from ..config import ArmParameters
from .urdf import ACTUATOR_NAMES, JOINT_NAMES, make_urdf


@dataclass(frozen=True)
class ArmIndexing:
    """Maps between Drake's ordering and the report's x = [q1..3, qdot1..3], u = tau1..3.

    Attributes
    ----------
    state_perm : ndarray of int, shape (6,)
        ``x_plant[state_perm] == x_report``.
    actuator_perm : ndarray of int, shape (3,)
        ``u_plant[actuator_perm] == u_report``.
    """

    state_perm: np.ndarray
    actuator_perm: np.ndarray

    def to_plant_state(self, x_report) -> np.ndarray:
        x = np.empty(6)
        x[self.state_perm] = np.asarray(x_report, dtype=float)
        return x

    def from_plant_state(self, x_plant) -> np.ndarray:
        return np.asarray(x_plant, dtype=float)[self.state_perm]

    def to_plant_actuation(self, u_report) -> np.ndarray:
        u = np.empty(3)
        u[self.actuator_perm] = np.asarray(u_report, dtype=float)
        return u

    def from_plant_actuation(self, u_plant) -> np.ndarray:
        return np.asarray(u_plant, dtype=float)[self.actuator_perm]

    def state_matrix(self) -> np.ndarray:
        """P with x_report = P x_plant."""
        return np.eye(6)[self.state_perm]

    def actuation_matrix(self) -> np.ndarray:
        """S with u_report = S u_plant."""
        return np.eye(3)[self.actuator_perm]

    def velocity_perm(self) -> np.ndarray:
        """``v_plant[velocity_perm] == qdot_report`` (generalized forces share it)."""
        return self.state_perm[3:] - 3


def joint_indices(plant: MultibodyPlant) -> list:
    """The arm's ``JointIndex`` es in the report's order (for ``MakeStateSelectorMatrix``)."""
    return [plant.GetJointByName(name).index() for name in JOINT_NAMES]


def actuator_indices(plant: MultibodyPlant) -> list:
    """The arm's ``JointActuatorIndex`` es in the report's order (for ``MakeActuatorSelectorMatrix``)."""
    return [plant.GetJointActuatorByName(f"{name}_actuator").index() for name in ACTUATOR_NAMES]


def arm_indexing(plant: MultibodyPlant) -> ArmIndexing:
    """Read joint and actuator indices from a finalized plant (never assume order)."""
    nq = plant.num_positions()
    q_idx, v_idx, u_idx = [], [], []
    for jn, an in zip(JOINT_NAMES, ACTUATOR_NAMES):
        joint = plant.GetJointByName(jn)
        q_idx.append(joint.position_start())
        v_idx.append(nq + joint.velocity_start())
        act = plant.GetJointActuatorByName(f"{an}_actuator")
        u_idx.append(act.input_start())
    return ArmIndexing(np.array(q_idx + v_idx), np.array(u_idx))


def _load(plant: MultibodyPlant, arm: ArmParameters) -> None:
    parser = Parser(plant)
    parser.AddModelsFromString(make_urdf(arm), "urdf")
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -arm.gravity])
    plant.Finalize()


def MakeArmPlant(arm: ArmParameters, time_step: float = 0.0) -> MultibodyPlant:
    """A finalized, stand-alone ``MultibodyPlant`` of the arm (continuous by default).

    Parameters
    ----------
    arm : ArmParameters
    time_step : float
        0 for a continuous-time plant [s].

    Returns
    -------
    MultibodyPlant
        Named ``arm_plant``; gravity set from ``arm.gravity`` along world -z.
    """
    plant = MultibodyPlant(time_step=time_step)
    plant.set_name("arm_plant")
    _load(plant, arm)
    return plant


def AddArmPlant(builder: DiagramBuilder, arm: ArmParameters, time_step: float = 0.0, with_scene_graph: bool = False):
    """Add the arm plant (optionally with a SceneGraph for visualization) to ``builder``.

    Returns
    -------
    plant : MultibodyPlant
        Finalized, named ``arm_plant``.
    scene_graph : SceneGraph or None
    """
    if with_scene_graph:
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step)
    else:
        plant, scene_graph = builder.AddSystem(MultibodyPlant(time_step=time_step)), None
    plant.set_name("arm_plant")
    _load(plant, arm)
    return plant, scene_graph


def dynamics_terms(plant: MultibodyPlant, context, q, qdot, index: ArmIndexing | None = None):
    """B(q), C(q, qdot) qdot and g(q) from Drake, in the report's joint order.

    ``g`` follows the report's sign: B qddot + C qdot + g = tau, so g is minus
    Drake's gravity generalized force.
    """
    index = index or arm_indexing(plant)
    plant.SetPositionsAndVelocities(context, index.to_plant_state(np.concatenate([q, qdot])))
    vp = index.velocity_perm()
    M = plant.CalcMassMatrix(context)[np.ix_(vp, vp)]
    Cv = plant.CalcBiasTerm(context)[vp]
    g = -plant.CalcGravityGeneralizedForces(context)[vp]
    return M, Cv, g
