"""Shared fixtures: paths of the shipped maps."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "maps" / "examples"
SHIPPED_MAPS = sorted(EXAMPLES.glob("*.yaml"))


@pytest.fixture
def examples_dir() -> Path:
    return EXAMPLES
