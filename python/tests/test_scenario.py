"""Scenarios: built-ins, TOML and dict round trips, field changes and their validation."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

import ptc


def test_builtin_names_and_bad_name() -> None:
    names = ptc.builtin_names()
    assert "paper-fig2" in names
    with pytest.raises(ptc.PtcError, match="paper-fig2") as e:
        ptc.Scenario.builtin("no-such-scenario")
    assert e.value.field == "scenario"
    assert isinstance(e.value, ValueError)


def test_toml_round_trip_and_file(tmp_path) -> None:
    s = ptc.Scenario.builtin("paper-fig2")
    text = s.to_toml()
    assert ptc.Scenario.from_toml(text) == s
    f = tmp_path / "s.toml"
    f.write_text(text)
    loaded = ptc.Scenario.from_file(f)
    assert loaded.to_dict() == s.to_dict()
    assert str(loaded.base_dir) == str(tmp_path)


def test_dict_round_trip_and_copy() -> None:
    s = ptc.Scenario.builtin("panda-obstacle")
    d = s.to_dict()
    assert ptc.Scenario.from_dict(d) == s
    c = copy.deepcopy(s)
    c.set("simulation.t_end", 3.0)
    assert s.to_dict()["simulation"]["t_end"] != 3.0


def test_set_and_update_change_fields() -> None:
    s = ptc.Scenario.builtin("paper-fig2")
    s.update({"ptc": {"tau": 10, "mapping": {"kind": "fractional", "terms": [{"a": 10, "b": 1, "c": 1}]}}})
    assert s.to_dict()["ptc"]["tau"] == 10.0
    assert s.t_tau == 10.0
    s.set("itc.goal[0]", np.float64(1.0))
    assert s.to_dict()["itc"]["goal"] == [1.0, 0.0]
    s.set("initial.q", np.array([0.1, 0.0]))
    assert s.to_dict()["initial"]["q"] == [0.1, 0.0]
    s.set("monte_carlo.runs", 3)
    assert s.to_dict()["monte_carlo"]["runs"] == 3
    s.set("ptc.t0", 0.0)  # an optional field that was absent
    assert s.to_dict()["ptc"]["t0"] == 0.0


@pytest.mark.parametrize(
    ("path", "value", "field", "text"),
    [
        ("ptc.taux", 1.0, "ptc.taux", "unknown field"),
        ("ptc.tau", -1.0, "ptc", "tau"),
        ("ptc.tau", float("nan"), "ptc.tau", "finite"),
        ("itc.goal", [1.0], "itc.goal", "expected 2, got 1"),
        ("itc.goal[5]", 1.0, "itc.goal[5]", "out of range"),
        ("monte_carlo.runs", 2.5, "monte_carlo.runs", "invalid type"),
        ("simulation.method", "euler", "simulation.method", "unknown variant"),
        ("ptc.switching.epsilon", 50.0, "ptc.switching", "epsilon"),
        ("itc.p", "stiff", "itc.p", ""),
        ("", 1.0, "", "empty"),
    ],
)
def test_bad_fields_raise_naming_the_field(path: str, value: object, field: str, text: str) -> None:
    s = ptc.Scenario.builtin("paper-fig2")
    before = s.to_dict()
    with pytest.raises(ptc.PtcError) as e:
        s.set(path, value)
    msg = str(e.value)
    assert text in msg
    if field:
        assert e.value.field is not None and e.value.field.startswith(field), (e.value.field, msg)
    assert s.to_dict() == before, "a refused change must leave the scenario as it was"


def test_from_dict_and_toml_errors_name_the_field() -> None:
    d = ptc.Scenario.builtin("paper-fig2").to_dict()
    d["simulation"]["t_end"] = "long"
    with pytest.raises(ptc.PtcError) as e:
        ptc.Scenario.from_dict(d)
    assert e.value.field == "simulation.t_end"
    with pytest.raises(ptc.PtcError) as e2:
        ptc.Scenario.from_toml("name = 'x'\n[plant]\nmodel = 'nope'\n")
    assert "plant" in str(e2.value)
    with pytest.raises(ptc.PtcError):
        ptc.Scenario.from_file("/no/such/file.toml")


def test_update_is_validated_as_a_whole() -> None:
    s = ptc.Scenario.builtin("paper-fig2")
    # a plant with 2 joints and an initial state of 3 values: refused, names initial.q
    with pytest.raises(ptc.PtcError) as e:
        s.update({"initial": {"q": [0.0, 0.0, 0.0]}})
    assert e.value.field == "initial.q"
    with pytest.raises(ptc.PtcError):
        s.update({"simulation": {"t_end": math.inf}})
