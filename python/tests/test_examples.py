"""The Python examples run."""

from __future__ import annotations

import subprocess
import sys

from conftest import ROOT


def test_fig2_script(tmp_path) -> None:
    r = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "python" / "fig2.py"), str(tmp_path)],
        capture_output=True,
        text=True,
        check=True,
    )
    assert "ptc-nominal" in r.stdout
    assert (tmp_path / "figure.png").read_bytes()[:4] == b"\x89PNG"
    assert "<svg" in (tmp_path / "figure.svg").read_text()[:300]
