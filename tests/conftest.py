"""Shared fixtures: robots are loaded once per session (example-robot-data parsing is slow)."""

import numpy as np
import pytest

import gaussqp


@pytest.fixture(scope="session")
def panda() -> gaussqp.Robot:
    return gaussqp.load_robot("panda", armature=0.1)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(1234)


def random_state(robot: gaussqp.Robot, rng: np.random.Generator, spread: float = 0.5):
    """A random configuration near the rest posture and a random velocity."""
    q = robot.q_rest + spread * rng.uniform(-1, 1, robot.nq)
    v = rng.normal(0.0, 0.5, robot.nv)
    return q, v
