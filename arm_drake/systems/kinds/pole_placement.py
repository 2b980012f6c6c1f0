"""The report's controller: poles -alpha_k +- j w_k (Eq19), w_k from the open loop, K by Tits-Yang."""

from ...config import PolePlacement
from ...design.placement import (
    design_state_feedback,
    pole_imaginary_parts,
    report_poles,
)
from ...design.discrete import discrete_placement_gain
from .registry import ControllerKind


def design(model, spec: PolePlacement):
    """K placing the report's pattern for ``spec.alpha`` and G = inv(dcgain)."""
    poles = report_poles(spec.alpha, pole_imaginary_parts(model.A))
    return design_state_feedback(model.A, model.B, model.C, poles, allow_unstable=spec.allow_unstable, alpha=spec.alpha)


def discrete_gain(model, spec, sf, T):
    """The loop poles mapped by z = exp(s T), placed on the zero-order-hold model."""
    return discrete_placement_gain(model, sf, T)


KIND = ControllerKind(name="pole_placement", schema=PolePlacement, design=design, discrete_gain=discrete_gain)
