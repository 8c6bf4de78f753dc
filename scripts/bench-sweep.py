#!/usr/bin/env python3
"""Runs per second of the paper-fig2 disturbed sweep: single process (``ptc.run_shard``) against
the same sweep through Ray on this machine (``ptc.distributed.run``), the Ray overhead, and the
size of the run table per million runs.

The sweep: ``disturbance.sigma`` at 10 values, 100 disturbed runs per controller at each, no
nominal cases: 2 000 runs. Both use every core (``--cpus``, default all): the single process on
a rayon pool of that many threads, Ray as that many one-CPU tasks at a time over ``--shards``
shards. Each is timed ``--repeat`` times; the best time is reported (the machine may be shared).
"""

from __future__ import annotations

import argparse
import os
import time

import ptc
import ptc.distributed

SWEEP = """
[sweep]
[[sweep.parameter]]
path = "disturbance.sigma"
range = { start = 0.01, stop = 1.0, num = 10, scale = "log" }
"""


def scenario(runs: int) -> ptc.Scenario:
    sc = ptc.Scenario.from_toml(ptc.Scenario.builtin("paper-fig2").to_toml() + SWEEP)
    sc.set("monte_carlo.runs", runs)
    sc.set("cases.nominal", False)
    return sc


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--runs", type=int, default=100, help="disturbed runs per controller per point")
    ap.add_argument("--cpus", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--shards", type=int, default=16)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    import ray

    sc = scenario(a.runs)
    best = lambda f: min(f() for _ in range(a.repeat))  # noqa: E731

    def single() -> float:
        t = time.perf_counter()
        table = ptc.run_shard(sc, 0, 1, threads=a.cpus)
        dt = time.perf_counter() - t
        single.table = table  # type: ignore[attr-defined]
        return dt

    t_single = best(single)
    table = single.table  # type: ignore[attr-defined]
    n = len(table)
    t0 = time.perf_counter()
    ray.init(num_cpus=a.cpus, include_dashboard=False, log_to_driver=False)
    t_start = time.perf_counter() - t0

    def through_ray() -> float:
        t = time.perf_counter()
        merged, _ = ptc.distributed.run(sc, shards=a.shards)
        dt = time.perf_counter() - t
        assert merged == table, "the Ray table differs from the single-process one"
        return dt

    through_ray()  # warm the workers (import ptc in each)
    t_ray = best(through_ray)
    ray.shutdown()
    parquet = len(table.to_parquet())
    csv = len(table.to_csv().encode())
    print(f"{n} runs ({len(table.summary()['points'])} points), {a.cpus} CPUs, {a.shards} Ray shards")
    print(f"single process : {t_single:7.3f} s  {n / t_single:8.1f} runs/s")
    print(f"Ray (local)    : {t_ray:7.3f} s  {n / t_ray:8.1f} runs/s  "
          f"overhead {100 * (t_ray / t_single - 1):+.1f} %  (ray.init: {t_start:.1f} s, not counted)")
    print(f"table          : Parquet {parquet / n * 1e6 / 2**20:.1f} MiB and CSV "
          f"{csv / n * 1e6 / 2**20:.1f} MiB per million runs")


if __name__ == "__main__":
    main()
