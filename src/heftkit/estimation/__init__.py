"""Payload estimation from wrist F/T: mass, centre of mass and sensor bias (paper §III).

* :class:`JointPayloadEstimator` — the default: Bayesian regression of mass, COM and bias
  with the sample selection and robustness a real log needs (batch ``fit`` and online
  ``update``).
* :class:`HeteroscedasticCOMEstimator`, :class:`NormalGammaWeightEstimator` — the paper's own
  models; :class:`PaperPayloadEstimator` combines them, :class:`LeastSquaresPayloadEstimator`
  is the plain baseline.
* :func:`propose_from_estimate` — the next wrist pose by expected information gain;
  :func:`cramer_rao_bound` — the best any estimator can do on a given schedule.
"""

from heftkit.estimation.baselines import LeastSquaresPayloadEstimator, PaperPayloadEstimator
from heftkit.estimation.bounds import cramer_rao_bound
from heftkit.estimation.com import HeteroscedasticCOMEstimator, com_measurement
from heftkit.estimation.config import (
    BIAS_MODES,
    HeteroscedasticCOMConfig,
    NormalGammaConfig,
    PayloadConfig,
    PayloadPrior,
    QuasiStaticConfig,
    RobustConfig,
)
from heftkit.estimation.next_pose import (
    NextPoseConfig,
    PoseProposal,
    propose_from_estimate,
    propose_next_pose,
)
from heftkit.estimation.payload import FitDiagnostics, JointPayloadEstimator
from heftkit.estimation.result import STANDARD_GRAVITY_MPS2, PayloadEstimate
from heftkit.estimation.samples import WrenchSamples
from heftkit.estimation.weight import NormalGammaWeightEstimator

__all__ = [
    "BIAS_MODES",
    "STANDARD_GRAVITY_MPS2",
    "FitDiagnostics",
    "HeteroscedasticCOMConfig",
    "HeteroscedasticCOMEstimator",
    "JointPayloadEstimator",
    "LeastSquaresPayloadEstimator",
    "NextPoseConfig",
    "NormalGammaConfig",
    "NormalGammaWeightEstimator",
    "PaperPayloadEstimator",
    "PayloadConfig",
    "PayloadEstimate",
    "PayloadPrior",
    "PoseProposal",
    "QuasiStaticConfig",
    "RobustConfig",
    "WrenchSamples",
    "com_measurement",
    "cramer_rao_bound",
    "propose_from_estimate",
    "propose_next_pose",
]
