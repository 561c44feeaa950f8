"""A wrist F/T sensor's imperfections over time: bias, linear drift, per-axis white noise,
garbage spikes and dropped rows (the model of :mod:`heftkit.sim.logs`, per axis), and the
kick profile of the wrist-log simulator."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from heftkit.sim.logs import KickConfig
from heftkit.sim.statics.config import WristSensorConfig

__all__ = ["SensorState", "kick_profile"]

Array = NDArray[np.float64]


class SensorState:
    """One sensor's drawn bias and drift and its noise stream.

    Parameters
    ----------
    config
        The sensor model.
    rng
        The sensor's own random stream (draws bias and drift now, noise per call).
    """

    def __init__(self, config: WristSensorConfig, rng: np.random.Generator) -> None:
        self.config = config
        self.rng = rng
        bias_max = np.array([config.force_bias_max_n] * 3 + [config.torque_bias_max_nm] * 3)
        drift_max = np.array([config.force_drift_max_n_s] * 3 + [config.torque_drift_max_nm_s] * 3)
        self.bias: Array = rng.uniform(-1.0, 1.0, 6) * bias_max
        """Offset (6,) at t = 0, (f, τ), N and N·m."""
        self.drift_per_s: Array = rng.uniform(-1.0, 1.0, 6) * drift_max
        """Linear drift rate (6,), N/s and N·m/s."""
        self.std: Array = config.std
        """White-noise std (6,)."""

    def offset(self, t_s: Array) -> Array:
        """Bias plus drift (n, 6) at the times (n,)."""
        out: Array = self.bias + np.outer(t_s, self.drift_per_s)
        return out

    def measure(self, t_s: Array, clean: Array) -> Array:
        """Readings (n, 6) of the true loads ``clean`` (n, 6) at times ``t_s`` (n,)."""
        n = len(t_s)
        y = clean + self.offset(t_s) + self.rng.normal(size=(n, 6)) * self.std
        noise = self.config.noise
        if noise.spike_rate > 0:
            hit = np.flatnonzero(self.rng.uniform(size=n) < noise.spike_rate)
            ch = self.rng.integers(6, size=len(hit))
            y[hit, ch] += (
                self.rng.choice([-1.0, 1.0], size=len(hit))
                * noise.spike_magnitude_n
                * self.rng.uniform(0.2, 1.0, size=len(hit))
            )
        if noise.nan_rate > 0:
            y[self.rng.uniform(size=n) < noise.nan_rate] = np.nan
        return y


def kick_profile(t_s: Array, t0_s: float, kicks: KickConfig) -> Array:
    """Share (n,) of a kick's peak force at times ``t_s``: a sin² pulse of
    ``kicks.duration_s`` from ``t0_s``, then the damped wobble of the object in the grasp
    (the profile :func:`heftkit.sim.logs.simulate_log` uses)."""
    tt = t_s - t0_s
    pulse = np.where(
        (tt >= 0) & (tt <= kicks.duration_s), np.sin(np.pi * tt / kicks.duration_s) ** 2, 0.0
    )
    after = tt - kicks.duration_s
    wobble = np.where(
        after > 0,
        kicks.wobble_share
        * np.exp(-after / kicks.wobble_s)
        * np.sin(2 * np.pi * kicks.wobble_hz * after),
        0.0,
    )
    out: Array = pulse + wobble
    return out
