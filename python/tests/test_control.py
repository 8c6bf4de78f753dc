"""Real-time controllers: from a scenario and from parts, status, bad inputs."""

from __future__ import annotations

import numpy as np
import pytest

import ptc

ITC = {
    "kind": "pd-gravity",
    "p": [-0.1, -0.1],
    "d": [-1.0, -1.0],
    "goal": [1.5707963267948966, 0.0],
    "joint_limits": [
        {"joint": 2, "q_min": -0.05235987755982988, "q_max": 0.05235987755982988,
         "rho": 0.008726646259971648, "eta": 1e-9}
    ],
}
MAPPING = {"kind": "fractional", "terms": [{"a": 20.0, "b": 1.0, "c": 1.0}]}


def test_controller_reproduces_the_simulated_torque() -> None:
    s = ptc.Scenario.builtin("paper-fig2")
    s.update({"cases": {"disturbed": False}})
    case = s.run()["ptc-nominal"]
    k = s.controller("ptc")
    assert k.kind == "ptc" and k.dof == 2
    # along the simulated trajectory (before the switch) the law gives the recorded torque
    for i in range(0, 1800, 97):
        u = k.torque(case.t[i], case.q[i], case.dq[i])
        assert u.shape == (2,)
        np.testing.assert_allclose(u, case.u[i], rtol=1e-12, atol=1e-12)
    st = k.status
    assert st is not None and st.kappa_dot > 1.0 and not st.switched
    k.torque(19.5, case.q[1950], case.dq[1950])
    st = k.status
    assert st is not None and st.switched and st.t_switch == pytest.approx(19.0)
    k.reset()
    k.torque(1.0, case.q[100], case.dq[100])
    assert not k.status.switched


def test_itc_controller() -> None:
    s = ptc.Scenario.builtin("paper-fig2")
    k = s.controller("itc")
    assert k.status is None
    u = k.torque(123.0, [0.0, 0.0], [0.0, 0.0])
    # eq. 36 at q = 0: P (q - q_d) + g(0)
    g = s.plant().gravity([0.0, 0.0])
    np.testing.assert_allclose(u, np.array([0.1 * 1.5707963267948966, 0.0]) + g, rtol=1e-12)
    with pytest.raises(ptc.PtcError, match="controller"):
        s.controller("lqr")


def test_prescribed_time_from_parts_equals_the_scenario_ptc() -> None:
    k1 = ptc.PrescribedTime(ptc.Robot.two_link_paper(), ITC, MAPPING, tau=20.0, epsilon=1.0)
    k2 = ptc.Scenario.builtin("paper-fig2").controller()
    rng = np.random.default_rng(0)
    for t in np.linspace(0.0, 25.0, 40):
        q, dq = rng.uniform(-0.05, 0.05, 2), rng.normal(size=2)
        np.testing.assert_array_equal(k1.torque(t, q, dq), k2.torque(t, q, dq))


def test_torque_into_and_lists() -> None:
    k = ptc.Scenario.builtin("paper-fig2").controller()
    out = np.zeros(2)
    k.torque_into(1.0, [0.1, 0.01], (0.0, 0.0), out)
    np.testing.assert_array_equal(out, k.torque(1.0, np.array([0.1, 0.01]), np.zeros(2)))
    # a strided view works too
    q = np.array([[0.1, 9.0], [0.01, 9.0]])[:, 0]
    np.testing.assert_array_equal(k.torque(1.0, q, np.zeros(2)), out)


@pytest.mark.parametrize(
    ("t", "q", "dq", "field"),
    [
        (0.0, np.zeros(3), np.zeros(2), "q"),
        (0.0, np.zeros(2), np.zeros((2, 2)), "dq"),
        (0.0, [0.0, float("nan")], np.zeros(2), "q"),
        (float("nan"), np.zeros(2), np.zeros(2), "t"),
        (0.0, "ab", np.zeros(2), "q"),
        (0.0, np.zeros(2), [0.0, float("inf")], "dq"),
    ],
)
def test_bad_inputs(t, q, dq, field) -> None:
    k = ptc.Scenario.builtin("paper-fig2").controller()
    with pytest.raises(ptc.PtcError) as e:
        k.torque(t, q, dq)
    assert e.value.field == field
    with pytest.raises(ptc.PtcError, match="out"):
        k.torque_into(0.0, np.zeros(2), np.zeros(2), np.zeros(3))


def test_parts_are_validated() -> None:
    robot = ptc.Robot.two_link_paper()
    with pytest.raises(ptc.PtcError) as e:
        ptc.PrescribedTime(robot, {**ITC, "p": [-0.1, -0.1, -0.1]}, MAPPING, tau=20.0, epsilon=1.0)
    assert e.value.field is not None and e.value.field.startswith("itc.p")
    with pytest.raises(ptc.PtcError) as e:
        ptc.PrescribedTime(
            robot, ITC, {"kind": "fractional", "terms": [{"a": -1.0, "b": 1.0, "c": 1.0}]}, tau=20.0, epsilon=1.0
        )
    assert "ptc.mapping" in str(e.value)
    with pytest.raises(ptc.PtcError, match="epsilon"):
        ptc.PrescribedTime(robot, ITC, MAPPING, tau=20.0, epsilon=30.0)
    with pytest.raises(ptc.PtcError, match="tau"):
        ptc.PrescribedTime(robot, ITC, MAPPING, tau=float("nan"))
    with pytest.raises(ptc.PtcError, match="unknown field"):
        ptc.PrescribedTime(robot, {**ITC, "gain": 1}, MAPPING, tau=20.0)
