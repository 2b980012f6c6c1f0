"""Independent symbolic derivation (sympy) of the report's Lagrangian model, Eq1-Eq13.

Written the way the report writes it: forward kinematics (Eq1), the four
Jacobian families J_Pl, J_Ol, J_PM, J_OM (Eq2), the inertia matrix as a sum over
links and motors (Eq4), C(q, qdot) from Christoffel symbols (Eq5), the gravity
term from the Jacobians (Eq6), and the linearization of
``qddot = B^-1 (tau - C qdot - g)`` (Eq7-Eq13).  Nothing here uses Drake: it is
the independent reference the Drake model is checked against.

Parameters stay symbols, so one derivation serves every configuration; numeric
values enter only when the lambdified functions are evaluated.  A process
derives each (variant, rotor model) once (see :func:`derive`).

Two Jacobian variants:

``corrected`` (default)
    J_PM(:,:,3) column 2 is the true derivative of motor 3's position,
    (-a2 sin theta12, a2 cos theta12, 0).
``as_printed``
    the report's J_PM(:,:,3) column 2, (-a1 sin theta1, a1 cos theta1, 0)
    (report erratum E1, docs/report-errata.md); reproduces Eq15.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import lru_cache
from typing import Callable

import numpy as np
import sympy as sp
from sympy.simplify.fu import TR8

from ..config import ROTOR_MODELS, ArmParameters
from ..errors import ModelError

VARIANTS = ("corrected", "as_printed")

# --- symbols ---------------------------------------------------------------
theta = sp.symbols("theta1:4", real=True)
dtheta = sp.symbols("dtheta1:4", real=True)
tau = sp.symbols("tau1:4", real=True)
a = sp.symbols("a1:4", positive=True)
l = sp.symbols("l1:4", positive=True)
m_l = sp.symbols("m_l1:4", positive=True)
m_m = sp.symbols("m_m1:4", positive=True)
I_l = sp.symbols("I_l1:4", nonnegative=True)
I_m = sp.symbols("I_m1:4", nonnegative=True)
k_r = sp.symbols("k_r1:4", positive=True)
g_0 = sp.Symbol("g_0", nonnegative=True)

#: Order of the numeric parameter vector taken by the lambdified functions.
PARAM_SYMBOLS = (*a, *l, *m_l, *m_m, *I_l, *I_m, *k_r, g_0)


def param_vector(arm: ArmParameters) -> np.ndarray:
    """Numeric values in the order of :data:`PARAM_SYMBOLS`."""
    return np.array(
        [
            *arm.link_lengths,
            *arm.com_distances,
            *arm.link_masses,
            *arm.motor_masses,
            *arm.link_inertias,
            *arm.rotor_inertias,
            *arm.gear_ratios,
            arm.gravity,
        ],
        dtype=float,
    )


def _check_choice(variant: str, rotor_model: str) -> None:
    if variant not in VARIANTS:
        raise ModelError(f"variant: expected one of {', '.join(VARIANTS)}, got {variant!r}")
    if rotor_model not in ROTOR_MODELS:
        raise ModelError(f"rotor_model: expected one of {', '.join(ROTOR_MODELS)}, got {rotor_model!r}")


# --- Eq1: forward kinematics ------------------------------------------------
def forward_kinematics() -> dict[str, sp.Matrix]:
    """Joint, centre-of-mass and tip positions in the arm plane (Eq1).

    Uses the code's convention x = a cos(theta), y = a sin(theta), angles from
    +x (the text of Eq1 swaps sin and cos; the code's ``P1 = [l1*c1; l2*s1; 0]``
    has l2 for l1, report erratum E8, docs/report-errata.md; both are corrected here).

    Returns
    -------
    dict
        ``joint1..3`` (motor positions), ``com1..3`` (link centres of mass),
        ``tip`` (end of link 3); each a 3x1 matrix (x, y, 0).
    """
    t1, t12, t123 = theta[0], theta[0] + theta[1], theta[0] + theta[1] + theta[2]
    angles = (t1, t12, t123)

    def u(t):
        return sp.Matrix([sp.cos(t), sp.sin(t), 0])

    joints = [sp.zeros(3, 1)]
    for i in range(3):
        joints.append(joints[-1] + a[i] * u(angles[i]))
    out = {f"joint{i + 1}": joints[i] for i in range(3)}
    for i in range(3):
        out[f"com{i + 1}"] = joints[i] + l[i] * u(angles[i])
    out["tip"] = joints[3]
    return out


# --- Eq2: Jacobians ---------------------------------------------------------
def jacobians(variant: str = "corrected", rotor_model: str = "full") -> dict[str, list[sp.Matrix]]:
    """The four Jacobian families of Eq2, each a list of three 3x3 matrices.

    J_Pl and J_PM are written out as the report prints them (not differentiated
    from Eq1), so that the ``as_printed`` variant can carry its erratum.

    Parameters
    ----------
    variant : {"corrected", "as_printed"}
    rotor_model : {"full", "reflected"}
        ``full``: J_OM rows (1, .., 1, k_r,i, 0, ..) as printed;
        ``reflected``: only k_r,i on the joint's own column.
    """
    _check_choice(variant, rotor_model)
    s1, c1 = sp.sin(theta[0]), sp.cos(theta[0])
    s12, c12 = sp.sin(theta[0] + theta[1]), sp.cos(theta[0] + theta[1])
    s123, c123 = sp.sin(sum(theta)), sp.cos(sum(theta))
    a1, a2, _ = a
    l1, l2, l3 = l
    Z = sp.zeros(3, 3)
    JPl = [
        sp.Matrix([[-l1 * s1, 0, 0], [l1 * c1, 0, 0], [0, 0, 0]]),
        sp.Matrix([[-a1 * s1 - l2 * s12, -l2 * s12, 0], [a1 * c1 + l2 * c12, l2 * c12, 0], [0, 0, 0]]),
        sp.Matrix(
            [
                [-a1 * s1 - a2 * s12 - l3 * s123, -a2 * s12 - l3 * s123, -l3 * s123],
                [a1 * c1 + a2 * c12 + l3 * c123, a2 * c12 + l3 * c123, l3 * c123],
                [0, 0, 0],
            ]
        ),
    ]
    JOl = [
        sp.Matrix([[0, 0, 0], [0, 0, 0], [1, 0, 0]]),
        sp.Matrix([[0, 0, 0], [0, 0, 0], [1, 1, 0]]),
        sp.Matrix([[0, 0, 0], [0, 0, 0], [1, 1, 1]]),
    ]
    if variant == "as_printed":
        # report erratum E1, docs/report-errata.md: the report's second column repeats motor 2's lever a1.
        col2 = (-a1 * s1, a1 * c1)
    else:
        col2 = (-a2 * s12, a2 * c12)
    JPM = [
        Z.copy(),
        sp.Matrix([[-a1 * s1, 0, 0], [a1 * c1, 0, 0], [0, 0, 0]]),
        sp.Matrix([[-a1 * s1 - a2 * s12, col2[0], 0], [a1 * c1 + a2 * c12, col2[1], 0], [0, 0, 0]]),
    ]
    k1, k2, k3 = k_r
    if rotor_model == "full":
        JOM = [
            sp.Matrix([[0, 0, 0], [0, 0, 0], [k1, 0, 0]]),
            sp.Matrix([[0, 0, 0], [0, 0, 0], [1, k2, 0]]),
            sp.Matrix([[0, 0, 0], [0, 0, 0], [1, 1, k3]]),
        ]
    else:
        JOM = [
            sp.Matrix([[0, 0, 0], [0, 0, 0], [k1, 0, 0]]),
            sp.Matrix([[0, 0, 0], [0, 0, 0], [0, k2, 0]]),
            sp.Matrix([[0, 0, 0], [0, 0, 0], [0, 0, k3]]),
        ]
    return {"J_Pl": JPl, "J_Ol": JOl, "J_PM": JPM, "J_OM": JOM}


# --- Eq4-Eq6 ----------------------------------------------------------------
def inertia_matrix(J: dict[str, list[sp.Matrix]]) -> sp.Matrix:
    """B(q) of Eq4: sum of m J_P^T J_P + J_O^T R I R^T J_O over links and motors."""
    R = sp.Matrix([0, 0, 1])  # every rotation axis is the plane normal
    B = sp.zeros(3, 3)
    for i in range(3):
        B += m_l[i] * (J["J_Pl"][i].T * J["J_Pl"][i])
        B += J["J_Ol"][i].T * (R * I_l[i] * R.T) * J["J_Ol"][i]
        B += m_m[i] * (J["J_PM"][i].T * J["J_PM"][i])
        B += J["J_OM"][i].T * (R * I_m[i] * R.T) * J["J_OM"][i]
    # Product-to-sum (TR8) then expand collapses s_a s_b + c_a c_b to cos(a - b)
    # exactly, the form the report prints, in a fraction of trigsimp's time.
    return B.applyfunc(lambda e: sp.expand(TR8(sp.expand(e))))


def coriolis_matrix(B: sp.Matrix) -> sp.Matrix:
    """C(q, qdot) of Eq5 from the Christoffel symbols of B."""
    C = sp.zeros(3, 3)
    for i in range(3):
        for j in range(3):
            C[i, j] = sum(
                sp.Rational(1, 2)
                * (B[i, j].diff(theta[k]) + B[i, k].diff(theta[j]) - B[j, k].diff(theta[i]))
                * dtheta[k]
                for k in range(3)
            )
    return C.applyfunc(sp.expand)


def gravity_vector(J: dict[str, list[sp.Matrix]]) -> sp.Matrix:
    """g(q) of Eq6 with g0 = (0, -g_0, 0)."""
    g0 = sp.Matrix([0, -g_0, 0])
    g = sp.zeros(3, 1)
    for i in range(3):
        g -= m_l[i] * (g0.T * J["J_Pl"][i]).T + m_m[i] * (g0.T * J["J_PM"][i]).T
    return g.applyfunc(sp.expand)


def skew_matrix_N(B: sp.Matrix, C: sp.Matrix) -> sp.Matrix:
    """N = Bdot - 2C."""
    Bdot = sum((B.diff(theta[k]) * dtheta[k] for k in range(3)), sp.zeros(3, 3))
    return Bdot - 2 * C


def prove_skew_symmetry(B: sp.Matrix, C: sp.Matrix) -> sp.Matrix:
    """Return ``simplify(N + N^T)``; the zero matrix proves N is skew-symmetric."""
    N = skew_matrix_N(B, C)
    return (N + N.T).applyfunc(lambda e: sp.simplify(sp.expand(e)))


# --- numeric model ----------------------------------------------------------
@dataclass(kw_only=True)
class SymbolicModel:
    """Lambdified B(q), C(q, qdot), g(q) and their q-derivatives.

    Every function takes ``(q, params)`` (``C`` takes ``(q, qdot, params)``),
    where ``params`` is :func:`param_vector` of an :class:`ArmParameters`.
    """

    variant: str
    rotor_model: str
    exprs: dict
    _B: Callable
    _C: Callable
    _g: Callable
    _dB: Callable
    _dg: Callable
    derive_seconds: float = 0.0

    def B(self, q, params) -> np.ndarray:
        return np.asarray(self._B(*q, *params), dtype=float)

    def C(self, q, qd, params) -> np.ndarray:
        return np.asarray(self._C(*q, *qd, *params), dtype=float)

    def g(self, q, params) -> np.ndarray:
        return np.asarray(self._g(*q, *params), dtype=float).reshape(3)

    def dB(self, q, params) -> np.ndarray:
        """dB/dq_k stacked as an array of shape (3, 3, 3), last index k."""
        return np.asarray(self._dB(*q, *params), dtype=float).reshape(3, 3, 3)

    def dg(self, q, params) -> np.ndarray:
        """dg/dq, shape (3, 3): [i, k] = d g_i / d q_k."""
        return np.asarray(self._dg(*q, *params), dtype=float).reshape(3, 3)

    def forward_dynamics(self, q, qd, tau_, params) -> np.ndarray:
        """qddot = B^-1 (tau - C qdot - g), Eq8."""
        return np.linalg.solve(self.B(q, params), np.asarray(tau_) - self.C(q, qd, params) @ qd - self.g(q, params))

    def linearize(self, q0, tau0, params) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A, B (Eq11, Eq12) and the drift f0 = f(x0, tau0) at (q0, qdot0 = 0, tau0).

        Exact derivatives: at qdot = 0 the term C(q, qdot) qdot is quadratic in
        qdot and drops out of A, and d(B^-1)/dq_k = -B^-1 (dB/dq_k) B^-1, so
        ``d qddot / d q_k = -B^-1 (dB/dq_k qddot0 + dg/dq_k)`` with
        ``qddot0 = B^-1 (tau0 - g)``.
        """
        q0 = np.asarray(q0, dtype=float)
        tau0 = np.asarray(tau0, dtype=float)
        Bm = self.B(q0, params)
        qdd0 = np.linalg.solve(Bm, tau0 - self.g(q0, params))
        dB = self.dB(q0, params)
        dg = self.dg(q0, params)
        rhs = np.column_stack([dB[:, :, k] @ qdd0 + dg[:, k] for k in range(3)])
        A = np.zeros((6, 6))
        A[:3, 3:] = np.eye(3)
        A[3:, :3] = -np.linalg.solve(Bm, rhs)
        Bin = np.zeros((6, 3))
        Bin[3:, :] = np.linalg.inv(Bm)
        f0 = np.concatenate([np.zeros(3), qdd0])
        return A, Bin, f0


def _build_exprs(variant: str, rotor_model: str) -> dict:
    J = jacobians(variant, rotor_model)
    B = inertia_matrix(J)
    C = coriolis_matrix(B)
    g = gravity_vector(J)
    dB = [B.diff(theta[k]) for k in range(3)]
    dg = g.jacobian(sp.Matrix(theta))
    return {"B": B, "C": C, "g": g, "dB": dB, "dg": dg}


def _lambdify(exprs: dict) -> tuple:
    args_q = (*theta, *PARAM_SYMBOLS)
    fB = sp.lambdify(args_q, exprs["B"], modules="numpy", cse=True)
    fC = sp.lambdify((*theta, *dtheta, *PARAM_SYMBOLS), exprs["C"], modules="numpy", cse=True)
    fg = sp.lambdify(args_q, exprs["g"], modules="numpy", cse=True)
    dB_stack = sp.Array([[[exprs["dB"][k][i, j] for k in range(3)] for j in range(3)] for i in range(3)])
    fdB = sp.lambdify(args_q, dB_stack, modules="numpy", cse=True)
    fdg = sp.lambdify(args_q, exprs["dg"], modules="numpy", cse=True)
    return fB, fC, fg, fdB, fdg


@lru_cache(maxsize=None)
def _derive_cached(variant: str, rotor_model: str) -> SymbolicModel:
    t0 = time.perf_counter()
    exprs = _build_exprs(variant, rotor_model)
    funcs = _lambdify(exprs)
    fB, fC, fg, fdB, fdg = funcs
    return SymbolicModel(variant=variant, rotor_model=rotor_model, exprs=exprs, _B=fB, _C=fC, _g=fg, _dB=fdB, _dg=fdg,
                         derive_seconds=time.perf_counter() - t0)


def derive(variant: str = "corrected", rotor_model: str = "full", *, use_cache: bool = True) -> SymbolicModel:
    """Derive (or load) the symbolic model and return its numeric functions.

    Parameters
    ----------
    variant : {"corrected", "as_printed"}
        Jacobian J_PM(:,:,3) as corrected or as printed in the report (report erratum E1).
    rotor_model : {"full", "reflected"}
    use_cache : bool
        Reuse this process's earlier derivation.  ``False`` always derives
        anew, e.g. for the cold benchmark.

    Notes
    -----
    Nothing is cached on disk: a derivation is cheap (``benchmarks/model.py``
    times it), less than a disk cache would be worth its risks (a corrupt or
    foreign file, code executed by unpickling).
    """
    _check_choice(variant, rotor_model)
    if not use_cache:
        return _derive_cached.__wrapped__(variant, rotor_model)
    return _derive_cached(variant, rotor_model)
