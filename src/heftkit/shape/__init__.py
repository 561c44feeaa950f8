"""Shape from touch: a Gaussian-process implicit surface (paper Sec. IV)."""

from heftkit.shape.config import GPISConfig
from heftkit.shape.gpis import GPIS, GPISPrediction
from heftkit.shape.kernels import ThinPlateKernel

__all__ = [
    "GPIS",
    "GPISConfig",
    "GPISPrediction",
    "ThinPlateKernel",
]
