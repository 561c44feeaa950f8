"""The persistent-change test of a still load (heftkit.behaviour.slip_change)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from heftkit.behaviour.config import SlipConfig
from heftkit.behaviour.slip_change import ChangeRun, angle_deg, persistent_change, step_spread

RATE_HZ = 500.0
CFG = SlipConfig()


def _still(duration_s: float, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A still load's samples: t (n,), force (n, 3) N and torque (n, 3) N·m with 0.02 N·m /
    0.1 N white noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration_s, 1.0 / RATE_HZ)
    f = np.array([0.0, 0.0, -150.0]) + 0.1 * rng.standard_normal((len(t), 3))
    tau = np.array([3.0, -2.0, 0.5]) + 0.02 * rng.standard_normal((len(t), 3))
    return t, f, tau


@given(
    onset_s=st.floats(0.3, 1.2),
    size_nm=st.floats(1.5, 20.0),
    axis=st.integers(0, 2),
    seed=st.integers(0, 10_000),
)
def test_a_step_that_stays_is_found_after_persisting(
    onset_s: float, size_nm: float, axis: int, seed: int
) -> None:
    t, f, tau = _still(2.0, seed)
    tau[t >= onset_s, axis] += size_nm
    found = persistent_change(t, f, tau, np.zeros(len(t)), CFG)
    assert found is not None
    # the rolling median passes the threshold within a window of the step; then it must
    # persist for persist_s
    assert onset_s - 1e-9 <= found.onset_t_s <= onset_s + CFG.window_s
    assert found.t_s - found.onset_t_s == pytest.approx(CFG.persist_s, abs=2.0 / RATE_HZ)
    assert found.torque_change_nm == pytest.approx(size_nm, rel=0.05)


@given(size_nm=st.floats(1.5, 20.0), seed=st.integers(0, 10_000))
def test_a_pulse_that_returns_is_no_change(size_nm: float, seed: int) -> None:
    t, f, tau = _still(2.0, seed)
    pulse = (t >= 0.5) & (t < 0.5 + 0.8 * CFG.persist_s)
    tau[pulse, 0] += size_nm
    assert persistent_change(t, f, tau, np.zeros(len(t)), CFG) is None


def test_noise_alone_and_a_short_stream_are_no_change() -> None:
    t, f, tau = _still(2.0, 3)
    assert persistent_change(t, f, tau, np.zeros(len(t)), CFG) is None
    short = t < CFG.reference_s
    assert persistent_change(t[short], f[short], tau[short], np.zeros(short.sum()), CFG) is None


def test_extra_threshold_hides_a_change_within_it() -> None:
    t, f, tau = _still(2.0, 4)
    tau[t >= 0.6, 1] += 2.0
    assert persistent_change(t, f, tau, np.full(len(t), 2.5), CFG) is None
    assert persistent_change(t, f, tau, np.full(len(t), 1.0), CFG) is not None


def test_a_run_that_swings_round_restarts() -> None:
    run = ChangeRun()
    e = np.array([1.0, 0.0, 0.0])
    assert run.update(0.0, 2.0 * e, 2.0, True) == 0.0
    assert run.update(0.1, 2.0 * e, 2.0, True) == pytest.approx(0.1)
    # the change now points the other way: a new run starts here
    assert run.update(0.2, -2.0 * e, 2.0, True) == 0.0
    # an unflagged sample ends it
    assert run.update(0.3, np.zeros(3), 0.0, False) == -1.0


def test_step_spread_and_angle() -> None:
    rng = np.random.default_rng(0)
    x = 0.5 * rng.standard_normal((20_000, 3)) + np.linspace(0, 5, 20_000)[:, None]
    # successive differences of white noise have √2 σ; the slow ramp does not count
    np.testing.assert_allclose(step_spread(x), 0.5 * np.sqrt(2.0), rtol=0.03)
    assert angle_deg(np.array([1.0, 0, 0]), np.array([0, 2.0, 0])) == pytest.approx(90.0)
    assert angle_deg(np.zeros(3), np.array([0, 2.0, 0])) == 0.0
