"""Shared fixtures: robots are loaded once per session (example-robot-data parsing is slow).

Randomised tests (hypothesis) are reproducible by default: the profile ``ci`` (loaded unless
``HYPOTHESIS_PROFILE`` says otherwise) derandomizes every ``@given`` test — the same examples on
every run and machine, so a failure in CI is a failure on your desk. The wide random search is a
separate, longer run:

    HYPOTHESIS_PROFILE=wide python -m pytest -q tests/test_hierarchy.py   # random seeds, 20× the examples

(``wide``: fresh random examples on every run, and :func:`examples` scales each test's count by
:data:`WIDE_FACTOR`); ``HYPOTHESIS_SEED=<n>`` with ``wide`` replays one such run
(``--hypothesis-seed=<n>`` does the same).
"""

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

import gaussqp

#: How many times more examples each randomised test draws in the ``wide`` profile
#: (``HYPOTHESIS_WIDE_FACTOR`` overrides it).
WIDE_FACTOR = int(os.environ.get("HYPOTHESIS_WIDE_FACTOR", "20"))

settings.register_profile("ci", derandomize=True, deadline=None, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("wide", derandomize=False, deadline=None, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow])
PROFILE = os.environ.get("HYPOTHESIS_PROFILE", "ci")
settings.load_profile(PROFILE)


def examples(n: int) -> int:
    """A test's example count: ``n`` in the reproducible ``ci`` profile, ``WIDE_FACTOR × n`` in ``wide``."""
    return n * WIDE_FACTOR if PROFILE == "wide" else n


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
