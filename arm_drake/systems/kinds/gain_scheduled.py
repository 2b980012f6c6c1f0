"""Gain scheduling: the report's pole placement repeated on a grid of poses, interpolated at the current pose.

At every pose p of a grid over the three joints (``poses_per_joint`` breakpoints each over one turn) the arm
is linearized at rest with u_p = g(p) (Drake's ``Linearize``) and the report's pattern placed there:
``K_p``, ``G_p``. The controller applies the design of the pose it is at,

    u = u_p + G_p (q_ref - q) - K_p [0; qdot],   p = q (wrapped into [-pi, pi)),

which is the report's law ``u_p + G_p (q_ref - p) - K_p (x - [p; 0])`` with p = q. Since G_p = K_p,q + dg/dq at
p (the prescaler of a loop with unit static gain), the loop linearized at rest at any grid pose is the
report's design at that pose. The table (u_p, K_p, G_p) is interpolated multilinearly; between poses the hold
torque is interpolated too, as a gain table on a processor would be, so a pose off the grid keeps a small
offset. A node is designed when a run first needs it (:class:`SchedulingTable`).

On the linear model (``--plant linear``) the kind runs its design at the operating point: the report's
pole placement there (``K`` and ``G`` of its design).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from ...config import GainScheduled, PolePlacement
from ...design.placement import StateFeedbackDesign, design_state_feedback, pole_imaginary_parts, report_poles
from ...errors import DesignError, ModelError
from ...model.linearize import EquilibriumLinearizer, output_matrix
from .pole_placement import design as pole_placement_design
from .registry import ControllerKind


def wrap(q) -> np.ndarray:
    """Angles [rad] into [-pi, pi)."""
    return (np.asarray(q, dtype=float) + np.pi) % (2 * np.pi) - np.pi


#: The 8 corners of a grid cell, as index offsets.
_CORNERS = np.array(list(np.ndindex(2, 2, 2)))


def _axis_cell(qk: float, spacing: float, top: int) -> tuple[int, float]:
    """On one joint's axis: the lower corner's index of the cell holding the angle ``qk`` [rad] (wrapped into
    [-pi, pi)) and how far across the cell it is, in [0, 1]. Python floats: it runs at every integrator step."""
    sk = ((qk + math.pi) % (2 * math.pi)) / spacing  # wrap() into [0, 2 pi), in grid steps
    lk = min(math.floor(sk), top)
    return lk, sk - lk


def _axis_cells(q: np.ndarray, spacing: np.ndarray, top: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_axis_cell` of every angle of ``q`` (T, 3) at once, the same doubles (the same IEEE operations,
    elementwise; tested): lower corners (T, 3) int and fractions (T, 3)."""
    sk = np.remainder(q + math.pi, 2 * math.pi) / spacing
    lk = np.minimum(np.floor(sk), top)
    return lk.astype(int), sk - lk


class SchedulingTable:
    """The report's design at the poses of a grid over one turn of each joint, designed when first needed.

    A run visits a few cells of the grid; designing only their corners (about 40 ms each, scipy's
    Tits-Yang placement) makes a fine grid affordable. A node's design does not depend on when it is made.

    Parameters
    ----------
    arm : ArmParameters
    spec : GainScheduled
    """

    def __init__(self, arm, spec: GainScheduled):
        self.alpha = list(spec.alpha)
        self.counts = np.asarray(spec.poses_per_joint, dtype=int)
        self.breakpoints = tuple(np.linspace(-np.pi, np.pi, n) for n in self.counts)
        self._spacing = 2 * np.pi / (self.counts - 1)
        self._spacing_list, self._top = self._spacing.tolist(), (self.counts - 2).tolist()
        self._linearize = EquilibriumLinearizer(arm)
        self._nodes: dict = {}
        self._last = None  # (cell key, stacked corners) of the last call of _cell

    @property
    def designed(self) -> int:
        """How many nodes have been designed so far."""
        return len(self._nodes)

    def pose(self, node) -> np.ndarray:
        """The pose [rad] of the grid node ``node`` (three indices)."""
        return np.array([self.breakpoints[k][i] for k, i in enumerate(node)])

    def node(self, node) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(u0 [N m], K (3, 6), G (3, 3)) of the report's pattern placed at the node's pose.

        Raises
        ------
        DesignError
            When the pattern cannot be placed there (naming the pose).
        """
        node = tuple(int(i) for i in node)
        if node not in self._nodes:
            p = self.pose(node)
            u0, A, B = self._linearize(p)
            try:
                sf = design_state_feedback(A, B, output_matrix(), report_poles(self.alpha, pole_imaginary_parts(A)))
            except DesignError as exc:
                raise DesignError(f"gain_scheduled: the design at the pose q = {np.round(p, 4).tolist()} rad "
                                  f"fails: {exc}") from None
            self._nodes[node] = (u0, sf.K, sf.G)
        return self._nodes[node]

    def nodes(self) -> dict:
        """The nodes designed so far, ``{(i, j, k): (u0, K, G)}`` (a copy: another process's
        :meth:`add_nodes` takes it)."""
        return dict(self._nodes)

    def add_nodes(self, nodes: dict) -> None:
        """Take nodes designed by :meth:`node` elsewhere (another worker's :meth:`nodes`). A node's design is a
        function of its pose alone, so a run that reads them computes what it would have designed itself."""
        for key, value in nodes.items():
            self._nodes.setdefault(tuple(int(i) for i in key), value)

    def nodes_between(self, lower, upper) -> list[tuple[int, int, int]]:
        """The corners of every cell a pose in the box ``lower <= q <= upper`` [rad] (per joint, unwrapped, of
        any length) can be in: the nodes a run confined to the box asks :meth:`node` for."""
        axes = []
        for k, (lo, hi) in enumerate(zip(np.asarray(lower, dtype=float), np.asarray(upper, dtype=float))):
            # a sample every half cell along the range finds every cell it crosses
            samples = np.linspace(lo, hi, max(2, int(np.ceil((hi - lo) / (self._spacing[k] / 2))) + 1))
            cells = {_axis_cell(v, self._spacing_list[k], self._top[k])[0] for v in samples.tolist()}
            axes.append(sorted(cells | {c + 1 for c in cells}))
        return [(a, b, c) for a in axes[0] for b in axes[1] for c in axes[2]]

    def at(self, q) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(u0, K, G) interpolated multilinearly at the pose ``q`` [rad] (each angle wrapped into [-pi, pi)).

        Written here rather than with scipy's ``RegularGridInterpolator``, which needs every node's value
        before the first call; this blends the 8 corners of the one cell ``q`` is in.
        """
        weights, (u0s, Ks, Gs, _) = self._cell(q)
        return weights @ u0s, (weights @ Ks.reshape(8, 18)).reshape(3, 6), (weights @ Gs.reshape(8, 9)).reshape(3, 3)

    def torque(self, q, error, qdot) -> np.ndarray:
        """``u0(q) + G(q) error - K(q) [0; qdot]`` [N m]: the law's torque, the corners' torques blended (the same
        value as blending the gains first, in one product per step)."""
        weights, (u0s, _, _, M) = self._cell(q)
        return weights @ (u0s + (M @ np.concatenate((error, qdot))).reshape(8, 3))

    def torques(self, q, error, qdot) -> np.ndarray:
        """:meth:`torque` at many poses at once: ``q``, ``error``, ``qdot`` (T, 3) each -> (T, 3) [N m].

        The same corners and weights as :meth:`torque` sample by sample (the weights are the same doubles); the
        blend is one batched product per cell, so it equals :meth:`torque` to rounding. A run's logged torques
        come from here instead of one evaluation of the diagram per sample.
        """
        q, error, qdot = (np.atleast_2d(np.asarray(v, dtype=float)) for v in (q, error, qdot))
        lower, frac = _axis_cells(q, self._spacing, self.counts - 2)
        a, b, c = ((1.0 - frac[:, k], frac[:, k]) for k in range(3))
        weights = np.stack([a[i] * b[j] * c[k] for i, j, k in _CORNERS], axis=1)  # np.ndindex(2, 2, 2) order
        keys, where = np.unique(np.hstack([lower, weights != 0.0]), axis=0, return_inverse=True)
        z = np.hstack([error, qdot])
        out = np.empty((q.shape[0], 3))
        for g, key in enumerate(keys):
            rows = np.flatnonzero(where.ravel() == g)
            u0s, _, _, M = self._corners(key[:3], key[3:])
            out[rows] = np.einsum("nk,nkj->nj", weights[rows], u0s + (z[rows] @ M.T).reshape(-1, 8, 3))
        return out

    def _cell(self, q):
        """The 8 corner weights at ``q`` and the corners' (u0, K, G) stacked, (8, 3), (8, 3, 6), (8, 3, 3), with
        ``[G, -K[:, 3:]]`` of every corner stacked as a (24, 6) matrix.

        A run stays in one cell for many integrator steps, and the law is evaluated at each of them: the
        stacked corners of the last cell are kept, so a step costs one weighted sum instead of 8 lookups.
        A corner whose weight is 0 is left undesigned (zeros): it does not count.
        """
        # three angles: Python floats cost less per call than numpy's small-array operations
        lower, pairs = [], []
        for qk, spacing, top in zip(np.asarray(q, dtype=float).tolist(), self._spacing_list, self._top):
            lk, frac = _axis_cell(qk, spacing, top)
            lower.append(lk)
            pairs.append((1.0 - frac, frac))
        (a0, a1), (b0, b1), (c0, c1) = pairs  # the corners in np.ndindex(2, 2, 2) order
        weights = np.array([a0 * b0 * c0, a0 * b0 * c1, a0 * b1 * c0, a0 * b1 * c1,
                            a1 * b0 * c0, a1 * b0 * c1, a1 * b1 * c0, a1 * b1 * c1])
        used = weights != 0.0
        key = (tuple(lower), tuple(used.tolist()))
        lower = np.array(lower)
        if self._last is None or self._last[0] != key:
            self._last = (key, self._corners(lower, used))
        return weights, self._last[1]

    def _corners(self, lower, used):
        """(u0s (8, 3), Ks (8, 3, 6), Gs (8, 3, 3), M (24, 6)) of the cell with lower corner ``lower``: the used
        corners' designs stacked (zeros elsewhere), ``M`` their ``[G, -K[:, 3:]]`` one under the other."""
        u0s, Ks, Gs = np.zeros((8, 3)), np.zeros((8, 3, 6)), np.zeros((8, 3, 3))
        for k in np.flatnonzero(used):
            u0s[k], Ks[k], Gs[k] = self.node(lower + _CORNERS[k])
        return u0s, Ks, Gs, np.concatenate((Gs, -Ks[:, :, 3:]), axis=2).reshape(24, 6)


_TABLES: dict = {}


def table_for(arm, spec: GainScheduled) -> SchedulingTable:
    """The :class:`SchedulingTable` of ``arm`` and ``spec``, kept for the process (the experiments build many
    loops of one arm, each visiting part of one grid); the last few tables are kept, keyed by the
    parameters' text."""
    key = (repr(arm), repr(spec))
    if key not in _TABLES:
        while len(_TABLES) >= 4:
            _TABLES.pop(next(iter(_TABLES)))
        _TABLES[key] = SchedulingTable(arm, spec)
    return _TABLES[key]


def clear_tables() -> None:
    """Forget the process's tables (a benchmark that times their design, say)."""
    _TABLES.clear()


@dataclass(frozen=True, kw_only=True)
class GainScheduledDesign(StateFeedbackDesign):
    """The report's pole placement at the operating point (K, G), and the grid its controller schedules on.

    Attributes
    ----------
    poses_per_joint : tuple of 3 int
    """

    poses_per_joint: tuple = (25, 25, 25)

    def spec(self) -> GainScheduled:
        """The configuration this design was made from."""
        return GainScheduled(alpha=list(self.alpha), poses_per_joint=list(self.poses_per_joint))


class GainScheduledLaw(LeafSystem):
    """``u = u0(q) + G(q) (q0 + r - q) - K(q) [0; qdot]``, the table interpolated at the measured pose.

    Ports
    -----
    reference : input, 3 [rad]
        q_ref - q0 (the deviation from the design's operating point, as for every kind).
    state : input, 6 [rad, rad/s]
        [q; qdot], report order.
    u : output, 3 [N m]
        The joint torques.
    """

    def __init__(self, table: SchedulingTable, q0):
        super().__init__()
        self._table = table
        self._q0 = np.asarray(q0, dtype=float).copy()
        self._reference = self.DeclareVectorInputPort("reference", 3)
        self._state = self.DeclareVectorInputPort("estimated_state", 6)
        self._u = self.DeclareVectorOutputPort("actuation", BasicVector(3), self._calc_u)

    def torques_at(self, x, reference) -> np.ndarray:
        """The output ``actuation`` [N m] at many states at once: ``x`` (6, T) [rad, rad/s] on the ``estimated_state`` input,
        ``reference`` (3,) [rad] on the ``reference`` input; (3, T), equal to the port's value at each to
        rounding (:meth:`SchedulingTable.torques`)."""
        x = np.asarray(x, dtype=float)
        q, qdot = x[:3].T, x[3:].T
        return self._table.torques(q, self._q0 + np.asarray(reference, dtype=float) - q, qdot).T

    def _calc_u(self, context, output):
        x = self._state.Eval(context)
        q, qdot = x[:3], x[3:]
        output.SetFromVector(self._table.torque(q, self._q0 + self._reference.Eval(context) - q, qdot))


def design(model, spec: GainScheduled):
    """The report's pole placement at the model's operating point (what the kind is on the linear model)."""
    sf = pole_placement_design(model, PolePlacement(alpha=list(spec.alpha)))
    fields = {f.name: getattr(sf, f.name) for f in dataclasses.fields(sf)}
    fields["placement"] = (f"{sf.placement}, scheduled on a {' x '.join(map(str, spec.poses_per_joint))} "
                           f"grid of poses")
    return GainScheduledDesign(**fields, poses_per_joint=tuple(spec.poses_per_joint))


def MakeGainScheduledController(design, *, x0, arm, spec: GainScheduled, name: str = "gain_scheduled"):
    """The scheduled law (:class:`GainScheduledLaw`) on the table of ``arm`` and ``spec``.

    Ports: inputs ``reference`` (q_ref - q0 [rad]), ``estimated_state`` ([q; qdot] [rad, rad/s]); output ``actuation`` [N m].
    """
    from pydrake.systems.framework import DiagramBuilder

    if arm is None:
        raise ModelError("arm: gain scheduling linearizes the arm at every pose of its grid; expected the arm's "
                         "parameters")
    builder = DiagramBuilder()
    law = builder.AddNamedSystem("scheduled_law", GainScheduledLaw(table_for(arm, spec), np.asarray(x0)[:3]))
    builder.ExportInput(law.GetInputPort("reference"), "reference")
    builder.ExportInput(law.GetInputPort("estimated_state"), "estimated_state")
    builder.ExportOutput(law.GetOutputPort("actuation"), "actuation")
    diagram = builder.Build()
    diagram.set_name(name)
    return diagram


def make_controller(design, *, C, x0, u0, torque_limits=None, arm=None):
    """:func:`MakeGainScheduledController` for the spec the design was made from."""
    return MakeGainScheduledController(design, x0=x0, arm=arm, spec=design.spec())


def entries(model, spec, sf) -> dict:
    """The grid."""
    return {"poses_per_joint": list(spec.poses_per_joint)}


def state_torque(controller):
    """The scheduled law's torque at many states at once (:meth:`GainScheduledLaw.torques_at`)."""
    return controller.GetSubsystemByName("scheduled_law").torques_at


KIND = ControllerKind(name="gain_scheduled", schema=GainScheduled, design=design, make_controller=make_controller,
                      affine=False, entries=entries, needs_arm=True, state_torque=state_torque)
