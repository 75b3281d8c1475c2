"""The committed stubs of the private extension (vpr/_native/_kernels.pyi) match the built module."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import vpr._native

STUB = Path(vpr._native.__file__).with_name("_kernels.pyi")
REGENERATE = "python -m nanobind.stubgen -m vpr._native._kernels -o vpr/_native/_kernels.pyi"


def test_committed_stub_matches_the_extension(tmp_path):
    pytest.importorskip("nanobind.stubgen")
    out = tmp_path / "_kernels.pyi"
    cmd = [sys.executable, "-m", "nanobind.stubgen", "-m", "vpr._native._kernels", "-o", str(out), "-q"]
    subprocess.run(cmd, check=True, timeout=120)
    assert STUB.is_file(), f"missing {STUB}; generate it with `{REGENERATE}`"
    assert out.read_text() == STUB.read_text(), f"{STUB} is out of date; regenerate it with `{REGENERATE}`"


def test_stub_declares_the_public_classes():
    text = STUB.read_text()
    for name in ("class Stack:", "class WarpKernel:", "class CompassKernel:", "def cpu_features()"):
        assert name in text
