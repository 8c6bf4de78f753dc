"""Benchmarks from Python (numbers, no assertions):

- the per-call overhead of ``Controller.torque`` / ``torque_into`` for the paper's arm;
- the slowdown of a model written as Python functions against the library's own model, for the
  same scenario, controller and integrators.

Run: ``python examples/python/benchmark.py``.
"""

from __future__ import annotations

import time

import numpy as np

import ptc


def per_call(f, calls: int) -> float:
    best = float("inf")
    for _ in range(5):
        t = time.perf_counter()
        f(calls)
        best = min(best, (time.perf_counter() - t) / calls)
    return best


def main() -> None:
    s = ptc.Scenario.builtin("paper-fig2")
    k = s.controller("ptc")
    q, dq, out = np.array([0.3, 0.01]), np.array([0.1, 0.0]), np.zeros(2)

    def alloc(n: int) -> None:
        for i in range(n):
            k.torque(1.0, q, dq)

    def into(n: int) -> None:
        for i in range(n):
            k.torque_into(1.0, q, dq, out)

    def empty(n: int) -> None:
        for i in range(n):
            pass

    n = 200_000
    loop = per_call(empty, n)
    a = per_call(alloc, n) - loop
    b = per_call(into, n) - loop
    print(f"Controller.torque(t, q, dq) on the paper's arm: {a * 1e6:.2f} µs per call (new array)")
    print(f"Controller.torque_into(t, q, dq, out):           {b * 1e6:.2f} µs per call (no allocation)")

    s.set("simulation.t_end", 25.0)
    r = s.plant()
    model = ptc.Model(2, r.mass_matrix, r.coriolis_matrix, r.gravity)
    t = time.perf_counter()
    lib = s.simulate("ptc")
    t_lib = time.perf_counter() - t
    t = time.perf_counter()
    py = s.simulate("ptc", plant=model)
    t_py = time.perf_counter() - t
    print(
        f"PTC on the paper's arm to {25.0} s: library model {t_lib * 1e3:.1f} ms, "
        f"model from Python functions {t_py * 1e3:.1f} ms ({t_py / t_lib:.0f}× slower; "
        f"{lib.stats['rhs_evaluations']} right-hand sides); same result to "
        f"{np.max(np.abs(py.q - lib.q)):.1e} rad"
    )


if __name__ == "__main__":
    main()
