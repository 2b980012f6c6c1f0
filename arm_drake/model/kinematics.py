"""Planar kinematics of the 3-link arm in the report's base frame, and joint-space trajectories.

The report's base frame: x along link 1 at q1 = 0, y up (Drake's world x and z;
the arm moves in that plane). Joint angles are relative (q2 from link 1, q3 from
link 2); the tool angle is phi = q1 + q2 + q3.

* :func:`forward_kinematics`: (x, y, phi) of the tip (the end of link 3).
* :func:`inverse_kinematics`: the closed form, both elbow branches (``down``:
  q2 >= 0, the elbow bends counter-clockwise; ``up``: q2 <= 0).
* :func:`quintic_trajectory`: waypoints joined by minimum-jerk quintics (rest
  to rest: zero velocity and acceleration at every waypoint) as a Drake
  ``PiecewisePolynomial`` whose derivatives give qdot_d and qddot_d.
"""

from __future__ import annotations

import math

import numpy as np

from ..boundary import array
from ..config.trajectory import MAX_TOTAL_S, MIN_SEGMENT_S
from ..errors import ConfigError

#: Reach tolerance of the inverse kinematics [-]: |cos q2| may exceed 1 by this much (rounding at full reach).
REACH_TOL = 1e-12


def forward_kinematics(q, lengths) -> np.ndarray:
    """(x, y, phi) of the tip [m, m, rad] at joint angles ``q`` [rad] for link lengths ``lengths`` [m]."""
    q = array(q, (3,), "forward_kinematics(q)", "3 finite joint angles [rad]")
    a = _lengths(lengths, "forward_kinematics")
    cum = np.cumsum(q)
    return np.array([np.sum(a * np.cos(cum)), np.sum(a * np.sin(cum)), cum[-1]])


def _lengths(lengths, where: str) -> np.ndarray:
    a = array(lengths, (3,), f"{where}(lengths)", "3 link lengths [m] > 0")
    if np.any(a <= 0):
        raise ConfigError(f"{where}(lengths): expected 3 link lengths [m] > 0, got {a.tolist()}")
    return a


def inverse_kinematics(target, lengths, elbow: str = "down", name: str = "trajectory.end_effector_targets_m"
                       ) -> np.ndarray:
    """Joint angles [rad] putting the tip at ``target`` = (x, y, phi) [m, m, rad].

    Raises
    ------
    ConfigError
        Naming ``name`` when the wrist point is out of reach of links 1 and 2.
    """
    if elbow not in ("up", "down"):
        raise ConfigError(f"trajectory.elbow: expected up or down, got {elbow!r}")
    # a NaN target would give NaN angles that look like a pose
    x, y, phi = (float(v) for v in array(target, (3,), name, "a target (x [m], y [m], phi [rad]), finite"))
    a1, a2, a3 = (float(v) for v in _lengths(lengths, "inverse_kinematics"))
    xw, yw = x - a3 * math.cos(phi), y - a3 * math.sin(phi)
    r2 = xw * xw + yw * yw
    c2 = (r2 - a1 * a1 - a2 * a2) / (2.0 * a1 * a2)
    if abs(c2) > 1.0 + REACH_TOL:
        reach = (abs(a1 - a2), a1 + a2)
        raise ConfigError(f"{name}: ({x:g}, {y:g}, {phi:g}) puts the wrist {math.sqrt(r2):.4g} m from the base; "
                          f"expected a target whose wrist lies {reach[0]:.4g} to {reach[1]:.4g} m from it "
                          "(links 1 and 2 reach no further)")
    c2 = max(-1.0, min(1.0, c2))
    s2 = math.sqrt(1.0 - c2 * c2) * (1.0 if elbow == "down" else -1.0)
    q2 = math.atan2(s2, c2)
    q1 = math.atan2(yw, xw) - math.atan2(a2 * s2, a1 + a2 * c2)
    return np.array([q1, q2, phi - q1 - q2])


def quintic_trajectory(waypoints, duration_s: float):
    """A Drake ``PiecewisePolynomial`` through ``waypoints`` (k x 3) [rad], ``duration_s`` per segment,
    each segment the minimum-jerk quintic q_a + (q_b - q_a) (10 s^3 - 15 s^4 + 6 s^5), s = t / duration."""
    from pydrake.polynomial import Polynomial
    from pydrake.trajectories import PiecewisePolynomial

    W = array(waypoints, (None, 3), "trajectory.waypoints_rad", "waypoints of 3 finite angles [rad]")
    if W.shape[0] < 2:
        raise ConfigError(f"trajectory.waypoints_rad: expected at least two waypoints of 3 angles, got {W.tolist()}")
    T = float(duration_s)
    # Drake's PiecewisePolynomial aborts on segments shorter than its epsilon; 1 / T**5 overflows before
    if not MIN_SEGMENT_S <= T <= MAX_TOTAL_S / (W.shape[0] - 1):
        raise ConfigError(f"quintic_trajectory(duration_s): expected a segment of {MIN_SEGMENT_S:g} to "
                          f"{MAX_TOTAL_S / (W.shape[0] - 1):g} s, got {duration_s!r}")
    shape = np.array([0.0, 0.0, 0.0, 10.0 / T**3, -15.0 / T**4, 6.0 / T**5])  # in local time t
    segments = []
    for qa, qb in zip(W[:-1], W[1:]):
        segments.append(np.array([[Polynomial((qb[j] - qa[j]) * shape + np.r_[qa[j], np.zeros(5)])]
                                  for j in range(3)]))
    return PiecewisePolynomial(segments, [T * k for k in range(W.shape[0])])


__all__ = ["forward_kinematics", "inverse_kinematics", "quintic_trajectory"]
