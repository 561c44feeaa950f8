import numpy as np
import pytest

from heftkit.sim.logs import PayloadTruth


@pytest.fixture
def payload() -> PayloadTruth:
    return PayloadTruth(
        mass_kg=14.0,
        com_m=np.array([0.12, -0.08, -0.25]),
        force_bias_n=np.array([2.0, -1.5, 1.0]),
        torque_bias_nm=np.array([0.2, -0.1, 0.05]),
    )
