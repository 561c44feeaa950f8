"""Payload estimation from wrist F/T: mass, centre of mass and sensor bias (paper §III).

* :class:`JointPayloadEstimator` — the default: Bayesian regression of mass, COM and bias
  with the sample selection and robustness a real log needs (batch ``fit`` and online
  ``update``).
* :class:`PaperPayloadEstimator` — the paper's own models (:class:`HeteroscedasticCOMEstimator`
  for the COM, :class:`NormalGammaWeightEstimator` for the weight);
  :class:`LeastSquaresPayloadEstimator` is the plain baseline.
* :func:`propose_from_estimate` — the next wrist pose by expected information gain;
  :func:`cramer_rao_bound` — the best any estimator can do on a given schedule.
* :class:`GravityFrame` — gravity as any world vector (orientations re-expressed so the
  estimators' −z model holds); :class:`ToolModel`, :func:`subtract_tool`,
  :func:`com_in_frame` — the hand's own mass taken out, the payload in a hand frame.

Every estimator reads the same way: ``fit`` (and ``update``) return the estimator, whose
``estimate_`` is a :class:`PayloadEstimate`; reading it before any data raises
:class:`~heftkit.errors.NotFittedError`. Every public name has this one import path; the
implementation modules (``heftkit.estimation._payload`` …) are private.
"""

from heftkit.estimation._baselines import LeastSquaresPayloadEstimator, PaperPayloadEstimator
from heftkit.estimation._bounds import cramer_rao_bound
from heftkit.estimation._com import HeteroscedasticCOMEstimator
from heftkit.estimation._config import (
    HeteroscedasticCOMConfig,
    NormalGammaConfig,
    PayloadConfig,
    PayloadPrior,
    PlausibilityConfig,
    QuasiStaticConfig,
    RobustConfig,
)
from heftkit.estimation._gravity import GravityFrame
from heftkit.estimation._next_pose import NextPoseConfig, PoseProposal, propose_from_estimate
from heftkit.estimation._payload import JointPayloadEstimator
from heftkit.estimation._result import (
    EVENT_KINDS,
    STANDARD_GRAVITY_MPS2,
    EstimateEvent,
    FitDiagnostics,
    PayloadEstimate,
)
from heftkit.estimation._samples import WrenchSamples
from heftkit.estimation._tool import ToolModel, com_in_frame, subtract_tool
from heftkit.estimation._weight import NormalGammaWeightEstimator

__all__ = [
    "EVENT_KINDS",
    "STANDARD_GRAVITY_MPS2",
    "EstimateEvent",
    "FitDiagnostics",
    "GravityFrame",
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
    "PlausibilityConfig",
    "PoseProposal",
    "QuasiStaticConfig",
    "RobustConfig",
    "ToolModel",
    "WrenchSamples",
    "com_in_frame",
    "cramer_rao_bound",
    "propose_from_estimate",
    "subtract_tool",
]
