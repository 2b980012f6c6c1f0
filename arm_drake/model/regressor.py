"""The arm's dynamics regressor from Drake: tau = W(q, qdot, qddot) alpha, linear in lumped inertial parameters.

The route of the system-identification chapter of Drake's underactuated course: the arm's
``MultibodyPlant`` converted to symbolic (``ToSymbolic``), each link's mass, centre of mass and unit inertia,
each motor's mass and each actuator's rotor inertia made a ``symbolic.Variable``, Drake's inverse dynamics
evaluated symbolically, and ``DecomposeLumpedParameters`` splitting it into the regressor W, the lumped
parameters alpha (products such as m1 cx1) and what depends on no parameter (zero here).

Drake's lumped parameters can still be linearly dependent over all motions (a planar arm cannot tell every
combination apart).  :func:`base_columns` picks the identifiable (base) ones from the regressor's values at
random states, by QR with column pivoting, as the identification literature does (Gautier 1990); the
others are zero in a base estimate and their effect is carried by the base ones, the same for every state.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..config import ArmParameters, default_scenario
from .plant import MakeArmPlant, actuator_indices, arm_indexing

N = 3


@dataclass(frozen=True, kw_only=True)
class Regressor:
    """The regressor of one arm geometry (link lengths, gravity: what the lumped parameters do not hold).

    Attributes
    ----------
    names : tuple of str
        The lumped parameters, as Drake's expressions print (``(m1 * cx1)``, ``(m3 + mm3)``, ...).
    """

    names: tuple
    _W: object  # callable (q, v, vd) -> (3, P), in the plant's joint order
    _alpha: tuple  # symbolic lumped parameters
    _params: tuple  # the symbolic parameters, the plant's attributes they stand for
    _to_plant: np.ndarray
    _to_report: np.ndarray

    def matrix(self, q, qdot, qddot) -> np.ndarray:
        """W at states in the report's order, (..., 3) each: (..., 3, P), ``tau = W alpha`` [N m]."""
        S = self._to_plant  # v_plant = S qdot_report
        W = self._W(*(np.asarray(a, dtype=float) @ S.T for a in (q, qdot, qddot)))
        return self._to_report @ W

    def stacked(self, Q, Qd, Qdd) -> np.ndarray:
        """W of many states (T, 3) each, stacked sample by sample: (3 T, P)."""
        W = self.matrix(Q, Qd, Qdd)
        return W.reshape(-1, W.shape[-1])

    def parameters(self, arm: ArmParameters) -> np.ndarray:
        """The lumped parameters' values for ``arm`` (P,), read from the plant Drake builds for it (its
        URDF's inertias, the rotor model's terms included)."""
        from pydrake.symbolic import Evaluate

        plant = MakeArmPlant(arm)
        ctx = plant.CreateDefaultContext()
        env = {}
        for var, (kind, name, i) in self._params:
            if kind == "body":
                body = plant.GetBodyByName(name)
                if i == "m":
                    env[var] = body.get_mass(ctx)
                elif i in ("cx", "cy"):
                    env[var] = body.CalcCenterOfMassInBodyFrame(ctx)[0 if i == "cx" else 1]
                else:
                    env[var] = body.CalcSpatialInertiaInBodyFrame(ctx).get_unit_inertia().get_moments()[2]
            else:
                actuator = plant.get_joint_actuator(actuator_indices(plant)[i])
                env[var] = actuator.calc_reflected_inertia(ctx)
        return np.array([float(Evaluate(np.array([a]), env)[0, 0]) for a in self._alpha])


def _geometry_key(arm: ArmParameters) -> tuple:
    return (tuple(arm.link_lengths), float(arm.gravity))


@lru_cache(maxsize=8)
def _build(key: tuple) -> Regressor:
    from pydrake.multibody.tree import MultibodyForces_, SpatialInertia_, UnitInertia_
    from pydrake.symbolic import DecomposeLumpedParameters, Expression, MakeVectorVariable, Variable

    lengths, gravity = key
    arm = dataclasses.replace(default_scenario().arm, link_lengths=list(lengths), gravity=gravity,
                              rotor_model="reflected")
    plant = MakeArmPlant(arm)
    index = arm_indexing(plant)
    sym = plant.ToSymbolic()
    ctx = sym.CreateDefaultContext()
    q, v, vd = (MakeVectorVariable(N, name) for name in ("q", "v", "vd"))
    sym.SetPositions(ctx, q)
    sym.SetVelocities(ctx, v)
    params = []
    for i in range(N):
        link = sym.GetBodyByName(f"link{i + 1}")
        m, cx, cy, G = (Variable(f"{p}{i + 1}") for p in ("m", "cx", "cy", "G"))
        params += [(m, ("body", f"link{i + 1}", "m")), (cx, ("body", f"link{i + 1}", "cx")),
                   (cy, ("body", f"link{i + 1}", "cy")), (G, ("body", f"link{i + 1}", "G"))]
        # a planar arm's links turn about z: only G_zz (the unit inertia about the link frame's origin) acts
        link.SetSpatialInertiaInBodyFrame(ctx, SpatialInertia_[Expression](
            m, np.array([cx, cy, Expression(0.0)]), UnitInertia_[Expression](Expression(0.0), Expression(0.0), G),
            skip_validity_check=True))
        mm = Variable(f"mm{i + 1}")
        params.append((mm, ("body", f"motor{i + 1}", "m")))
        sym.GetBodyByName(f"motor{i + 1}").SetMass(ctx, mm)
        Ir = Variable(f"Ir{i + 1}")  # the reflected rotor inertia k^2 I_m
        params.append((Ir, ("actuator", None, i)))
        actuator = sym.get_joint_actuator(actuator_indices(sym)[i])
        actuator.SetRotorInertia(ctx, Ir)
        actuator.SetGearRatio(ctx, Expression(1.0))
    forces = MultibodyForces_[Expression](sym)
    sym.CalcForceElementsContribution(ctx, forces)
    tau = sym.CalcInverseDynamics(ctx, vd, forces)
    W, alpha, w0 = DecomposeLumpedParameters(tau, [p for p, _ in params])
    if any(not e.EqualTo(Expression(0.0)) for e in w0):  # a term with no parameter: gravity on nothing
        raise AssertionError("the arm's inverse dynamics has a parameter-free term")  # pragma: no cover
    # Drake's expressions, through sympy's lambdify, evaluate on whole logs at once (numpy arrays in and
    # out); Drake's own Evaluate costs a millisecond a state
    import sympy

    from pydrake.symbolic import to_sympy

    variables = list(q) + list(v) + list(vd)
    sym_vars = [to_sympy(x) for x in variables]
    rows, cols = W.shape
    fn = sympy.lambdify(sym_vars, [to_sympy(W[i, j]) for i in range(rows) for j in range(cols)], modules="numpy")

    def evaluate(qv, vv, vdv):
        """W at states (..., 3) each, in the plant's order: (..., 3, P)."""
        qv, vv, vdv = (np.asarray(a, dtype=float) for a in (qv, vv, vdv))
        out = fn(*[a[..., k] for a in (qv, vv, vdv) for k in range(N)])
        # lambdify gives a scalar where an entry is constant: broadcast each to the states' shape
        shape = qv.shape[:-1]
        flat = np.stack([np.broadcast_to(np.asarray(e, dtype=float), shape) for e in out], axis=-1)
        return flat.reshape(*shape, rows, cols)

    V = index.velocity_matrix()  # qdot_report = V v_plant
    return Regressor(names=tuple(str(a) for a in alpha), _W=evaluate, _alpha=tuple(alpha), _params=tuple(params),
                     _to_plant=V.T, _to_report=V)


def arm_regressor(arm: ArmParameters) -> Regressor:
    """The regressor of ``arm``'s geometry (built once per link lengths and gravity).

    Examples
    --------
    >>> import numpy as np, arm_drake as ad
    >>> arm = ad.default_scenario().arm
    >>> reg = ad.arm_regressor(arm)
    >>> len(reg.names), reg.names[1]
    (13, '(m2 + mm2 + m3 + mm3)')
    """
    return _build(_geometry_key(arm))


def base_columns(W: np.ndarray, *, rtol: float = 1e-9) -> np.ndarray:
    """The indices of W's identifiable columns (QR with column pivoting): those whose columns are independent
    over the states W was evaluated at, in W's order."""
    from scipy.linalg import qr

    _, R, piv = qr(W, mode="economic", pivoting=True)
    d = np.abs(np.diag(R))
    rank = int(np.sum(d > rtol * d[0]))
    return np.sort(piv[:rank])


__all__ = ["Regressor", "arm_regressor", "base_columns"]
