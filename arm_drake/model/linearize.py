"""Linear models of the arm at an operating point, from four sources.

``drake``
    The URDF's ``MultibodyPlant``, linearized alone in its own context with
    explicit port indices.  At the report's point (tau = tau0 from the
    configuration, 0 in the report) the point is not an equilibrium
    (report erratum E3, docs/report-errata.md), so ``FirstOrderTaylorApproximation`` is used and the
    drift ``f0 = f(x0, u0)`` is returned; at ``equilibrium`` the input is
    ``u0 = g(q0)`` and Drake's ``Linearize`` runs with its equilibrium check on.
``symbolic``
    The sympy derivation with the corrected Jacobian.
``symbolic-as-printed``
    The sympy derivation with the report's J_PM(:,:,3) (report erratum E1); reproduces Eq15.
``eq15``
    The report's printed matrices (only at the report's point).

Every model is expressed as ``xdot = f0 + A (x - x0) + B (u - u0)``,
``y = C x + D u`` with x = [q; qdot], u = tau, C = [I 0].
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Callable, Optional

import numpy as np

from ..config import POINTS, SOURCES, ArmParameters, Scenario
from ..errors import ModelError, one_line
from . import report_data

#: Tolerance of Drake's equilibrium check, |f(x0, u0)| [rad/s^2].
EQUILIBRIUM_TOLERANCE = 1e-6


@dataclass(frozen=True, kw_only=True)
class LinearModel:
    """A linearization ``xdot = f0 + A (x - x0) + B (u - u0)``, ``y = C x + D u``.

    Attributes
    ----------
    A, B, C, D : ndarray
        Shapes (6, 6), (6, 3), (3, 6), (3, 3).
    q0, v0, u0 : ndarray
        Operating point: joint angles [rad], rates [rad/s], torques [N m].
    f0_ : ndarray or None
        Drift at the point [rad/s, rad/s^2]; zero at an equilibrium; read it as ``f0``.
    f0_of : callable, optional
        Computes the drift on first use instead (Eq15's, which needs the symbolic derivation).
    source, at : str
        Which model and which point produced it.
    note : str
        Provenance in words.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    q0: np.ndarray
    v0: np.ndarray
    u0: np.ndarray
    f0_: Optional[np.ndarray]
    source: str
    at: str
    note: str = ""
    f0_of: Optional[Callable[[], np.ndarray]] = field(default=None, repr=False, compare=False)

    @cached_property
    def f0(self) -> np.ndarray:
        """Drift f(x0, u0) [rad/s, rad/s^2]; computed on first use when the model was given a recipe."""
        return np.asarray(self.f0_ if self.f0_of is None else self.f0_of(), dtype=float)

    @property
    def x0(self) -> np.ndarray:
        return np.concatenate([self.q0, self.v0])

    def is_equilibrium(self, tol: float = EQUILIBRIUM_TOLERANCE) -> bool:
        return bool(np.max(np.abs(self.f0)) <= tol)


def output_matrix() -> np.ndarray:
    """C = [I 0] (Eq13): the joint angles are measured."""
    return np.hstack([np.eye(3), np.zeros((3, 3))])


def _check(source: str, at: str) -> None:
    if source not in SOURCES:
        raise ModelError(f"source: expected one of {', '.join(SOURCES)}, got {source!r}")
    if at not in POINTS:
        raise ModelError(f"at: expected one of {', '.join(POINTS)}, got {at!r}")


def gravity_torque(arm: ArmParameters, q0) -> np.ndarray:
    """u0 = g(q0) [N m] from the Drake plant (holds the arm still at q0)."""
    # lazy: Drake's multibody (the eq15 model and the search need none)
    from .plant import MakeArmPlant, dynamics_terms

    plant = MakeArmPlant(arm)
    return dynamics_terms(plant, plant.CreateDefaultContext(), np.asarray(q0, dtype=float), np.zeros(3))[2]


def linearize_drake(arm: ArmParameters, q0, tau0=None, at: str = "report") -> LinearModel:
    """Linearize the URDF's ``MultibodyPlant`` alone, in its own context.

    Parameters
    ----------
    arm : ArmParameters
    q0 : array_like, shape (3,)
        Joint angles of the point [rad]; qdot0 = 0.
    tau0 : array_like, shape (3,), optional
        Torques at the report's point [N m] (default 0); ignored at ``equilibrium``.
    at : {"report", "equilibrium"}
    """
    from pydrake.systems.framework import OutputPortSelection
    from pydrake.systems.primitives import FirstOrderTaylorApproximation

    _check("drake", at)
    q0 = np.asarray(q0, dtype=float)
    lin = EquilibriumLinearizer(arm)
    if at == "equilibrium":
        u0 = lin.hold_torque(q0)
        for i, limit in enumerate(arm.effort_limits or ()):
            # the actuators clamp to their effort limits: no torque within them holds the arm at q0
            if abs(u0[i]) > limit:
                raise ModelError(f"arm.effort_limits[{i}]: {limit:g} N m is below the torque that holds the arm at "
                                 f"its operating point, |g(q0)| = {abs(u0[i]):.6g} N m; expected a limit above it")
        _, A, B = lin(q0)
        return LinearModel(A=A, B=B, C=output_matrix(), D=np.zeros((3, 3)), q0=q0, v0=np.zeros(3), u0=u0,
                           f0_=np.zeros(6), source="drake", at=at,
                           note="Drake Linearize at u0 = g(q0), equilibrium check on")
    plant, ctx, idx = lin.plant, lin.context, lin.indexing
    x0_plant = idx.to_plant_state(np.concatenate([q0, np.zeros(3)]))
    plant.SetPositionsAndVelocities(ctx, x0_plant)
    u0 = np.zeros(3) if tau0 is None else np.asarray(tau0, dtype=float)
    port = plant.get_actuation_input_port()
    port.FixValue(ctx, idx.to_plant_actuation(u0))
    sys = FirstOrderTaylorApproximation(plant, ctx, input_port_index=port.get_index(),
                                        output_port_index=OutputPortSelection.kNoOutput)
    # Drake's affine form is xdot = A x + B u + f0 in absolute coordinates,
    # so its f0 is f(x0, u0) - A x0 - B u0; recover the drift f(x0, u0).
    f0_plant = np.asarray(sys.f0()) + sys.A() @ x0_plant + sys.B() @ idx.to_plant_actuation(u0)
    P, S = idx.state_matrix(), idx.actuation_matrix()
    return LinearModel(A=P @ sys.A() @ P.T, B=P @ sys.B() @ S.T, C=output_matrix(), D=np.zeros((3, 3)), q0=q0,
                       v0=np.zeros(3), u0=u0, f0_=P @ f0_plant, source="drake", at=at,
                       note="Drake FirstOrderTaylorApproximation at the configured point (not an equilibrium "
                            "when f0 != 0)")


class EquilibriumLinearizer:
    """The arm linearized at rest at any pose, u0 = g(q), in report order: ``lin(q) -> (u0, A, B)``.

    Drake's ``Linearize`` with its equilibrium check, on one plant and one context kept for every pose
    (building the plant costs 20 times one linearization); :func:`linearize_drake` at ``equilibrium`` is
    one call. No effort limit is checked here (a gain table covers poses the actuators may not hold).

    Attributes
    ----------
    plant, context, indexing
        The plant, its context and its report-order maps (:func:`~arm_drake.model.plant.arm_indexing`).
    """

    def __init__(self, arm: ArmParameters):
        # lazy: Drake's multibody (the eq15 model and the search need none)
        from .plant import MakeArmPlant, arm_indexing

        self.plant = MakeArmPlant(arm)
        self.context = self.plant.CreateDefaultContext()
        self.indexing = arm_indexing(self.plant)

    def hold_torque(self, q) -> np.ndarray:
        """g(q) [N m]: the torque that holds the arm at rest at ``q``; the context is left at (q, 0)."""
        idx = self.indexing
        self.plant.SetPositionsAndVelocities(self.context, idx.to_plant_state(
            np.concatenate([np.asarray(q, dtype=float), np.zeros(3)])))
        return -idx.velocity_matrix() @ self.plant.CalcGravityGeneralizedForces(self.context)

    def __call__(self, q) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        from pydrake.systems.framework import OutputPortSelection
        from pydrake.systems.primitives import Linearize

        u0 = self.hold_torque(q)
        port = self.plant.get_actuation_input_port()
        port.FixValue(self.context, self.indexing.to_plant_actuation(u0))
        sys = Linearize(self.plant, self.context, input_port_index=port.get_index(),
                        output_port_index=OutputPortSelection.kNoOutput,
                        equilibrium_check_tolerance=EQUILIBRIUM_TOLERANCE)
        P, S = self.indexing.state_matrix(), self.indexing.actuation_matrix()
        return u0, P @ sys.A() @ P.T, P @ sys.B() @ S.T


def linearize_symbolic(arm: ArmParameters, q0, tau0=None, at: str = "report", *, variant: str = "corrected") -> LinearModel:
    """Linearize the sympy derivation (exact derivatives) at (q0, 0, tau0)."""
    # lazy: sympy, only for a symbolic model
    from .symbolic import derive, param_vector

    _check("symbolic", at)
    q0 = np.asarray(q0, dtype=float)
    model = derive(variant, arm.rotor_model)
    p = param_vector(arm)
    if at == "equilibrium":
        u0 = model.g(q0, p)
    else:
        u0 = np.zeros(3) if tau0 is None else np.asarray(tau0, dtype=float)
    A, B, f0 = model.linearize(q0, u0, p)
    source = "symbolic" if variant == "corrected" else "symbolic-as-printed"
    note = f"sympy derivation, Jacobian {variant}, rotor model {arm.rotor_model}"
    return LinearModel(A=A, B=B, C=output_matrix(), D=np.zeros((3, 3)), q0=q0, v0=np.zeros(3), u0=u0, f0_=f0,
                       source=source, at=at, note=note)


def eq15_model(config: Scenario | None = None) -> LinearModel:
    """The report's printed Eq15, at the report's point q0 = (-pi/2, pi/2, 0), tau = 0.

    The report prints no drift; ``f0`` is that of the as-printed derivation at
    the same point (with ``config``'s arm, the default when None), which is
    what the printed A and B were linearized from.
    """
    arm = config.arm if config is not None else ArmParameters()
    q0 = np.array([-np.pi / 2, np.pi / 2, 0.0])
    return LinearModel(
        A=report_data.EQ15_A.copy(), B=report_data.EQ15_B.copy(), C=output_matrix(), D=np.zeros((3, 3)), q0=q0,
        v0=np.zeros(3), u0=np.zeros(3), f0_=None, source="eq15", at="report",
        note=report_data.PROVENANCE["EQ15_A"] + "; f0 from symbolic-as-printed (the report prints none)",
        # the drift needs sympy; computed only when asked for (the search never does)
        f0_of=lambda: linearize_symbolic(arm, q0, np.zeros(3), "report", variant="as_printed").f0,
    )


def linear_model(config: Scenario, source: str = "drake", at: str = "report") -> LinearModel:
    """The linear model of ``config``'s arm from ``source`` at ``at``.

    Parameters
    ----------
    config : Scenario
    source : {"eq15", "symbolic-as-printed", "symbolic", "drake"}
    at : {"report", "equilibrium"}
        ``report``: the configured operating point with its torques (the
        report's tau = 0 by default); ``equilibrium``: the same q0 with
        u0 = g(q0).

    Raises
    ------
    ModelError
        For an unknown source or point, ``eq15`` away from the report's point, or
        parameters that pass validation but give no finite linear model (one line,
        naming what was expected).

    Examples
    --------
    >>> import arm_drake as ad
    >>> m = ad.linear_model(ad.default_scenario(), "drake", "equilibrium")
    >>> m.A.shape, m.is_equilibrium()
    ((6, 6), True)
    """
    _check(source, at)
    op = config.operating_point
    if source == "eq15":
        if at != "report":
            raise ModelError("at: the report prints Eq15 only at its own point; expected at='report' with source eq15")
        return eq15_model(config)
    try:
        # an overflow on the way makes every number after it meaningless: stop there
        with np.errstate(over="raise", invalid="raise", divide="raise"):
            if source == "drake":
                model = linearize_drake(config.arm, op.q, op.tau, at)
            else:
                variant = "as_printed" if source == "symbolic-as-printed" else "corrected"
                model = linearize_symbolic(config.arm, op.q, op.tau, at, variant=variant)
            finite = all(np.all(np.isfinite(v)) for v in (model.A, model.B, model.f0, model.u0))
    except (RuntimeError, ArithmeticError, np.linalg.LinAlgError) as exc:
        # Drake refuses a plant it cannot integrate (a joint whose outboard bodies
        # have no inertia about it); numpy a singular or overflowing mass matrix
        raise ModelError(
            f"arm: the {source} model cannot be linearized at the {at} point ({one_line(exc)}); expected "
            "every link (with what it carries) to have inertia about its joint and magnitudes double "
            "precision can hold"
        ) from None
    if not finite:
        raise ModelError(
            f"arm: the {source} linear model at the {at} point is not finite (inf or nan in A, B or the drift); "
            "expected parameter magnitudes double precision can hold"
        )
    return model
