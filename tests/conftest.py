"""Shared fixtures: paths of the shipped maps."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import settings

# CI runs the same examples every time (reproducible); local runs explore new ones.
settings.register_profile("ci", derandomize=True, database=None, print_blob=True)
settings.register_profile("dev", print_blob=True)
settings.load_profile("ci" if os.environ.get("CI") else "dev")

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "maps" / "examples"
SHIPPED_MAPS = sorted(EXAMPLES.glob("*.yaml"))


@pytest.fixture
def examples_dir() -> Path:
    return EXAMPLES
