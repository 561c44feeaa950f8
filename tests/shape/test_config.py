"""``GPISConfig.preset``: the named shape models (issue 13)."""

from __future__ import annotations

import dataclasses

import pytest

from heftkit.errors import ConfigError
from heftkit.shape import GPIS_PRESETS, THIN_MEMBERS_R_FACTOR, GPISConfig


def test_paper_preset_is_the_default_config() -> None:
    assert GPISConfig.preset("paper") == GPISConfig()


def test_thin_members_preset_is_the_measured_model() -> None:
    cfg = GPISConfig.preset("thin_members")
    assert (cfg.symmetry, cfg.symmetry_acceptance) == ("detect", "greedy")
    assert (cfg.variance_scale, cfg.variance_quantile) == ("loo", 0.95)
    assert cfg.R_factor == THIN_MEMBERS_R_FACTOR == 1.7
    # everything else is the paper's
    changed = {
        f.name
        for f in dataclasses.fields(GPISConfig)
        if getattr(cfg, f.name) != getattr(GPISConfig(), f.name)
    }
    assert changed == {"symmetry", "variance_scale", "variance_quantile", "R_factor"}


@pytest.mark.parametrize("name", GPIS_PRESETS)
def test_preset_fields_override(name: str) -> None:
    cfg = GPISConfig.preset(name, symmetry="none", n_boundary=32)
    assert cfg.symmetry == "none" and cfg.n_boundary == 32
    assert GPISConfig.preset(name, R_factor=2.0).R_factor == 2.0


def test_unknown_preset_lists_the_valid_ones() -> None:
    with pytest.raises(ConfigError, match=r"\('paper', 'thin_members'\), got 'thin'"):
        GPISConfig.preset("thin")


def test_unknown_or_invalid_field_is_refused() -> None:
    with pytest.raises(ConfigError, match=r"no field.*colour"):
        GPISConfig.preset("paper", colour="red")
    with pytest.raises(ConfigError, match="R_factor"):
        GPISConfig.preset("thin_members", R_factor=1.0)
