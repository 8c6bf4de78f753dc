"""ptc.Robot against Pinocchio (pip install pin) on the reference URDFs at random states."""

from __future__ import annotations

import numpy as np
import pytest

import ptc
from conftest import REFERENCE

pin = pytest.importorskip("pinocchio", reason="Pinocchio is not installed (scripts/test installs pin where PyPI has a wheel for this platform)")


@pytest.mark.parametrize("urdf", ["panda.urdf", "double_pendulum_simple.urdf"])
def test_robot_against_pinocchio(urdf: str) -> None:
    path = str(REFERENCE / urdf)
    model = pin.buildModelFromUrdf(path)
    data = model.createData()
    r = ptc.Robot.from_urdf(path)
    names = [model.names[i] for i in range(1, model.njoints)]
    assert r.joint_names == names
    assert r.dof == model.nv
    lo = np.where(np.isfinite(model.lowerPositionLimit), model.lowerPositionLimit, -np.pi)
    hi = np.where(np.isfinite(model.upperPositionLimit), model.upperPositionLimit, np.pi)
    rng = np.random.default_rng(42)
    for _ in range(50):
        q = rng.uniform(lo, hi)
        v = rng.normal(scale=2.0, size=model.nv)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        np.testing.assert_allclose(r.mass_matrix(q), M, atol=1e-9, rtol=0)
        np.testing.assert_allclose(r.gravity(q), pin.computeGeneralizedGravity(model, data, q), atol=1e-9, rtol=0)
        np.testing.assert_allclose(r.nonlinear_effects(q, v), pin.nonLinearEffects(model, data, q, v), atol=1e-9, rtol=0)
        C = pin.computeCoriolisMatrix(model, data, q, v)
        np.testing.assert_allclose(r.coriolis_matrix(q, v), C, atol=1e-9, rtol=0)
