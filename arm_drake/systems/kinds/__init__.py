"""Controller kinds: the registry (:mod:`.registry`) and the built-in kinds, one module each.

A new kind is its own module defining a :class:`ControllerKind` plus one
registration: a line in :data:`BUILTIN` below, or, from a user's code,
``register_controller_kind(KIND)``.
"""

from . import (
    computed_torque,
    decoupling,
    gain_scheduled,
    gravity_compensated,
    integral,
    lqr,
    pole_placement,
    time_varying_lqr,
)
from .registry import (
    ControllerKind,
    MakeControllerFor,
    affine_state_feedback,
    controller_kind,
    controller_kinds,
    design_controller,
    design_state_feedback_of,
    kind_entries,
    load_plugins,
    register_builtin_kinds,
    register_controller_kind,
    replace_alpha,
    sampled_design,
    spec_for,
    unregister_controller_kind,
)

#: The built-in kinds, registered in this order (the order experiments run them in).
BUILTIN = (pole_placement.KIND, lqr.KIND, decoupling.KIND, integral.KIND, computed_torque.KIND,
           gravity_compensated.KIND, gain_scheduled.KIND, time_varying_lqr.KIND)

register_builtin_kinds(BUILTIN)

__all__ = ["BUILTIN", "ControllerKind", "MakeControllerFor", "affine_state_feedback", "controller_kinds",
           "controller_kind", "design_controller", "design_state_feedback_of", "kind_entries", "load_plugins", "register_controller_kind",
           "replace_alpha", "sampled_design", "spec_for", "unregister_controller_kind"]
