"""Shared fixtures: seeded generators, the paper's arm, and the test URDFs."""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")


def pytest_configure(config):
    # Every 3-D analysis of the suite runs the compiled kernel from its first state, so that
    # two analyses of a state compare exactly whatever ran before them; the "auto" policy
    # (numpy for a process's first states) has its own tests in test_compiled_kernel.py.
    # The CLI's subprocesses keep the default.
    from dynmanip.analysis import _kernel

    _kernel.compiled_policy("always")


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
