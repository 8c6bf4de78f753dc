"""Sweeps and shards from Python: ``run_shard`` (an Arrow table), ``merge_tables``, and
``ptc.distributed.run`` on a local Ray cluster, against the single-process table."""

from __future__ import annotations

import pytest

import ptc

SWEEP = """
[sweep]
[[sweep.parameter]]
path = "ptc.tau"
values = [15.0, 20.0]
[[sweep.parameter]]
path = "disturbance.sigma"
values = [0.05, 0.2]
"""


def scenario() -> ptc.Scenario:
    text = ptc.Scenario.builtin("paper-fig2").to_toml()
    sc = ptc.Scenario.from_toml(text + SWEEP)
    sc.set("simulation.t_end", 25.0)
    sc.set("monte_carlo.runs", 3)
    # kappa of class K1 at every tau (eq. 29's a = 20 is K1 at tau = 20 s only)
    sc.set("ptc.scale_to_k1", True)
    return sc


def test_run_shard_is_an_arrow_table_and_shards_merge_to_the_whole() -> None:
    pa = pytest.importorskip("pyarrow")
    sc = scenario()
    whole = ptc.run_shard(sc, 0, 1)
    assert len(whole) == 4 * (2 + 2 * 3)
    assert whole.shard == (0, 1)
    assert whole.parameters == ["ptc.tau", "disturbance.sigma"]
    t = pa.table(whole)
    assert t.num_rows == len(whole)
    assert t.column("ptc.tau").to_pylist()[0] == 15.0
    assert set(t.column("status").to_pylist()) == {"completed"}
    assert t.schema.metadata[b"ptc.shard"] == b"0/1"
    # the PTC reaches the goal by tau at every point
    ptc_nominal = [
        e for c, e in zip(t.column("case").to_pylist(), t.column("error_at_tau").to_pylist())
        if c == "ptc-nominal"
    ]
    assert len(ptc_nominal) == 4 and max(ptc_nominal) < 1e-6
    parts = [ptc.run_shard(sc, k, 3) for k in range(3)]
    assert sum(len(p) for p in parts) == len(whole)
    # merged from RunTables and from pyarrow tables alike
    assert ptc.merge_tables(parts) == whole
    merged = ptc.merge_tables([pa.table(p) for p in reversed(parts)])
    assert merged == whole
    assert merged.to_csv() == whole.to_csv()
    assert merged.summary() == whole.summary()
    with pytest.raises(ptc.PtcError, match="missing"):
        ptc.merge_tables(parts[:2])
    with pytest.raises(ptc.PtcError, match="twice"):
        ptc.merge_tables([parts[0], parts[0], parts[1]])
    with pytest.raises(ptc.PtcError, match="shard"):
        ptc.run_shard(sc, 3, 3)
    with pytest.raises(ptc.PtcError):
        ptc.merge_tables([object()])


def test_pandas_and_summary() -> None:
    pytest.importorskip("pyarrow")
    pd = pytest.importorskip("pandas")
    sc = scenario()
    table = ptc.run_shard(sc, 0, 1)
    import pyarrow as pa

    df = pa.table(table).to_pandas()
    assert isinstance(df, pd.DataFrame) and len(df) == len(table)
    s = table.summary()
    assert len(s["points"]) == 4
    d = s["points"][0]["disturbed"]
    assert [x["controller"] for x in d] == ["itc", "ptc"]
    assert d[1]["error_at_tau"]["p50"] < d[0]["error_at_tau"]["p50"]


def test_ray_result_equals_the_single_process_result() -> None:
    pytest.importorskip("pyarrow")
    ray = pytest.importorskip("ray")
    import ptc.distributed

    sc = scenario()
    single = ptc.run_shard(sc, 0, 1)
    ray.init(num_cpus=2, include_dashboard=False)
    try:
        table, summary = ptc.distributed.run(sc, shards=4)
    finally:
        ray.shutdown()
    assert table == single
    assert summary == single.summary()


def test_a_plain_study_s_table_and_the_study_from_its_merged_shards() -> None:
    sc = ptc.Scenario.builtin("paper-fig2")
    sc.set("simulation.t_end", 25.0)
    sc.set("monte_carlo.runs", 3)
    study = sc.run()
    table = study.table()
    # the study's own table is the whole-study shard's, and the merge of two shards
    assert table == ptc.run_shard(sc, 0, 1)
    merged = ptc.merge_tables([ptc.run_shard(sc, k, 2) for k in range(2)])
    assert merged == table
    again = ptc.study_from_table(sc, merged)

    def strip(v: object) -> object:
        if isinstance(v, dict):
            return {k: strip(x) for k, x in v.items() if k != "wall_seconds"}
        if isinstance(v, list):
            return [strip(x) for x in v]
        return v

    assert strip(again.summary) == strip(study.summary)
    assert again.summary["monte_carlo"]["runs"] == 3
    for name in study.names():
        a, b = again[name], study[name]
        assert (a.t == b.t).all() and (a.q == b.q).all() and (a.u == b.u).all()
    # a shard's table is refused with the library's message
    with pytest.raises(ptc.PtcError, match="shard"):
        ptc.study_from_table(sc, ptc.run_shard(sc, 0, 2))
