"""Validation of the MuJoCo robot's configuration (the hand's pad and jaw fields)."""

from __future__ import annotations

import pytest

from heftkit.errors import ConfigError
from heftkit.sim.mujoco.config import MujocoConfig


@pytest.mark.parametrize("condim", [1, 5, 7])
def test_a_pad_condim_mujoco_has_no_such_contact_for_is_refused_listing_the_valid(
    condim: int,
) -> None:
    with pytest.raises(ConfigError, match=rf"\(3, 4, 6\), got {condim}"):
        MujocoConfig(pad_condim=condim)


@pytest.mark.parametrize(
    "field",
    ["pad_solref_s", "pad_nub_height_m", "jaw_damping_ns_per_m"],
)
def test_pad_and_jaw_lengths_and_rates_must_be_positive(field: str) -> None:
    with pytest.raises(ConfigError, match=field):
        MujocoConfig(**{field: 0.0})  # type: ignore[arg-type]


@pytest.mark.parametrize("field", ["pad_torsional_friction_m", "pad_rolling_friction_m"])
def test_pad_torsional_and_rolling_friction_may_be_zero_not_negative(field: str) -> None:
    assert getattr(MujocoConfig(**{field: 0.0}), field) == 0.0  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match=field):
        MujocoConfig(**{field: -0.01})  # type: ignore[arg-type]
