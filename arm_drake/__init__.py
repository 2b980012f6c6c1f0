"""arm_drake: a geared 3-DOF planar arm as a Drake systems-framework model.

The package is layered; each layer imports only the ones before it:

``config`` -> ``model`` -> ``design`` -> ``systems`` -> ``experiments`` -> ``search``
-> ``report`` -> ``cli`` (see ``docs/architecture.md``).

The names below are the public API, loaded on first use so that importing the
package (and ``arm-drake --help``) costs nothing: Drake, python-control and
sympy are imported only by the code that needs them.
"""

from importlib import import_module

__version__ = "0.1.0"

_API = {
    # config
    "Scenario": "config", "Arm": "config", "ArmParameters": "config", "OperatingPoint": "config",
    "load_scenario": "config", "default_scenario": "config", "scenario_from_mapping": "config",
    # errors
    "ArmDrakeError": "errors", "ConfigError": "errors", "ModelError": "errors", "DesignError": "errors",
    "SimulationError": "errors",
    # model
    "make_urdf": "model.urdf", "MakeArmPlant": "model.plant", "AddArmPlant": "model.plant",
    "arm_indexing": "model.plant", "derive": "model.symbolic", "LinearModel": "model.linearize",
    "linear_model": "model.linearize", "linearize_drake": "model.linearize",
    "linearize_symbolic": "model.linearize", "gravity_torque": "model.linearize",
    # design
    "analyze": "design.analysis", "classify_stability": "design.analysis", "Analysis": "design.analysis",
    "StabilityResult": "design.analysis", "sorted_eigenvalues": "design.analysis",
    "design_controller": "design.controller",
    # systems
    "MakeStateFeedbackController": "systems.controllers", "MakeObserverBasedController": "systems.controllers",
    "AddClosedLoop": "systems.closed_loop",
    # experiments and search
    "simulate_steps": "experiments.simulate", "search": "search",
}

__all__ = sorted(_API)


def __getattr__(name):
    if name in _API:
        return getattr(import_module(f".{_API[name]}", __name__), name)
    raise AttributeError(f"module 'arm_drake' has no attribute {name!r}")
