"""Shared fixtures and helpers of the Python test suite."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

import singid

REPO_ROOT = Path(__file__).resolve().parent.parent

# No example database: nothing is written into the checkout, and runs depend on the seed only.
settings.register_profile(
    "default",
    deadline=None,
    max_examples=40,
    database=None,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile("ci", parent=settings.get_profile("default"), derandomize=True)
settings.load_profile("ci" if os.environ.get("CI") else "default")


@pytest.fixture
def repo_root() -> Path:
    """The repository's top directory."""
    return REPO_ROOT


@pytest.fixture
def rng() -> np.random.Generator:
    """A seeded random generator, the same in every test."""
    return np.random.default_rng(20240613)


def random_q(robot: singid.Robot, rng: np.random.Generator, count: int | None = None) -> np.ndarray:
    """Random configurations inside the joint limits (clipped to ±π for unlimited joints)."""
    lower = np.maximum(robot.limits[:, 0], -np.pi)
    upper = np.minimum(robot.limits[:, 1], np.pi)
    shape = (robot.dof,) if count is None else (count, robot.dof)
    return rng.uniform(lower, upper, size=shape)
