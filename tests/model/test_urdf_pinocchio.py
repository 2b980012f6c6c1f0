"""The URDF read by an independent parser (Pinocchio, urdfdom-based) against the symbolic model.

Pinocchio ignores ``<transmission>``: the reflected rotor terms are added here
from the transmissions' own ``drake:rotor_inertia`` and ``drake:gear_ratio``
(reflected inertia = k^2 * rotor_inertia on the joint's diagonal), read from
the XML with the standard library, so nothing of arm_drake's URDF writer is
trusted beyond the file it wrote.
"""

import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin  # a test dependency (pip install -e '.[test]'): no skip
import pytest
from conftest import rel_err

from arm_drake.model import symbolic as S
from arm_drake.model.urdf import make_urdf, packaged_urdf_text

NS = "{http://drake.mit.edu}"


def _reflected(urdf: str) -> dict:
    out = {}
    for tr in ET.fromstring(urdf).iter("transmission"):
        act = tr.find("actuator")
        rotor = float(act.find(f"{NS}rotor_inertia").get("value"))
        k = float(act.find(f"{NS}gear_ratio").get("value"))
        out[tr.find("joint").get("name")] = k * k * rotor
    return out


def test_packaged_urdf_is_valid_urdf():
    model = pin.buildModelFromXML(packaged_urdf_text())
    assert model.nv == 3 and [model.names[i] for i in range(1, 4)] == ["joint1", "joint2", "joint3"]


@pytest.mark.parametrize("rotor_model", ["full", "reflected"])
def test_pinocchio_mass_matrix_and_gravity_equal_symbolic(cfg, rotor_model):
    arm = cfg.arm.with_rotor_model(rotor_model)
    urdf = make_urdf(arm)
    model = pin.buildModelFromXML(urdf)
    data = model.createData()
    model.gravity.linear = np.array([0.0, 0.0, -arm.gravity])
    refl = _reflected(urdf)
    sym = S.derive("corrected", rotor_model)
    p = S.param_vector(arm)
    rng = np.random.default_rng(7)
    for _ in range(12):
        # continuous joints: Pinocchio's configuration is (cos q, sin q) per joint
        q = rng.uniform(-np.pi, np.pi, 3)
        qp = np.concatenate([[np.cos(a), np.sin(a)] for a in q])
        M = pin.crba(model, data, qp)
        M = np.triu(M) + np.triu(M, 1).T
        M = M + np.diag([refl[f"joint{i}"] for i in (1, 2, 3)])
        g = pin.computeGeneralizedGravity(model, data, qp)
        assert rel_err(M, sym.B(q, p)) < 1e-12
        # the report's g is the torque that holds the arm: B qdd + C qd + g = tau, as Pinocchio's rnea(q, 0, 0)
        assert rel_err(g, sym.g(q, p)) < 1e-12
