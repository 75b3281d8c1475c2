"""Suite-wide test settings: bakes go to a cache folder of the test session, never the user's, at
draft quality (``PANONAV_BAKE_QUALITY=draft``, inherited by subprocesses) unless a test asks for
other bake parameters or the environment sets a quality."""

from __future__ import annotations

import os

import pytest


@pytest.fixture(scope="session", autouse=True)
def _session_bake_cache(tmp_path_factory: pytest.TempPathFactory):
    """Point ``PANONAV_CACHE`` at a session folder (subprocesses inherit it) unless a test sets its own."""
    os.environ.setdefault("PANONAV_BAKE_QUALITY", "draft")
    old = os.environ.get("PANONAV_CACHE")
    os.environ["PANONAV_CACHE"] = str(tmp_path_factory.mktemp("panonav-cache"))
    yield
    if old is None:
        os.environ.pop("PANONAV_CACHE", None)
    else:
        os.environ["PANONAV_CACHE"] = old
