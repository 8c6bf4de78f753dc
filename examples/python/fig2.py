"""Fig. 2 of the paper from Python: a notebook-style script (cells marked ``# %%``).

Run it as a script (``python examples/python/fig2.py [OUT_DIR]``) or cell by cell in Jupyter /
VS Code, where ``result.figure()`` is shown inline.
"""

# %% The paper's Section IV-B example: the two-link arm, the eq. 36 ITC, τ = 20 s.
from __future__ import annotations

import pathlib
import sys

import numpy as np

import ptc

scenario = ptc.Scenario.builtin("paper-fig2")
print(scenario)

# %% ITC and PTC, nominal and disturbed, and 20 disturbed Monte Carlo runs per controller.
result = scenario.run(runs=20, seed=1)
for case in result.cases:
    print(f"{case.name:14s}  ‖q − q_d‖ at τ = {case.error_at():.3e} rad   status {case.status}")

# %% Monte Carlo percentiles of ‖q − q_d‖ at τ.
mc = result.summary["monte_carlo"]
for k in ("itc", "ptc"):
    print(f"{k}: p50 {mc[k]['p50']:.3e}  p95 {mc[k]['p95']:.3e}  max {mc[k]['max']:.3e}")

# %% The trajectories as arrays: the PTC reaches q_d = [90°, 0] at τ.
ptc_case = result["ptc-nominal"]
k = int(np.argmin(np.abs(ptc_case.t - scenario.t_tau)))
print("q at τ (deg):", np.degrees(ptc_case.q[k]))

# %% Fig. 2: q, q̇, u of both joints (shown inline in a notebook).
figure = result.figure()
out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "ptc-out/python-fig2")
out.mkdir(parents=True, exist_ok=True)
figure.save(out / "figure.png")
figure.save(out / "figure.svg")
print(f"written {out / 'figure.png'} and {out / 'figure.svg'}")
figure
