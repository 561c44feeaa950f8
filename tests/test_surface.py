"""The surface contract: every SurfaceModel in the repository passes the same checks.

Like scikit-learn's ``estimator_checks``: the GPIS and the analytic test surfaces run
:func:`heftkit.surface.check_surface_model` and the protocol checks below; updatable models
(the GPIS) also run the update checks.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from heftkit.errors import InvalidValueError, ShapeError
from heftkit.shape import GPIS, GPISConfig
from heftkit.surface import (
    SurfaceModel,
    UpdatableSurface,
    check_prediction,
    check_surface_model,
)
from surfaces import Prediction, SphereSurface, TwoBalls, sample_surface

SPHERE_CENTRE = np.array([0.0, 0.0, 0.0])


def _gpis_on_sphere() -> GPIS:
    pts = sample_surface("sphere", 40, seed=3)
    return GPIS().fit(pts.points_m, pts.normals)


def _gpis_on_box() -> GPIS:
    pts = sample_surface("box", 60, seed=4)
    return GPIS().fit(pts.points_m, pts.normals)


def _gpis_local_on_box() -> GPIS:
    """The thin-plate kernel with its local Wendland term (GPISConfig.kernel, issue 13)."""
    pts = sample_surface("box", 60, seed=4)
    cfg = GPISConfig(kernel="thin_plate_local", local_sigma_m=0.02, local_length_m=0.1)
    return GPIS(cfg).fit(pts.points_m, pts.normals)


MODELS: dict[str, Callable[[], SurfaceModel]] = {
    "gpis_sphere": _gpis_on_sphere,
    "gpis_box": _gpis_on_box,
    "gpis_local_box": _gpis_local_on_box,
    "analytic_sphere": lambda: SphereSurface(SPHERE_CENTRE, 0.15, np.zeros((1, 3))),
    "analytic_two_balls": TwoBalls,
}
#: A point deep inside each model's object (the catalogue sphere has radius 0.25 about
#: (0, 0, 0.25); the catalogue box spans z in [0, 0.3]).
INTERIOR = {
    "gpis_sphere": np.array([0.0, 0.0, 0.25]),
    "gpis_box": np.array([0.0, 0.0, 0.15]),
    "gpis_local_box": np.array([0.0, 0.0, 0.15]),
    "analytic_sphere": SPHERE_CENTRE,
    "analytic_two_balls": np.array([0.15, 0.0, 0.0]),
}
UPDATABLE: dict[str, Callable[[], UpdatableSurface]] = {
    "gpis_sphere": _gpis_on_sphere,
    "gpis_box": _gpis_on_box,
    "gpis_local_box": _gpis_local_on_box,
}


def _probe_points(model: SurfaceModel, n: int, seed: int) -> np.ndarray:
    """``n`` points in the model's domain, off any kink (a ball of 0.35 m about the origin
    intersected with the domain)."""
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-0.35, 0.35, (8 * n, 3))
    pts = pts[np.asarray(model.in_domain(pts), dtype=bool)]
    if isinstance(model, TwoBalls):  # the union's mean has a kink on the mid-plane x = 0
        pts = pts[np.abs(pts[:, 0]) > 0.01]
    return pts[:n]


@pytest.mark.parametrize("name", list(MODELS))
def test_every_model_meets_the_protocol(name: str) -> None:
    model = MODELS[name]()
    assert isinstance(model, SurfaceModel)
    sample = check_surface_model(model, _probe_points(model, 25, seed=0))
    assert sample.mean.shape == (25,)
    assert np.all(sample.var >= 0)


@pytest.mark.parametrize("name", list(MODELS))
def test_models_agree_on_the_sign_convention(name: str) -> None:
    """φ < 0 deep inside the object, > 0 far outside (paper Sec. IV)."""
    model = MODELS[name]()
    inside = INTERIOR[name][None]
    outside = np.array([[0.0, 0.34, 0.0]])
    assert model.predict(inside, return_var=False).mean[0] < -0.05
    assert model.predict(outside, return_var=False).mean[0] > 0


@pytest.mark.parametrize("name", list(UPDATABLE))
def test_updatable_models_interpolate_new_contacts(name: str) -> None:
    model = UPDATABLE[name]()
    assert isinstance(model, UpdatableSurface)
    source = "sphere" if "sphere" in name else "box"
    new = sample_surface(source, 3, seed=99)
    before = model.predict(new.points_m, return_var=True)
    model.add_contacts(new.points_m, new.normals)
    after = model.predict(new.points_m, return_var=True)
    assert np.all(np.abs(after.mean) < 5e-3)
    assert np.all(after.var <= before.var + 1e-12)
    assert np.all(after.var < 1e-3)
    check_surface_model(model, _probe_points(model, 10, seed=1))


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), name=st.sampled_from(list(UPDATABLE)))
def test_free_space_never_raises_the_variance_and_keeps_the_contract(seed: int, name: str) -> None:
    model = UPDATABLE[name]()
    rng = np.random.default_rng(seed)
    direction = rng.standard_normal(3)
    # Just outside the object's circumscribed sphere (sphere radius 0.25; box half-diagonal
    # 0.39 m), so the point is free whatever the direction.
    reach = 0.27 if "sphere" in name else 0.41
    free = (INTERIOR[name] + reach * direction / np.linalg.norm(direction))[None]
    assume(bool(model.in_domain(free)[0]))
    probe = _probe_points(model, 10, seed=seed % 1000)
    before = model.predict(probe, return_var=True).var
    model.add_free(free)
    after = model.predict(probe, return_var=True).var
    assert np.all(after <= before + 1e-10)
    assert model.predict(free, return_var=False).mean[0] > 0
    check_surface_model(model, probe)


class _Broken:
    """A model that breaks one rule at a time."""

    def __init__(self, rule: str) -> None:
        self.rule = rule

    def in_domain(self, q: np.ndarray) -> np.ndarray:
        n = len(np.asarray(q))
        return np.zeros(n, dtype=bool) if self.rule == "domain" else np.ones(n, dtype=bool)

    def predict(
        self, q: np.ndarray, *, return_var: bool = True, return_grad: bool = False
    ) -> Prediction:
        q = np.asarray(q, dtype=float)
        mean = q[:, 0] ** 2 - 0.01
        grad = np.zeros_like(q)
        grad[:, 0] = 2 * q[:, 0] if self.rule != "gradient" else 1.0
        var = np.full(len(q), -1.0 if self.rule == "variance" else 0.1)
        if self.rule == "nan":
            mean = mean.copy()
            mean[0] = np.nan
        if self.rule == "shape":
            var = var[:-1]
        return Prediction(mean, var if return_var else None, grad if return_grad else None)


@pytest.mark.parametrize(
    ("rule", "error", "words"),
    [
        ("gradient", InvalidValueError, "finite differences"),
        ("variance", InvalidValueError, "variance must be >= 0"),
        ("nan", InvalidValueError, "non-finite"),
        ("shape", ShapeError, "expected"),
        ("domain", InvalidValueError, "domain"),
    ],
)
def test_the_conformance_check_catches_each_broken_rule(
    rule: str, error: type[Exception], words: str
) -> None:
    pts = np.random.default_rng(0).uniform(-0.2, 0.2, (6, 3))
    with pytest.raises(error, match=words):
        check_surface_model(_Broken(rule), pts)
    check_surface_model(_Broken("none"), pts)  # the unbroken model passes


def test_an_object_without_the_protocol_is_named() -> None:
    with pytest.raises(ShapeError, match="not a SurfaceModel"):
        check_surface_model(object(), np.zeros((1, 3)))


def test_check_prediction_requires_variance_and_gradient() -> None:
    with pytest.raises(ShapeError, match="variance and a gradient"):
        check_prediction(np.zeros(2), None, np.zeros((2, 3)), 2)
