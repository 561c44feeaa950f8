"""The truth and error models of a simulated log (heftkit.sim.log_models)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from heftkit import ConfigError
from heftkit.errors import HeftkitError
from heftkit.sim import logs
from heftkit.sim.log_models import (
    KickConfig,
    PayloadSwap,
    PayloadTruth,
    PoseSchedule,
    SensorErrors,
    SensorNoise,
    combined_payload,
)


def test_config_errors_name_the_field() -> None:
    with pytest.raises(ConfigError, match="tilt_deg"):
        PoseSchedule(tilt_deg=120)
    with pytest.raises(ConfigError, match="nan_rate"):
        SensorNoise(nan_rate=1.5)
    with pytest.raises(ConfigError, match=r"n_kicks.*-1"):
        KickConfig(n_kicks=-1)
    with pytest.raises(ConfigError, match="force_range_n"):
        KickConfig(force_range_n=(5.0, 1.0))
    with pytest.raises(ConfigError, match=r"after_dwell.*-2"):
        PayloadSwap(PayloadTruth(mass_kg=1.0, com_m=np.zeros(3)), after_dwell=-2)
    with pytest.raises(HeftkitError, match="force_bias_drift_n"):
        SensorErrors(force_bias_drift_n=-1.0)
    with pytest.raises(HeftkitError, match="com_m"):
        PayloadTruth(mass_kg=1.0, com_m=np.zeros(2))
    with pytest.raises(HeftkitError, match="mass_kg"):
        PayloadTruth(mass_kg=0.0, com_m=np.zeros(3))


def test_the_simulator_module_re_exports_the_models() -> None:
    for name in ("KickConfig", "LogTruth", "PayloadSwap", "PayloadTruth", "SensorErrors"):
        assert getattr(logs, name).__module__ == "heftkit.sim.log_models"
        assert name in logs.__all__


def test_no_tool_leaves_the_payload_as_it_is() -> None:
    p = PayloadTruth(mass_kg=3.0, com_m=np.array([0.1, 0.0, 0.2]))
    assert combined_payload(p, None) is p


@settings(max_examples=40, deadline=None)
@given(
    m1=st.floats(0.1, 30.0),
    m2=st.floats(0.1, 5.0),
    c1=st.lists(st.floats(-0.5, 0.5), min_size=3, max_size=3),
    c2=st.lists(st.floats(-0.5, 0.5), min_size=3, max_size=3),
)
def test_combined_body_has_the_parts_mass_com_and_parallel_axis_inertia(
    m1: float, m2: float, c1: list[float], c2: list[float]
) -> None:
    a = PayloadTruth(mass_kg=m1, com_m=np.array(c1), force_bias_n=np.array([1.0, 2.0, 3.0]))
    b = PayloadTruth(mass_kg=m2, com_m=np.array(c2), inertia_kg_m2=np.diag([0.01, 0.02, 0.03]))
    both = combined_payload(a, b)
    assert both.mass_kg == pytest.approx(m1 + m2)
    # the combined COM carries the same first moment as the parts
    np.testing.assert_allclose(both.mass_kg * both.com_m, m1 * a.com_m + m2 * b.com_m, atol=1e-12)

    # the inertia about any point (here the origin) is the sum of the parts' inertias there
    def about_origin(p: PayloadTruth) -> np.ndarray:
        c = p.com_m
        return p.inertia_kg_m2 + p.mass_kg * (float(c @ c) * np.eye(3) - np.outer(c, c))

    np.testing.assert_allclose(about_origin(both), about_origin(a) + about_origin(b), atol=1e-9)
    np.testing.assert_array_equal(both.force_bias_n, a.force_bias_n)
