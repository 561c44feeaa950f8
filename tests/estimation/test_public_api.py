"""The public interface of heftkit.estimation: a small, documented set, one import path each."""

from __future__ import annotations

import pkgutil

import heftkit.estimation as estimation

#: The documented public names (docs/architecture.md, estimation section).
PUBLIC = {
    # estimators
    "JointPayloadEstimator",
    "PaperPayloadEstimator",
    "LeastSquaresPayloadEstimator",
    "HeteroscedasticCOMEstimator",
    "NormalGammaWeightEstimator",
    # their configuration
    "PayloadConfig",
    "PayloadPrior",
    "QuasiStaticConfig",
    "RobustConfig",
    "PlausibilityConfig",
    "HeteroscedasticCOMConfig",
    "NormalGammaConfig",
    # input and result
    "WrenchSamples",
    "PayloadEstimate",
    "FitDiagnostics",
    "EstimateEvent",
    "EVENT_KINDS",
    "STANDARD_GRAVITY_MPS2",
    # where to look next, and the best possible
    "NextPoseConfig",
    "PoseProposal",
    "propose_from_estimate",
    "cramer_rao_bound",
    # recordings of real setups: gravity vector, the hand's own mass, report frame
    "GravityFrame",
    "ToolModel",
    "subtract_tool",
    "com_in_frame",
}


def test_all_is_exactly_the_documented_set() -> None:
    assert len(estimation.__all__) == len(set(estimation.__all__))
    assert set(estimation.__all__) == PUBLIC


def test_every_public_name_resolves() -> None:
    for name in estimation.__all__:
        obj = getattr(estimation, name)
        assert obj is not None, name
        module = getattr(obj, "__module__", None)
        if module is not None and module != "builtins":
            assert module.startswith("heftkit.estimation._"), (name, module)


def test_implementation_modules_are_private() -> None:
    """No public submodule, so ``from heftkit.estimation import X`` is the only path."""
    names = [m.name for m in pkgutil.iter_modules(estimation.__path__)]
    assert names and all(n.startswith("_") for n in names), names
