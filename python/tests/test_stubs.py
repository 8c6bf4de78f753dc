"""The hand-written stubs agree with the extension module (mypy stubtest) and type-check."""

from __future__ import annotations

import pathlib
import subprocess
import sys

import pytest

HERE = pathlib.Path(__file__).resolve().parent


def test_stubtest() -> None:
    pytest.importorskip("mypy", reason="mypy is not installed")
    r = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "ptc", "--ignore-missing-stub"],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stdout + r.stderr


def test_examples_type_check() -> None:
    pytest.importorskip("mypy", reason="mypy is not installed")
    r = subprocess.run(
        [sys.executable, "-m", "mypy", "--strict", "--ignore-missing-imports", str(HERE / "typed_usage.py")],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stdout + r.stderr
