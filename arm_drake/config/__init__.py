"""Configuration: the scenario schema and its loader (the package's leaf layer).

See :mod:`arm_drake.config.schema` for every field and
:func:`arm_drake.config.load.load_scenario` for how files, named scenarios and
``--set`` overrides combine.  Names are loaded on first use. Nothing here imports Drake: the schema holds
its own copy of Drake's ``SimulatorConfig`` (:class:`~arm_drake.config.simulation.SimulatorConfig`) and the
loader merges YAML into the dataclasses by ``yaml_load_typed``'s rules (:func:`~arm_drake.config.load.merge_typed`).
"""

from importlib import import_module

from .constants import NUM_JOINTS, POINTS, ROTOR_MODELS, SOURCES

_LOAD = ("default_scenario", "load_scenario", "scenario_descriptions", "scenario_from_mapping", "scenario_names")
_SCHEMA = ("DisturbanceObserver", "FrictionCompensation", "Arm", "ArmParameters", "CONTROLLER_SCHEMAS", "ComputedTorque", "Controller", "GravityCompensated", "GainScheduled", "TimeVaryingLqr", "MAX_SCHEDULING_POSES", "Decoupling", "Design", "Digital", "Drivetrain", "DrivetrainExperiment", "Identification", "Motor", "Disturbance", "Implementation", "Trajectory", "Workspace", "MAX_WORKSPACE_CELLS", "Integral", "Kalman", "Lqr", "Luenberger", "Noise", "Observer", "Robustness", "Uncertainty", "OperatingPoint", "PolePlacement",
           "Scenario", "Search", "Simulation", "check_alpha", "check_finite", "check_list", "check_lqr_weights",
           "check_positive", "colon_range", "controller_kind_name", "register_controller_schema",
           "unregister_controller_schema", "validate", "validate_arm")

__all__ = ["NUM_JOINTS", "POINTS", "ROTOR_MODELS", "SOURCES", *_LOAD, *_SCHEMA]


def __getattr__(name):
    if name == "Controller":  # the union changes as kinds register: read it where it is kept
        return getattr(import_module(".design", __name__), name)
    if name in _LOAD:
        return getattr(import_module(".load", __name__), name)
    if name in _SCHEMA:
        return getattr(import_module(".schema", __name__), name)
    raise AttributeError(f"module 'arm_drake.config' has no attribute {name!r}")
