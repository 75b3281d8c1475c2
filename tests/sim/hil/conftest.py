"""Shared fixtures of the hardware-in-the-loop tests: one set of rendered fisheye frames."""

from __future__ import annotations

from pathlib import Path

import pytest
from hil_frames import TILTS, render_fisheye_frames


@pytest.fixture(scope="session")
def frames(tmp_path_factory) -> Path:
    """Fisheye frames of the 3 x 2 grid in capture order (node, then tilt 0 and 5 deg)."""
    folder = tmp_path_factory.mktemp("frames") / "cam"
    render_fisheye_frames(folder, TILTS)
    return folder
