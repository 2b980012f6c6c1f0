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
from .urdf import ACTUATOR_NAMES, JOINT_NAMES, make_urdf, rotor_terms


@dataclass(frozen=True)
class ArmIndexing:
    """Maps between Drake's ordering and the report's x = [q1..3, qdot1..3], u = tau1..3.

    Built from Drake's own selector matrices, never from an assumed order.

    Attributes
    ----------
    state_selector : ndarray (6, 6)
        ``x_report = state_selector @ x_plant`` (``MakeStateSelectorMatrix``).
    actuator_selector : ndarray (3, 3)
        ``u_plant = actuator_selector @ u_report`` (``MakeActuatorSelectorMatrix``).
    """

    state_selector: np.ndarray
    actuator_selector: np.ndarray

    def to_plant_state(self, x_report) -> np.ndarray:
        """The plant's state vector of a report-order x = [q; qdot]."""
        return self.state_selector.T @ np.asarray(x_report, dtype=float)

    def to_plant_actuation(self, u_report) -> np.ndarray:
        """The plant's actuation vector of report-order joint torques."""
        return self.actuator_selector @ np.asarray(u_report, dtype=float)

    def state_matrix(self) -> np.ndarray:
        """P with x_report = P x_plant."""
        return self.state_selector

    def actuation_matrix(self) -> np.ndarray:
        """S with u_report = S u_plant."""
        return self.actuator_selector.T

    def velocity_matrix(self) -> np.ndarray:
        """V with qdot_report = V v_plant (generalized forces map the same way)."""
        return self.state_selector[3:, 3:]


def joint_indices(plant: MultibodyPlant) -> list:
    """The arm's ``JointIndex`` es in the report's order (for ``MakeStateSelectorMatrix``)."""
    return [plant.GetJointByName(name).index() for name in JOINT_NAMES]


def actuator_indices(plant: MultibodyPlant) -> list:
    """The arm's ``JointActuatorIndex`` es in the report's order (for ``MakeActuatorSelectorMatrix``)."""
    return [plant.GetJointActuatorByName(f"{name}_actuator").index() for name in ACTUATOR_NAMES]


def arm_indexing(plant: MultibodyPlant) -> ArmIndexing:
    """The report-order maps of a finalized plant (Drake's selector matrices)."""
    return ArmIndexing(plant.MakeStateSelectorMatrix(joint_indices(plant)),
                       plant.MakeActuatorSelectorMatrix(actuator_indices(plant)))


def _load(plant: MultibodyPlant, arm: ArmParameters, joint_damping=None) -> None:
    parser = Parser(plant)
    parser.AddModelsFromString(make_urdf(arm), "urdf")
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -arm.gravity])
    if joint_damping is not None:
        for name, b in zip(JOINT_NAMES, joint_damping):
            plant.GetJointByName(name).set_default_damping(float(b))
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


def AddArmPlant(builder: DiagramBuilder, arm: ArmParameters, time_step: float = 0.0, with_scene_graph: bool = False,
                *, joint_damping=None):
    """Add the arm plant (optionally with a SceneGraph for visualization) to ``builder``.

    ``joint_damping`` [N m s/rad] per joint (report order) sets Drake's joint damping: the drivetrain's
    viscous friction on rigid joints (:mod:`arm_drake.systems.drivetrain`); None leaves the URDF's (none).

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
    _load(plant, arm, joint_damping)
    return plant, scene_graph


#: Arm parameters a Context can carry (body and actuator parameters); the rest need a new plant.
CONTEXT_PARAMETERS = ("link_masses", "motor_masses", "com_distances", "link_inertias", "rotor_inertias",
                      "gear_ratios")
#: Arm parameters that move the joints' frames: a change needs a plant rebuilt from its URDF.
REBUILD_PARAMETERS = ("link_lengths",)


def needs_rebuild(arm: ArmParameters, built_for: ArmParameters) -> bool:
    """Whether ``arm`` differs from the arm a plant was built for in a parameter a Context cannot carry."""
    return any(list(getattr(arm, p)) != list(getattr(built_for, p)) for p in REBUILD_PARAMETERS) or (
        arm.gravity != built_for.gravity or arm.rotor_model != built_for.rotor_model
        or arm.drivetrain != built_for.drivetrain
        # the elastic model's plant holds the links alone: the rotors' parameters are not in its Context
        or arm.drivetrain.elastic())


def SetArmParameters(plant: MultibodyPlant, context, arm: ArmParameters) -> None:
    """Write ``arm``'s masses, centres of mass, inertias, rotor inertias and gear ratios into ``context``.

    The same values :func:`make_urdf` writes into a URDF, set as the bodies'
    spatial-inertia and the actuators' rotor-inertia / gear-ratio parameters
    of the plant's own Context (``plant.GetMyMutableContextFromRoot``): one
    diagram serves many arms.  Link lengths, gravity, the rotor model and the
    drivetrain are not Context parameters (:func:`needs_rebuild`); the effort limits are not the plant's at
    all (they are the loop's ``Saturation``).

    Parameters
    ----------
    plant : MultibodyPlant
        Built by :func:`MakeArmPlant` / :func:`AddArmPlant`.
    context : Context
        The plant's context.
    arm : ArmParameters
        Validated (every body physical).
    """
    from pydrake.multibody.tree import RotationalInertia, SpatialInertia


    rotor, izz = rotor_terms(arm)
    for i in range(len(JOINT_NAMES)):
        link = plant.GetBodyByName(f"link{i + 1}")
        # a thin rod along x: Ixx = 0, Iyy = Izz (as in the URDF)
        inertia = SpatialInertia.MakeFromCentralInertia(
            float(arm.link_masses[i]), np.array([float(arm.com_distances[i]), 0.0, 0.0]),
            RotationalInertia(0.0, float(izz[i]), float(izz[i])))
        link.SetSpatialInertiaInBodyFrame(context, inertia)
        plant.GetBodyByName(f"motor{i + 1}").SetMass(context, float(arm.motor_masses[i]))
        actuator = plant.get_joint_actuator(actuator_indices(plant)[i])
        actuator.SetRotorInertia(context, float(rotor[i]))
        actuator.SetGearRatio(context, float(arm.gear_ratios[i]))


def dynamics_terms(plant: MultibodyPlant, context, q, qdot, *, index: ArmIndexing | None = None):
    """B(q), C(q, qdot) qdot and g(q) from Drake, in the report's joint order.

    ``g`` follows the report's sign: B qddot + C qdot + g = tau, so g is minus
    Drake's gravity generalized force.
    """
    index = index or arm_indexing(plant)
    plant.SetPositionsAndVelocities(context, index.to_plant_state(np.concatenate([q, qdot])))
    V = index.velocity_matrix()
    M = V @ plant.CalcMassMatrix(context) @ V.T
    Cv = V @ plant.CalcBiasTerm(context)
    g = -V @ plant.CalcGravityGeneralizedForces(context)
    return M, Cv, g


def joint_and_tip_positions(plant: MultibodyPlant, context, q, arm) -> np.ndarray:
    """World positions [m] (4, 3) of joints 1..3 and the tip (the end of link 3) at joint angles ``q`` (report order).

    From Drake's kinematics (``CalcPointsPositions``): each link's frame sits at its joint with x along the link.
    """
    index = arm_indexing(plant)
    plant.SetPositions(context, index.to_plant_state(np.concatenate([np.asarray(q, dtype=float), np.zeros(3)]))[:3])
    world = plant.world_frame()
    points = [plant.CalcPointsPositions(context, plant.GetBodyByName(f"link{i + 1}").body_frame(),
                                        np.zeros((3, 1)), world)[:, 0] for i in range(3)]
    points.append(plant.CalcPointsPositions(context, plant.GetBodyByName("link3").body_frame(),
                                            np.array([[arm.link_lengths[2]], [0.0], [0.0]]), world)[:, 0])
    return np.array(points)

