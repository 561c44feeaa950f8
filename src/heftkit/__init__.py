"""heftkit: weight, centre of mass and shape of a held object from proprioception.

The package follows the data flow: :mod:`heftkit.estimation` (wrist F/T → mass, COM, bias),
:mod:`heftkit.shape` (touches → GPIS surface), :mod:`heftkit.planning` (where the second arm
supports the load); :mod:`heftkit.sim` and :mod:`heftkit.io` sit at the edges.
"""

from heftkit.errors import (
    ConfigError,
    DataFormatError,
    HeftkitError,
    InsufficientDataError,
    InvalidValueError,
    KernelRangeError,
    NotFittedError,
    NumericalError,
    PlausibilityError,
    ShapeError,
)
from heftkit.spatial import Transform, Wrench, adjoint, transform_wrench

__version__ = "0.1.0"

__all__ = [
    "ConfigError",
    "DataFormatError",
    "HeftkitError",
    "InsufficientDataError",
    "InvalidValueError",
    "KernelRangeError",
    "NotFittedError",
    "NumericalError",
    "PlausibilityError",
    "ShapeError",
    "Transform",
    "Wrench",
    "__version__",
    "adjoint",
    "transform_wrench",
]
