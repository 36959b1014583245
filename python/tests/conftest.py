"""Shared fixtures and the hypothesis profile of the cspr tests."""

import pathlib

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

import cspr

settings.register_profile(
    "cspr",
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
settings.load_profile("cspr")

#: Workspace of the paper robot used by the tests: x, y, z (m), delta (rad).
WORKSPACE = np.array([[0.15, 1.05], [0.2, 1.0], [0.1, 0.9], [-0.6, 0.6]])


@pytest.fixture(scope="session")
def robot():
    """The paper robot."""
    return cspr.Robot.paper()


@pytest.fixture
def states():
    """32 seeded random states: workspace poses q, pose rates qd (m/s, rad/s)
    and drum torques tau (N m), each (32, 4)."""
    rng = np.random.default_rng(20180)
    n = 32
    q = WORKSPACE[:, 0] + (WORKSPACE[:, 1] - WORKSPACE[:, 0]) * rng.random((n, 4))
    qd = rng.uniform(-1.0, 1.0, (n, 4))
    tau = rng.uniform(0.1, 0.6, (n, 4))
    return q, qd, tau


#: The 2 s scenario fixture (scenarios/short.toml) of the batch, lanes, Dask,
#: hardening and API tests, as text.
SHORT = (pathlib.Path(__file__).parents[2] / "scenarios" / "short.toml").read_text()

#: The per-run arrays of a simulate_batch result that every run has.
BATCH_ARRAYS = (
    "max_error", "max_error_3d", "min_tension", "max_tension", "slack_time",
    "stop_time", "final_time", "slack_intervals", "steps", "stopped", "error",
)


@pytest.fixture(scope="session")
def short():
    """The scenario of scenarios/short.toml."""
    return cspr.Scenario.from_toml_str(SHORT)
