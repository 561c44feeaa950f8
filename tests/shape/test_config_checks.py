"""The checks a GPISConfig runs on itself (heftkit.shape._config_checks)."""

from __future__ import annotations

import pytest

from heftkit.errors import ConfigError
from heftkit.shape import GPISConfig


@pytest.mark.parametrize(
    "field, value",
    [
        ("epsilon_m", 0.0),
        ("noise_contact", -1.0),
        ("n_boundary", 2),
        ("R_factor", 0.9),
        ("R_factor", 4.0 / 3.0),  # exactly on the PSD limit: no margin (issue 13 §4)
        ("R_factor", 1.3),
        ("prior_mean", "cube"),
        ("free_inclusion_prob", 1.5),
        ("boundary_scale", 0.5),
        ("chunk_bytes", 10),
    ],
)
def test_config_validation_names_field(field: str, value: object) -> None:
    with pytest.raises(ConfigError, match=field):
        GPISConfig(**{field: value})  # type: ignore[arg-type]
