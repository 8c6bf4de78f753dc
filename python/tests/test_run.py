"""Running studies: arrays, summary (against the command line's summary.json), Monte Carlo,
pandas, figures, threads and Ctrl-C."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import threading

import numpy as np
import pytest

import ptc


@pytest.fixture(scope="module")
def fig2() -> ptc.StudyResult:
    return ptc.Scenario.builtin("paper-fig2").run(runs=6, seed=7)


def test_cases_are_arrays(fig2: ptc.StudyResult) -> None:
    assert fig2.names() == ["itc-nominal", "ptc-nominal", "itc-disturbed", "ptc-disturbed"]
    assert len(fig2.runs) == 2 + 2 * 6
    for c in fig2.cases:
        n = len(c)
        assert c.t.shape == (n,)
        for a in (c.q, c.dq, c.u, c.d):
            assert a.shape == (n, 2) and a.dtype == np.float64
        assert c.completed and c.status == "completed"
        assert c.stats["steps"] > 0 and c.stats["rhs_evaluations"] >= c.stats["steps"]
        assert c.stats["integrators"][0]["from"] == 0.0
    nominal = fig2["ptc-nominal"]
    assert np.all(nominal.d == 0.0)
    assert np.any(fig2["ptc-disturbed"].d != 0.0)
    # the paper's claim: the PTC is at the goal at τ, the ITC is not
    assert nominal.error_at() < 1e-6
    assert fig2["itc-nominal"].error_at() > 0.1
    assert nominal.t_switch == pytest.approx(19.0)
    with pytest.raises(KeyError):
        fig2["nope"]


def test_summary_matches_cases(fig2: ptc.StudyResult) -> None:
    s = fig2.summary
    assert s["scenario"] == "paper-fig2"
    by_name = {c["name"]: c for c in s["cases"]}
    for c in fig2.cases:
        assert by_name[c.name]["error_at_tau"] == c.error_at()
        assert by_name[c.name]["steps"] == c.stats["steps"]


def test_monte_carlo_percentiles(fig2: ptc.StudyResult) -> None:
    errs = fig2.monte_carlo_errors()
    mc = fig2.summary["monte_carlo"]
    assert mc["runs"] == 6
    for k in ("itc", "ptc"):
        v = np.sort(errs[k])
        assert v.shape == (6,)
        assert mc[k]["max"] == v[-1]
        # nearest rank, halves rounded up
        assert mc[k]["p50"] == v[int(np.floor(0.5 * 5 + 0.5))]
        assert mc[k]["p95"] == v[int(np.floor(0.95 * 5 + 0.5))]
    assert mc["ptc"]["max"] < mc["itc"]["p50"]
    pct = fig2.percentiles
    for k in ("itc", "ptc"):
        assert pct[k] == {key: mc[k][key] for key in ("p50", "p95", "max", "failed_runs")}
    nominal_only = ptc.Scenario.builtin("paper-fig2")
    nominal_only.set("cases.disturbed", False)
    assert nominal_only.run().percentiles == {}


def _numbers(x, path=""):
    """Every leaf of a summary except wall times and file names."""
    if isinstance(x, dict):
        out = {}
        for k, v in x.items():
            if k in ("wall_seconds", "csv"):
                continue
            out.update(_numbers(v, f"{path}.{k}"))
        return out
    if isinstance(x, list):
        out = {}
        for i, v in enumerate(x):
            out.update(_numbers(v, f"{path}[{i}]"))
        return out
    return {path: x}


@pytest.mark.parametrize("name", ["paper-fig2", "planar-obstacle"])
def test_summary_equals_command_line(name: str, ptc_bin, tmp_path) -> None:
    out = tmp_path / "out"
    subprocess.run(
        [str(ptc_bin), "run", name, "--out", str(out), "--runs", "3", "--seed", "11", "--quiet"],
        check=True,
    )
    cli = json.loads((out / "summary.json").read_text())
    py = ptc.Scenario.builtin(name).run(runs=3, seed=11).summary
    a, b = _numbers(cli), _numbers(py)
    assert a.keys() == b.keys()
    diff = {k: (a[k], b[k]) for k in a if a[k] != b[k]}
    assert not diff, diff


def test_threads_do_not_change_results() -> None:
    s = ptc.Scenario.builtin("paper-fig2")
    s.set("simulation.t_end", 25.0)
    a = s.run(runs=4, seed=2, threads=1)
    b = s.run(runs=4, seed=2, threads=2)
    for x, y in zip(a.runs, b.runs):
        assert np.array_equal(x.q, y.q) and np.array_equal(x.u, y.u)
    with pytest.raises(ptc.PtcError, match="threads"):
        s.run(threads=0)
    with pytest.raises(ptc.PtcError, match="monte_carlo.runs"):
        s.run(runs=0)


def test_to_pandas(fig2: ptc.StudyResult) -> None:
    pd = pytest.importorskip("pandas", reason="pandas is not installed")
    df = fig2.to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert list(df.columns) == ["case", "t", "q1", "q2", "dq1", "dq2", "u1", "u2", "d1", "d2"]
    c = fig2["ptc-nominal"]
    sub = df[df["case"] == "ptc-nominal"]
    assert np.array_equal(sub["q2"].to_numpy(), c.q[:, 1])
    assert np.array_equal(c.to_pandas()["u1"].to_numpy(), c.u[:, 0])


def test_figure(fig2: ptc.StudyResult, tmp_path) -> None:
    f = fig2.figure()
    svg = f._repr_svg_()
    assert svg.lstrip().startswith("<svg") or "<svg" in svg[:200]
    png = f._repr_png_()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    f.save(tmp_path / "fig.png")
    f.save(tmp_path / "fig.svg")
    assert (tmp_path / "fig.png").read_bytes()[:4] == b"\x89PNG"
    assert "<svg" in (tmp_path / "fig.svg").read_text()[:200]
    with pytest.raises(ptc.PtcError, match="path"):
        f.save(tmp_path / "fig.jpg")


def test_ctrl_c_interrupts_a_long_study() -> None:
    s = ptc.Scenario.builtin("paper-fig2")
    # long enough to be running when the signal comes: 2 × 1000 disturbed runs
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            s.run(runs=1000, threads=2)
    finally:
        timer.cancel()
    # the binding is usable afterwards
    assert s.run(runs=1).summary["monte_carlo"]["runs"] == 1
