"""A plain pydrake script: the nonlinear arm under the report's state feedback, three steps, Drake loggers.

The baseline of ``benchmarks/startup.py``: what a Drake user writes without
arm_drake, given the URDF and the gains (read from a JSON file that the
benchmark writes beforehand, outside the timing). Imports pydrake and numpy
only; builds the MultibodyPlant from the URDF, the control law from Drake's
MatrixGain / Adder / ConstantVectorSource, logs the state every millisecond
with LogVectorOutput and simulates a 0.05 rad step on each joint with the
same integrator as ``arm-drake simulate`` (RK5 at accuracy 1e-9).

    python benchmarks/plain_pydrake_loop.py GAINS.json
"""

import json
import sys

import numpy as np
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder, ConstantVectorSource, LogVectorOutput, MatrixGain


def main(path: str) -> int:
    g = json.loads(open(path, encoding="utf-8").read())
    K, G = np.array(g["K"]), np.array(g["G"])
    x0, u0 = np.array(g["x0"]), np.array(g["u0"])
    Sx, Su = np.array(g["state_selector"]), np.array(g["actuator_selector"])
    peaks = []
    for i in range(3):
        builder = DiagramBuilder()
        plant = builder.AddSystem(MultibodyPlant(time_step=0.0))
        Parser(plant).AddModelsFromString(g["urdf"], "urdf")
        plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -g["gravity"]])
        plant.Finalize()
        r = np.zeros(3)
        r[i] = 0.05
        # u_plant = Su (u0 + G r - K (Sx x_plant - x0))
        feedback = builder.AddSystem(MatrixGain(-Su @ K @ Sx))
        offset = builder.AddSystem(ConstantVectorSource(Su @ (u0 + G @ r + K @ x0)))
        total = builder.AddSystem(Adder(2, 3))
        builder.Connect(plant.get_state_output_port(), feedback.get_input_port())
        builder.Connect(feedback.get_output_port(), total.get_input_port(0))
        builder.Connect(offset.get_output_port(), total.get_input_port(1))
        builder.Connect(total.get_output_port(), plant.get_actuation_input_port())
        logger = LogVectorOutput(plant.get_state_output_port(), builder, 1e-3)
        diagram = builder.Build()
        simulator = Simulator(diagram)
        ApplySimulatorConfig(SimulatorConfig(integration_scheme="runge_kutta5", accuracy=1e-9, max_step_size=0.1),
                             simulator)
        context = simulator.get_mutable_context()
        plant.SetPositionsAndVelocities(plant.GetMyMutableContextFromRoot(context), Sx.T @ x0)
        simulator.AdvanceTo(g["t_final"])
        x = Sx @ logger.FindLog(context).data()
        peaks.append(float(np.max(np.abs(x[:3] - x0[:3, None]))))
    print(json.dumps({"peak_deviation_rad": peaks}))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
