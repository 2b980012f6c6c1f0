"""Decoupling state feedback: the report's poles, each pair on its own joint (closed form)."""

from ...config import Decoupling
from ...design.decoupling import design_decoupling
from ...design.placement import pole_imaginary_parts, report_poles
from .registry import ControllerKind


def design(model, spec: Decoupling):
    """K cancelling the coupling and placing pair k on joint k; G = inv(dcgain)."""
    poles = report_poles(spec.alpha, pole_imaginary_parts(model.A))
    return design_decoupling(model.A, model.B, model.C, poles, alpha=spec.alpha)


KIND = ControllerKind(name="decoupling", schema=Decoupling, design=design)
