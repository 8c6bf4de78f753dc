"""Models: ptc.Robot against the stored Pinocchio values, and models from Python functions
simulated by the library's integrators."""

from __future__ import annotations

import json

import numpy as np
import pytest

import ptc
from conftest import REFERENCE


@pytest.mark.parametrize(
    ("urdf", "ref"),
    [("panda.urdf", "panda-pinocchio.json"), ("double_pendulum_simple.urdf", "double-pendulum-pinocchio.json")],
)
def test_robot_against_stored_reference(urdf: str, ref: str) -> None:
    data = json.loads((REFERENCE / ref).read_text())
    r = ptc.Robot.from_urdf(REFERENCE / urdf)
    assert r.joint_names == data["joints"]
    for s in data["samples"]:
        q, v, a = (np.array(s[k]) for k in ("q", "v", "a"))
        M = r.mass_matrix(q)
        np.testing.assert_allclose(M, np.array(s["M"]), atol=1e-9, rtol=0)
        np.testing.assert_allclose(r.gravity(q), np.array(s["g"]), atol=1e-9, rtol=0)
        np.testing.assert_allclose(r.nonlinear_effects(q, v), np.array(s["nle"]), atol=1e-9, rtol=0)
        np.testing.assert_allclose(r.coriolis_matrix(q, v) @ v + r.gravity(q), np.array(s["nle"]), atol=1e-9, rtol=0)
        np.testing.assert_allclose(M @ a + r.nonlinear_effects(q, v), np.array(s["tau"]), atol=1e-9, rtol=0)


def test_robot_lock_and_errors() -> None:
    r = ptc.Robot.from_urdf(REFERENCE / "panda.urdf", lock={"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0})
    assert r.dof == 7
    with pytest.raises(ptc.PtcError, match="q"):
        r.mass_matrix(np.zeros(9))
    with pytest.raises(ptc.PtcError) as e:
        ptc.Robot.from_urdf(REFERENCE / "panda.urdf", lock={"no_joint": 0.0})
    assert "lock" in str(e.value)
    with pytest.raises(ptc.PtcError):
        ptc.Robot.from_urdf("/no/such.urdf")
    with pytest.raises(ptc.PtcError, match="gravity"):
        ptc.Robot.from_urdf(REFERENCE / "panda.urdf", gravity=[0.0, 0.0])


def _python_arm(robot: ptc.Robot) -> ptc.Model:
    return ptc.Model(
        robot.dof,
        robot.mass_matrix,
        robot.coriolis_matrix,
        robot.gravity,
        name="paper arm from Python",
    )


def test_python_model_simulates_like_the_library_model() -> None:
    s = ptc.Scenario.builtin("paper-fig2")
    s.set("simulation.t_end", 22.0)
    model = _python_arm(s.plant())
    assert model.dof == 2
    rust = s.simulate("ptc")
    py = s.simulate("ptc", plant=model)
    assert py.completed
    # the same functions; the library's arm computes C(q, q̇)q̇ in one pass, the callback model
    # as C(q, q̇) times q̇, so the two agree to rounding
    assert py.q.shape == rust.q.shape
    np.testing.assert_allclose(py.q, rust.q, atol=1e-12, rtol=0)
    np.testing.assert_allclose(py.u, rust.u, atol=1e-9, rtol=0)
    assert py.error_at() < 1e-6
    dist = s.simulate("ptc", plant=s.plant(), disturbed=True, seed=5)
    assert np.any(dist.d != 0.0) and dist.seed == 5


def test_python_model_with_numpy_formulas() -> None:
    """A planar arm written out in NumPy against the library's textbook planar arm."""
    l1, lc1, lc2, m1, m2, i1, i2, g0 = 1.0, 0.5, 0.5, 1.0, 1.0, 0.33, 0.33, 9.81

    def M(q):
        c2 = np.cos(q[1])
        a = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2) + i1 + i2
        b = m2 * (lc2**2 + l1 * lc2 * c2) + i2
        return np.array([[a, b], [b, m2 * lc2**2 + i2]])

    def C(q, dq):
        h = -m2 * l1 * lc2 * np.sin(q[1])
        return np.array([[h * dq[1], h * (dq[0] + dq[1])], [-h * dq[0], 0.0]])

    def g(q):
        return np.array([
            (m1 * lc1 + m2 * l1) * g0 * np.cos(q[0]) + m2 * lc2 * g0 * np.cos(q[0] + q[1]),
            m2 * lc2 * g0 * np.cos(q[0] + q[1]),
        ])

    s = ptc.Scenario.builtin("paper-fig2")
    s.update({"plant": {"model": "two-link-planar"}, "simulation": {"t_end": 21.0}})
    s.set("itc.joint_limits", [])
    lib = s.simulate("ptc")
    py = s.simulate("ptc", plant=ptc.Model(2, M, C, g))
    # the same model in another order of floating-point operations: equal to integration accuracy
    np.testing.assert_allclose(py.q[-1], lib.q[-1], atol=1e-6)
    assert py.error_at() < 1e-5


def test_python_model_errors() -> None:
    s = ptc.Scenario.builtin("paper-fig2")
    r = s.plant()

    def boom(q):
        raise RuntimeError("model failed")

    with pytest.raises(RuntimeError, match="model failed"):
        s.simulate(plant=ptc.Model(2, boom, r.coriolis_matrix, r.gravity))
    with pytest.raises(ptc.PtcError, match="mass_matrix"):
        s.simulate(plant=ptc.Model(2, lambda q: np.eye(3), r.coriolis_matrix, r.gravity))
    with pytest.raises(ptc.PtcError, match="gravity"):
        s.simulate(plant=ptc.Model(2, r.mass_matrix, r.coriolis_matrix, lambda q: [1.0]))
    with pytest.raises(ptc.PtcError, match="plant"):
        s.simulate(plant=ptc.Model(3, r.mass_matrix, r.coriolis_matrix, r.gravity))
    with pytest.raises(ptc.PtcError, match="coriolis_matrix"):
        ptc.Model(2, r.mass_matrix, 3.0, r.gravity)
    with pytest.raises(ptc.PtcError, match="plant"):
        s.simulate(plant="arm")
