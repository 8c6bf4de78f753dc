"""MuJoCo as the true plant of ptc's PTC (examples/python/mujoco_panda.py)."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from conftest import ROOT

pytest.importorskip("mujoco", reason="MuJoCo is not installed (scripts/test installs it where PyPI has a wheel for this platform)")
sys.path.insert(0, str(ROOT / "examples" / "python"))
import mujoco_panda as ex  # noqa: E402


@pytest.fixture(scope="module")
def models():
    return ex.load()


def test_mujoco_and_ptc_agree_on_the_dynamics(models) -> None:
    model, robot = models
    dm, db = ex.compare_dynamics(model, robot, samples=30, seed=3)
    assert dm < 1e-9
    assert db < 1e-9


def test_ptc_reaches_the_goal_at_tau_in_mujoco(models) -> None:
    model, robot = models
    ptc_run = ex.close_loop(model, robot, 0.001, "ptc")
    itc_run = ex.close_loop(model, robot, 0.001, "itc")
    assert not ptc_run.diverged and not itc_run.diverged
    assert ptc_run.t_switch == pytest.approx(ex.TAU - ex.EPSILON, abs=1e-3)
    assert ptc_run.error_at_tau < 1e-6
    assert itc_run.error_at_tau > 1e-2
    assert np.isfinite(ptc_run.error_at_end) and ptc_run.error_at_end < 1e-6


def test_a_too_long_control_period_diverges(models) -> None:
    model, robot = models
    r = ex.close_loop(model, robot, 0.04, "ptc")
    assert r.diverged or r.error_at_tau > 0.1
