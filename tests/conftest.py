"""Shared fixtures."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
FLIGHT_DATA = Path(os.environ.get("FDTOOL_FLIGHT_DATA", REPO.parent / "shared" / "flight-data"))


@pytest.fixture(scope="session")
def repo_dir() -> Path:
    """The repository root."""
    return REPO


@pytest.fixture(scope="session")
def flight_data_dir() -> Path:
    """``../shared/flight-data`` (real flights); the test is skipped when it is absent."""
    if not FLIGHT_DATA.is_dir():
        pytest.skip(f"real flight data not found at {FLIGHT_DATA}")
    return FLIGHT_DATA


@pytest.fixture(scope="session")
def configs_dir() -> Path:
    """The repository's ``configs/`` folder."""
    return REPO / "configs"
