"""Typed use of the package, checked by mypy --strict in test_stubs.py (not collected by pytest)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

import ptc


def error_at_tau(tau: float) -> float:
    s = ptc.Scenario.builtin("paper-fig2")
    s.set("ptc.tau", tau)
    r: ptc.StudyResult = s.run(runs=1, seed=1, threads=1)
    e = r["ptc-nominal"].error_at()
    return float("nan") if e is None else e


def torque(k: ptc.Controller) -> npt.NDArray[np.float64]:
    st = k.status
    if st is not None and st.switched:
        return np.zeros(k.dof)
    return k.torque(0.0, np.zeros(k.dof), [0.0] * k.dof)
