"""Shared fixtures of the tiltsim Python tests: paths into the source tree.

The tests import the *installed* ``tiltsim`` package; only data files (check-cases,
vehicles, reference tables) are read from the repository, located relative to this file.
"""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
"""The repository root (this file is crates/py/tests/conftest.py)."""


@pytest.fixture(scope="session")
def root() -> Path:
    assert (ROOT / "Cargo.toml").is_file(), f"not the repository root: {ROOT}"
    return ROOT
