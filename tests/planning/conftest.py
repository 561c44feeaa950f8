"""Fixtures of the planning tests."""

from __future__ import annotations

import pytest
from planning_helpers import make_estimate

from heftkit.estimation import PayloadEstimate


@pytest.fixture
def estimate() -> PayloadEstimate:
    return make_estimate()
