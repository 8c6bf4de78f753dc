"""Prescribed-time control of Euler–Lagrange systems (Shakouri & Assadian).

A thin typed facade over the Rust library ``ptc`` (the extension module ``ptc._ptc``):

- :class:`Scenario`: every parameter of a run (the TOML schema of ``ptc run``), changed from Python
  with :meth:`Scenario.set` / :meth:`Scenario.update` and validated like the command line.
- :meth:`Scenario.run` → :class:`StudyResult`: the cases as NumPy arrays, the summary
  (``summary.json``), Monte Carlo percentiles, :meth:`StudyResult.figure` (Fig. 2).
- :class:`Controller`: real-time controllers (:meth:`Scenario.controller`, :func:`PrescribedTime`).
- :class:`Robot` (URDF or built-in models) and :class:`Model` (a model from Python functions).
- :func:`design` (Algorithm 1) and :func:`assess` (Theorem 3).
- :func:`run_shard` → :class:`RunTable` (an Arrow table: one row per run of a ``[sweep]``, or of
  shard ``k`` of ``n``), :func:`merge_tables`, :func:`study_from_table` (a plain study's summary,
  cases and figure from its merged table), and :mod:`ptc.distributed` (the shards as Ray tasks).

Every invalid input raises :class:`PtcError` (a ``ValueError``) whose message names the field.
"""

from __future__ import annotations

from typing import Any, Mapping, Optional

from ._ptc import (
    Assessment,
    Case,
    Controller,
    ControllerStatus,
    Design,
    Figure,
    Model,
    PtcError,
    Robot,
    RunTable,
    Scenario,
    StudyResult,
    __version__,
    assess,
    builtin_names,
    design,
    merge_tables,
    prescribed_time,
    run_shard,
    study_from_table,
)

__all__ = [
    "Assessment",
    "Case",
    "Controller",
    "ControllerStatus",
    "Design",
    "Figure",
    "Itc",
    "Model",
    "PrescribedTime",
    "PtcError",
    "Robot",
    "RunTable",
    "Scenario",
    "StudyResult",
    "__version__",
    "assess",
    "builtin_names",
    "design",
    "merge_tables",
    "run_shard",
    "study_from_table",
]


def PrescribedTime(
    model: Robot,
    itc: Mapping[str, Any],
    mapping: Mapping[str, Any],
    tau: float,
    t0: float = 0.0,
    epsilon: Optional[float] = None,
    sigma: Optional[float] = None,
    scale_to_k1: bool = False,
) -> Controller:
    """A prescribed-time controller (eq. 19 with the switching of eq. 26p) from parts.

    ``itc`` is a dict of a scenario's ``[itc]`` table (e.g. ``{"kind": "pd-gravity", "p": -0.1,
    "d": -1.0, "goal": [1.57, 0.0]}``), ``mapping`` one of ``[ptc.mapping]`` (e.g. ``{"kind":
    "fractional", "terms": [{"a": 20, "b": 1, "c": 1}]}``), ``model`` the nominal model. Errors name
    the field as in a scenario file (``itc.p``, ``ptc.mapping.terms[0].a``).
    """
    return prescribed_time(
        model,
        dict(itc),
        dict(mapping),
        tau,
        t0=t0,
        epsilon=epsilon,
        sigma=sigma,
        scale_to_k1=scale_to_k1,
    )


_UNUSED_MAPPING = {"kind": "fractional", "terms": [{"a": 1.0, "b": 1.0, "c": 1.0}]}


def Itc(model: Robot, itc: Mapping[str, Any]) -> Controller:
    """The infinite-time controller ``u = f(q̇, q)`` on its own, from a dict of ``[itc]``."""
    return prescribed_time(model, dict(itc), _UNUSED_MAPPING, 1.0, kind="itc")
