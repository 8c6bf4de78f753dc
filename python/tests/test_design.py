"""Design tools: Algorithm 1 and Theorem 3's assessment as structured data."""

from __future__ import annotations

import numpy as np
import pytest

import ptc


def test_design_returns_numbers_and_a_scenario() -> None:
    s = ptc.Scenario.builtin("paper-fig2")
    d = ptc.design(s, tau=10.0, torque_limit=50.0)
    assert d.tau == 10.0
    assert d.branch in ("exponential", "family-search")
    assert d.exponentially_stable
    assert d.x_norm is not None and d.x_norm > 0
    assert 0 < d.epsilon < 10.0
    assert d.assumption["holds"]
    assert d.candidates and "kind" in d.mapping
    assert d.peak_torque["value"] <= 50.0 + 1e-9
    assert len(d.predicted) > 0
    assert "Algorithm 1" in str(d) or "tau" in str(d).lower()
    designed = d.scenario
    assert isinstance(designed, ptc.Scenario)
    assert designed.name == "paper-fig2-designed"
    assert designed.to_dict()["ptc"]["tau"] == 10.0
    designed.update({"cases": {"disturbed": False}})
    case = designed.run()["ptc-nominal"]
    assert case.error_at() < 1e-3


def test_design_bad_inputs() -> None:
    s = ptc.Scenario.builtin("paper-fig2")
    with pytest.raises(ptc.PtcError, match="tau"):
        ptc.design(s, tau=-1.0)
    with pytest.raises(ptc.PtcError, match="torque_limit"):
        ptc.design(s, torque_limit=float("nan"))


def test_assess() -> None:
    a = ptc.assess(ptc.Scenario.builtin("paper-fig2"))
    d = a.to_dict()
    assert d["samples"] > 100
    assert d["max_q_error"] < 1e-4
    assert d["t_switch_predicted"] == pytest.approx(19.0)
    assert d["t_switch_simulated"] == pytest.approx(19.0)
    assert d["torque_bound"] >= d["predicted_peak_torque"]
    n = len(a)
    assert a.q.shape == (n, 2) and a.u.shape == (n, 2) and a.t.shape == (n,)
    assert np.all(np.diff(a.t) >= 0)
    s = ptc.Scenario.builtin("paper-fig2")
    s.set("ptc.t0", 1.0)
    with pytest.raises(ptc.PtcError, match="ptc.t0"):
        ptc.assess(s)
