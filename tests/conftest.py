"""Shared fixtures: a seeded generator and the three reference robots (loaded once per session).

``rng`` is function-scoped (every test starts from the same seed); ``scara`` (the chapter-7
UCB/NSK SCARA without payload), ``ur5`` and ``panda`` (7-DoF, fingers locked) are session-scoped:
tests must not mutate them (use ``robot.copy()`` or ``robot.with_payload(...)``, which copy the
model). Geometry is built lazily on first access to ``visual_model``.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import settings

from arc_pin.robots import load_robot

# Property tests are seeded too: derandomized examples, no example database written into the checkout,
# no per-example deadline (the machine is shared; timing is never asserted).
settings.register_profile("arc_pin", derandomize=True, database=None, deadline=None)
settings.load_profile("arc_pin")


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20260514)


@pytest.fixture(scope="session")
def scara():
    return load_robot("ucb_nsk_scara")


@pytest.fixture(scope="session")
def ur5():
    return load_robot("ur5")


@pytest.fixture(scope="session")
def panda():
    return load_robot("panda")
