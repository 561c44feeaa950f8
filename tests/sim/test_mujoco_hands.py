"""EE1's pads and grooves (the MuJoCo hands, fast)."""

from __future__ import annotations

import numpy as np
import pytest

from heftkit.errors import ConfigError
from heftkit.sim.mujoco.hands import (
    GROOVE_ANGLES_RAD,
    GROOVE_LINES,
    MAX_GROOVE_RADIUS_M,
    PAD_SPHERE_RADIUS_M,
    Groove,
    pad_sphere_positions,
)


@pytest.mark.parametrize("axis", ["y", "z"])
def test_grooved_pad_spheres_lie_on_an_arc_around_the_rod(axis: str) -> None:
    groove = Groove(axis, 0.018)
    pts = pad_sphere_positions(groove)
    assert pts.shape == (len(GROOVE_ANGLES_RAD) * GROOVE_LINES, 3)
    # The rod's axis, in the +x jaw's finger frame: one rod radius in front of the flat
    # pad plane (x = 0), at the pad centre; every sphere touches the rod's surface.
    across = 2 if axis == "y" else 1
    radial = np.hypot(pts[:, 0] + groove.radius_m, pts[:, across])
    np.testing.assert_allclose(radial, groove.radius_m + PAD_SPHERE_RADIUS_M, atol=1e-12)
    assert np.ptp(pts[:, 1 if axis == "y" else 2]) > 0.05  # lines run along the rod
    assert pts[:, 0].min() == pytest.approx(PAD_SPHERE_RADIUS_M - groove.depth_m)
    flat = pad_sphere_positions(None)
    np.testing.assert_allclose(flat[:, 0], PAD_SPHERE_RADIUS_M)


def test_groove_rejects_a_bad_axis_or_radius() -> None:
    with pytest.raises(ConfigError, match="one of"):
        Groove("x", 0.01)
    with pytest.raises(ConfigError, match="radius_m"):
        Groove("z", MAX_GROOVE_RADIUS_M + 0.01)
