"""Fixtures shared by every test package: seeded generators and geometry from the catalogue.

Geometry comes from :mod:`heftkit.sim.objects` (exact boolean-union meshes) and from the
analytic surfaces in ``tests/surfaces.py``, so no test writes its own copy of a sphere or a
box sampler.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import settings

from heftkit.sim.offscreen import use_offscreen_gl
from surfaces import SurfacePoints, sample_surface

# MuJoCo picks its OpenGL back end when first imported (no test module has yet): offscreen
# EGL for the frame tests, as ``heftkit reproduce --render`` asks for it.
use_offscreen_gl()

# No per-example deadline: the first example of a test pays numba's compile (or load) of the
# loops it reaches, and a shared CI core can stall any example; correctness, not time, is
# what these properties check. Derandomised: every run (CI's included) draws the same
# examples, like the seeded generators below, so a green run is reproducible; widen a
# property's search by raising its ``max_examples``, not by rerunning.
settings.register_profile("heftkit", deadline=None, derandomize=True)
settings.load_profile("heftkit")


@pytest.fixture
def rng() -> np.random.Generator:
    """A generator with a fixed seed (one per test)."""
    return np.random.default_rng(20261216)


@pytest.fixture(scope="session")
def box_points() -> SurfacePoints:
    """120 points with outward normals on the catalogue's box (seeded)."""
    return sample_surface("box", 120, seed=1)
