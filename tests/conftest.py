"""Shared fixtures: seeded generators, the paper's arm, and the test URDFs."""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

DATA = Path(__file__).parent / "data"


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261212)


@pytest.fixture(scope="session")
def arm():
    from dynmanip import chiacchio3

    return chiacchio3()


@pytest.fixture(scope="session")
def spatial4():
    from dynmanip import Robot

    return Robot.from_urdf(DATA / "spatial4.urdf", "tool")


@pytest.fixture(scope="session")
def data_dir() -> Path:
    return DATA
