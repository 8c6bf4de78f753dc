"""A sweep's shards as Ray tasks: :func:`run`.

Each task runs :func:`ptc.run_shard` (the library's deterministic shard, on the task's CPUs with
the GIL released) and returns its table as a ``pyarrow.Table``; the tables are merged by
:func:`ptc.merge_tables`, which refuses missing, duplicated or mismatched shards. The merged table
equals ``ptc.run_shard(scenario, 0, 1)`` exactly.
"""

from __future__ import annotations

import importlib
import os
from typing import Any, Optional

from ._ptc import RunTable, Scenario, merge_tables, run_shard


def _shard(toml: str, base_dir: str, k: int, n: int, threads: Optional[int]) -> Any:
    # imported by name: neither has to be installed to import this module, nor typed
    pa = importlib.import_module("pyarrow")
    scenario = Scenario.from_toml(toml, base_dir)
    return pa.table(run_shard(scenario, k, n, threads))


def run(
    scenario: Scenario,
    address: Optional[str] = None,
    shards: Optional[int] = None,
    threads_per_shard: int = 1,
    **ray_init: Any,
) -> tuple[RunTable, dict[str, Any]]:
    """Runs the scenario's sweep as ``shards`` Ray tasks and returns the merged table and its
    summary per point (``points.json``).

    ``address``: the Ray cluster to join (``"auto"``, ``"ray://host:10001"``, ...); ``None``
    joins the cluster Ray is already connected to, or starts a local Ray instance (then shut
    down again). ``shards``: how many tasks (default: four per CPU of the cluster).
    ``threads_per_shard``: CPUs each task asks for and uses. ``ray_init``: further arguments of
    ``ray.init`` when it is called here.
    """
    ray = importlib.import_module("ray")
    if shards is not None and shards < 1:
        raise ValueError(f"shards: invalid value {shards}, expected at least 1")
    if threads_per_shard < 1:
        raise ValueError(f"threads_per_shard: invalid value {threads_per_shard}, expected at least 1")
    started = False
    if not ray.is_initialized():
        ray.init(address=address, **ray_init)
        started = address is None
    try:
        n = shards or max(1, 4 * int(ray.cluster_resources().get("CPU", 1)))
        task = ray.remote(num_cpus=threads_per_shard)(_shard)
        toml = scenario.to_toml()
        base = os.fspath(scenario.base_dir)
        refs = [task.remote(toml, base, k, n, threads_per_shard) for k in range(n)]
        tables = ray.get(refs)
    finally:
        if started:
            ray.shutdown()
    merged = merge_tables(tables)
    return merged, merged.summary()
