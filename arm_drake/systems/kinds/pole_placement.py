"""The report's controller: poles -alpha_k +- j w_k (Eq19), w_k from the open loop, K by Tits-Yang."""

from ...config import PolePlacement
from ...design.placement import (
    design_state_feedback,
    pole_imaginary_parts,
    report_poles,
)
from .registry import ControllerKind


def design(model, spec: PolePlacement):
    """K placing the report's pattern for ``spec.alpha`` and G = inv(dcgain)."""
    poles = report_poles(spec.alpha, pole_imaginary_parts(model.A))
    return design_state_feedback(model.A, model.B, model.C, poles, allow_unstable=spec.allow_unstable, alpha=spec.alpha)


KIND = ControllerKind(name="pole_placement", schema=PolePlacement, design=design)
