"""Shared fixtures: paths of the shipped maps; compiled CasADi code kept out of the home folder."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pytest
from hypothesis import Phase, settings

# CI runs the same examples every time (reproducible); local runs explore new ones.
settings.register_profile("ci", derandomize=True, database=None, print_blob=True)
settings.register_profile("dev", print_blob=True)
# tools/mutation.py only needs to know whether a test fails, not its smallest example.
settings.register_profile("mutation", derandomize=True, database=None,
                          phases=(Phase.explicit, Phase.generate))
settings.load_profile(os.environ.get("VISIWALK_HYPOTHESIS_PROFILE")
                      or ("ci" if os.environ.get("CI") else "dev"))

# Compiled QP data functions go to a shared temporary folder, never ~/.cache
# (set at import time, before any test builds a QP; repeated runs reuse it).
os.environ.setdefault("VISIWALK_CACHE_DIR",
                      str(Path(tempfile.gettempdir()) / f"visiwalk-test-cache-{os.getuid()}"))

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "maps" / "examples"
SHIPPED_MAPS = sorted(EXAMPLES.glob("*.yaml"))


@pytest.fixture
def examples_dir() -> Path:
    return EXAMPLES
