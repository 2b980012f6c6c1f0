"""Integral action: the report's state feedback plus the integral of the tracking error.

Its controller has a state of its own (the integrator, and with torque limits
back-calculation anti-windup), so it is not affine in the plant's state.
"""

import numpy as np

from ...config import Integral
from ...design.integral import design_integral, design_integral_lqr
from ...design.placement import pole_imaginary_parts, report_poles
from ...errors import DesignError
from ..controllers import MakeIntegralController
from .registry import ControllerKind, replace_alpha


def design(model, spec: Integral):
    """K, Ki on the augmented system (placement of the pattern plus ``integrator_poles``, or LQR); G = inv(dcgain)."""
    poles = report_poles(spec.alpha, pole_imaginary_parts(model.A))
    tracking = spec.tracking_time_s if spec.anti_windup else None
    if spec.method == "lqr":
        return design_integral_lqr(model.A, model.B, model.C, Q=np.diag(spec.Q), R=np.diag(spec.R),
                                   state_poles=poles, tracking_time_s=tracking)
    return design_integral(model.A, model.B, model.C, poles, integrator_poles=spec.integrator_poles, alpha=spec.alpha,
                           tracking_time_s=tracking)


def make_controller(design, *, C, x0, u0, torque_limits=None):
    """:func:`~arm_drake.systems.controllers.MakeIntegralController` with the design's anti-windup."""
    return MakeIntegralController(design, C, x0, u0, torque_limits=torque_limits,
                                  tracking_time_s=design.tracking_time_s)


def entries(model, spec: Integral, sf) -> dict:
    """The integral gain, whether the controller has anti-windup and its back-calculation time constant."""
    return {"Ki": sf.Ki, "anti_windup": sf.tracking_time_s is not None, "tracking_time_s": sf.tracking_time_s}


def with_alpha(spec: Integral, alpha):
    """Another pole pattern; refused for the LQR method, which has none."""
    if spec.method == "lqr":
        raise DesignError("alpha: an !Integral controller with method lqr has no pole pattern")
    return replace_alpha(spec, alpha)


KIND = ControllerKind(name="integral", schema=Integral, design=design, make_controller=make_controller,
                      affine=False, entries=entries, with_alpha=with_alpha, continuous_state=True)
