"""Decoupling state feedback: the report's poles, each pair on its own joint (closed form)."""

from ...config import Decoupling
from ...design.decoupling import design_decoupling
from ...design.discrete import discrete_placement_gain
from ...design.placement import pole_imaginary_parts, report_poles
from .registry import ControllerKind


def design(model, spec: Decoupling):
    """K cancelling the coupling and placing pair k on joint k; G = inv(dcgain)."""
    poles = report_poles(spec.alpha, pole_imaginary_parts(model.A))
    return design_decoupling(model.A, model.B, model.C, poles, alpha=spec.alpha)


def discrete_gain(model, spec, sf, T):
    """The loop poles mapped by z = exp(s T), placed on the zero-order-hold model."""
    return discrete_placement_gain(model, sf, T)


KIND = ControllerKind(name="decoupling", schema=Decoupling, design=design, discrete_gain=discrete_gain)
