"""arm_drake: a geared 3-DOF planar arm as a Drake systems-framework model.

The package is layered; each layer imports only the ones before it:

``config`` -> ``model`` -> ``design`` -> ``systems`` -> ``experiments`` -> ``search``
-> ``report`` -> ``cli`` (see ``docs/architecture.md``).

The names below are the public API, loaded on first use so that importing the
package (and ``arm-drake --help``) costs nothing: Drake, python-control and
sympy are imported only by the code that needs them.
"""

import inspect
import sys
from importlib import import_module

__version__ = "0.1.0"

_API = {
    # config: the scenario and its parts, the controller and observer kinds' schemas
    **dict.fromkeys(("Scenario", "Arm", "ArmParameters", "OperatingPoint", "Design", "PolePlacement", "Lqr",
                     "Decoupling", "Integral", "Luenberger", "Kalman", "Noise", "Disturbance", "Simulation",
                     "Search", "Robustness", "Uncertainty", "Implementation", "Digital", "ComputedTorque", "Drivetrain", "Motor",
                     "GravityCompensated", "GainScheduled", "TimeVaryingLqr", "Trajectory", "Workspace", "FrictionCompensation",
                     "DisturbanceObserver", "load_scenario", "default_scenario",
                     "scenario_from_mapping", "scenario_names", "scenario_descriptions", "validate", "check_alpha", "check_finite",
                     "check_list", "check_lqr_weights", "check_positive"), "config"),
    # errors
    **dict.fromkeys(("ArmDrakeError", "ArgumentError", "ConfigError", "ModelError", "DesignError", "SimulationError", "OutputError"), "errors"),
    # model
    "make_urdf": "model.urdf", "MakeArmPlant": "model.plant", "AddArmPlant": "model.plant",
    "arm_indexing": "model.plant", "SetArmParameters": "model.plant", "derive": "model.symbolic",
    **dict.fromkeys(("LinearModel", "linear_model", "linearize_drake", "linearize_symbolic", "gravity_torque",
                     "EquilibriumLinearizer"), "model.linearize"),
    **dict.fromkeys(("forward_kinematics", "inverse_kinematics", "quintic_trajectory"), "model.kinematics"),
    # design
    **dict.fromkeys(("analyze", "classify_stability", "Analysis", "StabilityResult", "sorted_eigenvalues"),
                    "design.analysis"),
    **dict.fromkeys(("StateFeedbackDesign", "design_state_feedback", "report_poles", "pole_imaginary_parts",
                     "place_gain", "prescaler"), "design.placement"),
    "IntegralDesign": "design.integral", "lqr_gain": "design.lqr", "kalman_gain": "design.kalman",
    **dict.fromkeys(("zoh_model", "discrete_observer_gain"), "design.discrete"),
    **dict.fromkeys(("augmented_disturbance_model", "disturbance_observer_gain"), "design.observer"),
    **dict.fromkeys(("Compensator", "ObserverDesign", "observer_gain", "closed_loop_poles",
                     "design_report_controller"), "design.controller"),
    # systems: the controller kinds, controllers, plant, sources, wiring, whole diagrams
    **dict.fromkeys(("ControllerKind", "register_controller_kind", "unregister_controller_kind", "controller_kinds",
                     "controller_kind", "spec_for", "design_controller", "design_state_feedback_of",
                     "MakeControllerFor", "sampled_design", "load_plugins"), "systems.kinds"),
    **dict.fromkeys(("MakeStateFeedbackController", "MakeObserverBasedController", "MakeIntegralController",
                     "MakeStateEstimator", "MakeObserverCompensator"), "systems.controllers"),
    **dict.fromkeys(("AddPlant", "PlantPorts", "operating_point"), "systems.plants"),
    **dict.fromkeys(("AddTorqueSaturation", "AddTorqueDisturbanceSource", "AddWhiteNoiseSource", "MeasurementNoise",
                     "AddLoggers"), "systems.sources"),
    **dict.fromkeys(("AddClosedLoop", "ClosedLoop", "ExportClosedLoopPorts"), "systems.closed_loop"),
    **dict.fromkeys(("MakeClosedLoopDiagram", "MakeReportDiagram", "ControlDiagram", "MakeLoopController",
                     "LoopController"), "systems.diagrams"),
    **dict.fromkeys(("LinearizeController", "LinearizedController"), "systems.linearized"),
    "export_graphviz": "systems.graphviz",
    **dict.fromkeys(("MakeSampledController", "AddBackwardDifference", "EncoderQuantizer"), "systems.sampled"),
    **dict.fromkeys(("MakeFrictionCompensated", "MakeDisturbanceObserver", "MakeDisturbanceCancelling",
                     "AddDisturbanceCancellation", "AddWithoutFeedforward"), "systems.remedies"),
    **dict.fromkeys(("drivetrain_linear_model", "drivetrain_design", "MakeDrivetrainModelDiagram"),
                    "systems.drivetrain_model"),
    # experiments
    **dict.fromkeys(("simulate_steps", "simulate_all", "run_step", "run_reference", "StepRun", "DiagramMetrics"),
                    "experiments.simulate"),
    **dict.fromkeys(("run_tracking", "tracking_metrics", "trajectory_of", "waypoints_of"), "experiments.tracking"),
    **dict.fromkeys(("make_workspace_job", "run_workspace", "evaluate_cells", "move_metrics"),
                    "experiments.workspace"),
    **dict.fromkeys(("step_metrics", "exact_step_metrics", "StepMetrics"), "experiments.metrics"),
    **dict.fromkeys(("run_experiment", "ExperimentResult", "ExperimentContext", "state_feedback_case", "design_entry",
                     "payload_head"), "experiments.suite"),
    **dict.fromkeys(("Experiment", "Part", "PartRun", "register_experiment", "unregister_experiment",
                     "experiment_names", "part_names"), "experiments.registry"),
    # report: the parts' views (one registration adds a part and its view)
    **dict.fromkeys(("PartView", "register_part", "unregister_part"), "report.parts"),
    "build_for": "experiments.closed_loops",
    **dict.fromkeys(("check_sections", "loop_sections"), "experiments.sections"),
    **dict.fromkeys(("run_noise", "NoiseRun", "MakeNoisyLoop"), "experiments.noise"),
    "disturbance_metrics": "experiments.disturbance", "record_animation": "experiments.animation",
    **dict.fromkeys(("loop_controller", "plant_for", "loop_margins", "multivariable_disk_margin",
                     "running_controller"),
                    "experiments.margins"),
    "sampled_loop_matrix": "experiments.digital",
    **dict.fromkeys(("limit_cycle", "make_drivetrain_job", "run_drivetrain"), "experiments.drivetrain"),
    **dict.fromkeys(("run_excitation", "identify", "read_log", "identified_arm", "ExcitationLog"),
                    "experiments.identification"),
    "arm_regressor": "model.regressor", "AddDrivetrainArm": "systems.drivetrain",
    **dict.fromkeys(("make_job", "run_sweep", "summarize", "evaluate_block", "evaluate_sample", "sample_arm", "Sweep",
                     "SweepJob"), "experiments.robustness"),
    **dict.fromkeys(("InlineExecutor", "DaskExecutor", "default_executor"), "experiments.parallel"),
    # search
    "search": "search",
    # report: files a script writes
    **dict.fromkeys(("write_diagram_outputs", "joint_traces", "step_grid"), "report.plotting"),
    "write_experiment": "report.experiments", "to_json": "report.tables", "write_steps_csv": "report.tables",
    # scripts: the diagrams/ scripts' argument parser and error handling
    **dict.fromkeys(("script_parser", "scenario_of", "run_script"), "cli.scripts"),
    **dict.fromkeys(("register_command", "unregister_command"), "cli"), "Command": "cli.base",
}

__all__ = sorted(_API)


def __getattr__(name):
    if name not in _API:
        raise AttributeError(f"module 'arm_drake' has no attribute {name!r}")
    value = getattr(import_module(f".{_API[name]}", __name__), name)
    package = sys.modules.get(f"{__name__}.{name}")
    if package is not None and callable(package):
        # a subpackage of the function's name (arm_drake.search): the import system has set it as this
        # attribute and would set it again; it calls the function behind the boundary, so it is the answer
        return package
    if inspect.isfunction(value):
        # every function of the API behind its boundary: one-line errors of the ArmDrakeError family
        value = import_module(".boundary", __name__).guarded(value, name)
    globals()[name] = value  # looked up once; the wrapper pickles by its name here
    return value
