"""Payload estimation from wrist F/T: mass, centre of mass and sensor bias (paper §III)."""

from heftkit.estimation.config import (
    BIAS_MODES,
    HeteroscedasticCOMConfig,
    NormalGammaConfig,
    PayloadConfig,
    PayloadPrior,
    QuasiStaticConfig,
    RobustConfig,
)
from heftkit.estimation.payload import FitDiagnostics, JointPayloadEstimator
from heftkit.estimation.result import STANDARD_GRAVITY_MPS2, PayloadEstimate
from heftkit.estimation.samples import WrenchSamples

__all__ = [
    "BIAS_MODES",
    "STANDARD_GRAVITY_MPS2",
    "FitDiagnostics",
    "HeteroscedasticCOMConfig",
    "JointPayloadEstimator",
    "NormalGammaConfig",
    "PayloadConfig",
    "PayloadEstimate",
    "PayloadPrior",
    "QuasiStaticConfig",
    "RobustConfig",
    "WrenchSamples",
]
