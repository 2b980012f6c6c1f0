"""arm_drake: a geared 3-DOF planar arm as a Drake systems-framework model.

The public API, by pipeline stage:

* parameters: :func:`load_config`, :func:`default_config`, :class:`Config`,
  :class:`ArmParameters`, :class:`OperatingPoint`
* model: :func:`make_urdf`, :func:`MakeArmPlant`, :func:`AddArmPlant`
* symbolic: :func:`derive` (sympy derivation of the report's Eq1-Eq13)
* linearize: :func:`linear_model`, :class:`LinearModel`
* analysis: :func:`analyze`, :func:`classify_stability`
"""

from .analysis import Analysis, StabilityResult, analyze, classify_stability, sorted_eigenvalues
from .errors import ConfigError, DesignError, ModelError
from .linearize import LinearModel, gravity_torque, linear_model, linearize_drake, linearize_symbolic
from .model import AddArmPlant, MakeArmPlant, arm_indexing, make_urdf
from .parameters import ArmParameters, Config, OperatingPoint, default_config, load_config
from .symbolic import derive

__version__ = "0.1.0"

__all__ = [
    "AddArmPlant",
    "Analysis",
    "ArmParameters",
    "Config",
    "ConfigError",
    "DesignError",
    "LinearModel",
    "MakeArmPlant",
    "ModelError",
    "OperatingPoint",
    "StabilityResult",
    "analyze",
    "arm_indexing",
    "classify_stability",
    "default_config",
    "derive",
    "gravity_torque",
    "linear_model",
    "linearize_drake",
    "linearize_symbolic",
    "load_config",
    "make_urdf",
    "sorted_eigenvalues",
]
