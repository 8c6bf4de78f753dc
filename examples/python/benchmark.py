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


def best_of(f, times: int = 5):
    """The fastest of `times` calls of `f` (s) and its result."""
    best, out = float("inf"), None
    for _ in range(times):
        t = time.perf_counter()
        out = f()
        best = min(best, time.perf_counter() - t)
    return best, out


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
    t_lib, lib = best_of(lambda: s.simulate("ptc"))
    t_py, py = best_of(lambda: s.simulate("ptc", plant=model))
    print(
        f"PTC on the paper's arm to {25.0} s: library model {t_lib * 1e3:.1f} ms, "
        f"model from Python functions {t_py * 1e3:.1f} ms ({t_py / t_lib:.0f}× slower; "
        f"{lib.stats['rhs_evaluations']} right-hand sides); same result to "
        f"{np.max(np.abs(py.q - lib.q)):.1e} rad"
    )


def planar_arm_in_numpy() -> ptc.Model:
    """The textbook planar two-link arm (the library's `two-link-planar` defaults) in NumPy."""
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
        c1, c12 = np.cos(q[0]), np.cos(q[0] + q[1])
        return np.array([(m1 * lc1 + m2 * l1) * g0 * c1 + m2 * lc2 * g0 * c12, m2 * lc2 * g0 * c12])

    return ptc.Model(2, M, C, g, name="planar arm in NumPy")


def numpy_model_slowdown() -> None:
    s = ptc.Scenario.builtin("paper-fig2")
    s.update({"plant": {"model": "two-link-planar"}, "simulation": {"t_end": 25.0}})
    s.set("itc.joint_limits", [])
    model = planar_arm_in_numpy()
    t_lib, lib = best_of(lambda: s.simulate("ptc"))
    t_py, py = best_of(lambda: s.simulate("ptc", plant=model))
    print(
        f"PTC on the planar arm to 25 s: library model {t_lib * 1e3:.1f} ms, the model written in "
        f"NumPy {t_py * 1e3:.1f} ms ({t_py / t_lib:.0f}× slower); same result to "
        f"{np.max(np.abs(py.q - lib.q)):.1e} rad"
    )


if __name__ == "__main__":
    main()
    numpy_model_slowdown()
