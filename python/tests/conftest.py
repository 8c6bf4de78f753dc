"""Shared paths and fixtures of the Python tests."""

from __future__ import annotations

import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
REFERENCE = ROOT / "reference"


@pytest.fixture(scope="session")
def ptc_bin() -> pathlib.Path:
    """The `ptc` command-line binary (`PTC_BIN`, else target/release/ptc)."""
    p = pathlib.Path(os.environ.get("PTC_BIN", ROOT / "target" / "release" / "ptc"))
    if not p.exists():
        pytest.fail(f"the ptc binary {p} is missing: run `cargo build --release -p ptc-cli`")
    return p
