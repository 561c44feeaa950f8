"""Wrist-sensor settings for the tests (importable from every test)."""

from __future__ import annotations

from heftkit.sim.logs import SensorNoise
from heftkit.sim.statics.config import WristSensorConfig


def quiet_sensor(noise_std: float = 0.0) -> WristSensorConfig:
    """A wrist sensor without bias or drift and with white noise of ``noise_std`` on every
    force (N) and torque (N·m) axis (default 0: exact readings)."""
    return WristSensorConfig(
        noise=SensorNoise(force_std_n=noise_std, torque_std_nm=noise_std),
        force_bias_max_n=0.0,
        torque_bias_max_nm=0.0,
        force_drift_max_n_s=0.0,
        torque_drift_max_nm_s=0.0,
    )
