"""Errata of the report that no other test shows (docs/report-errata.md lists every entry and its test)."""

import numpy as np
import sympy as sp

from arm_drake.experiments.metrics import exact_step_metrics
from arm_drake.model import report_data
from arm_drake.model import symbolic as S

#: The two complete terms of the report's printed "Simplified g:" line (its first component; the print
#: stops after them, in the middle of the ml1 term).
PRINTED_G1_HEAD = ("ml3*((981*a2*cos(theta1 + theta2))/100 + (981*a1*cos(theta1))/100 + "
                   "(981*l3*cos(theta1 + theta2 + theta3))/100) + mm3*((981*a2*cos(theta1 + theta2))/100 + "
                   "(981*a1*cos(theta1))/100 + (981*l3*cos(theta1 + theta2 + theta3))/100)")


def test_printed_gravity_line_does_not_follow_from_the_printed_code():
    # The printed code's J_PM(:,:,3) puts motor 3 at joint 3, so its gravity term in g1 has no l3; the
    # printed output gives motor 3 the lever of link 3's centre of mass (l3 cos theta123).
    names = {"ml3": S.m_l[2], "mm3": S.m_m[2], "a1": S.a[0], "a2": S.a[1], "l3": S.l[2],
             "theta1": S.theta[0], "theta2": S.theta[1], "theta3": S.theta[2]}
    printed = sp.sympify(PRINTED_G1_HEAD, locals=names)
    ours = S.gravity_vector(S.jacobians("as_printed"))[0].subs(S.g_0, sp.Rational(981, 100))
    coeff = lambda e, m: sp.expand(e).coeff(m)  # noqa: E731
    # link 3's term agrees with the code ...
    assert sp.simplify(coeff(printed, S.m_l[2]) - coeff(ours, S.m_l[2])) == 0
    # ... motor 3's does not: the difference is exactly the l3 cos(theta123) lever
    diff = sp.simplify(coeff(printed, S.m_m[2]) - coeff(ours, S.m_m[2]))
    assert sp.simplify(diff - sp.Rational(981, 100) * S.l[2] * sp.cos(sum(S.theta))) == 0


def test_printed_off_diagonal_settling_times_are_not_reproduced_by_our_placement(eq15_design, eq15_model):
    # Diagonal pairs land within 5 % of Fig2 (tests/design/test_placement.py); the off-diagonal ones,
    # with the same poles placed by Tits-Yang, miss the print by more than 10 % on some pair.
    m = exact_step_metrics(*eq15_design.sf.closed_loop(eq15_model.A, eq15_model.B), eq15_model.C, np.eye(3))
    off = [(i, j) for i in (1, 2, 3) for j in (1, 2, 3) if i != j]
    dev = [abs(m[p].settling_time_s - report_data.FIG2[p][1]) / report_data.FIG2[p][1] for p in off]
    assert max(dev) > 0.10
