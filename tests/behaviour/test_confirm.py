"""The confirming-touch loop on a real GPIS and a simulated probe."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
import trimesh
from numpy.typing import NDArray

from heftkit.behaviour import (
    ConfirmedPlan,
    Touch,
    Toucher,
    plan_with_confirmation,
)
from heftkit.estimation import PayloadEstimate
from heftkit.planning import PlannerConfig, SupportPlanner, Workspace
from heftkit.shape import GPIS, GPISConfig
from heftkit.sim.objects import get_object
from heftkit.sim.probe import ProbeConfig, ProbeResult, probe_object
from heftkit.sim.touch import MeshToucher
from heftkit.spatial import Transform
from heftkit.surface import UpdatableSurface

G = np.array([0.0, 0.0, -9.81])


class Missing:
    """A toucher that never meets anything (records its calls)."""

    def __init__(self) -> None:
        self.calls: list[tuple[NDArray[np.float64], NDArray[np.float64]]] = []

    def touch(
        self, start_m: NDArray[np.float64], direction: NDArray[np.float64], max_distance_m: float
    ) -> Touch | None:
        self.calls.append((start_m.copy(), direction.copy()))
        return None


class FarAway:
    """A toucher that reports a contact far outside the GPIS domain."""

    def touch(
        self, start_m: NDArray[np.float64], direction: NDArray[np.float64], max_distance_m: float
    ) -> Touch | None:
        return Touch(start_m + np.array([5.0, 0.0, 0.0]), direction * -1.0)


@dataclass(frozen=True)
class Setting:
    probe: ProbeResult
    mesh: trimesh.Trimesh
    est: PayloadEstimate

    def gp(self) -> GPIS:
        p = self.probe
        return GPIS(GPISConfig()).fit(p.contacts_m, p.normals, free_m=p.free_m)

    @property
    def workspace(self) -> Workspace:
        return Workspace.around(self.probe.contacts_m, 0.25)


@pytest.fixture(scope="module")
def setting() -> Setting:
    obj = get_object("l_bracket")
    T = Transform(translation_m=-obj.grasp_point_m)
    probe = probe_object(obj, ProbeConfig(n_contacts=12), seed=0, T_frame_object=T)
    mesh = obj.mesh.copy()
    mesh.apply_transform(T.as_matrix())
    est = PayloadEstimate(
        mass_kg=obj.mass_kg,
        mass_std_kg=0.05,
        com_m=T.apply(obj.com_m),
        com_cov_m2=np.eye(3) * 0.005**2,
    )
    return Setting(probe, mesh, est)


PLANNER = SupportPlanner(PlannerConfig(n_particles=4000))


def _loop(s: Setting, toucher: Toucher, gp: GPIS | None = None) -> ConfirmedPlan:
    surface = s.gp() if gp is None else gp
    p = s.probe
    return plan_with_confirmation(
        PLANNER, s.est, surface, G, s.workspace, p.contacts_m, p.normals, toucher
    )


def test_loop_confirms_on_the_true_surface_and_never_gets_worse(setting: Setting) -> None:
    probe, mesh = setting.probe, setting.mesh
    gp = setting.gp()
    assert isinstance(gp, UpdatableSurface)
    n_before = len(gp.contacts_m_)
    first = PLANNER.plan(
        setting.est,
        setting.gp(),
        G,
        setting.workspace,
        seeds_m=probe.contacts_m,
        seed_normals=probe.normals,
    )
    out = _loop(setting, MeshToucher(mesh), gp)
    assert first.confirm_touch is not None  # 12 touches leave room for a better support
    assert 1 <= len(out.touches) <= PLANNER.config.confirmation.max_touches
    assert out.n_confirmed >= 1
    k = len(probe.contacts_m)
    assert len(out.contacts_m) == k + out.n_confirmed == len(out.normals)
    for r in out.touches:
        assert r.target.predicted_larger_norm < r.target.best_contact_larger_norm
        if r.touch is not None:
            _, dist, _ = trimesh.proximity.closest_point(mesh, r.touch.point_m[None])
            assert dist[0] < 1e-6  # a real surface point
    # Targets are not repeated.
    targets = np.array([r.target.point_m for r in out.touches])
    if len(targets) > 1:
        gaps = np.linalg.norm(targets[:, None] - targets[None], axis=-1)[
            np.triu_indices(len(targets), 1)
        ]
        assert np.all(gaps > PLANNER.config.confirmation.exclusion_radius_m)
    assert len(gp.contacts_m_) > n_before
    # The confirmed contacts are real: the final plan's predicted larger norm is no worse
    # than the single-shot plan's best probed contact.
    best_first = first.confirm_touch.best_contact_larger_norm
    final = max(out.plan.predicted_wrench_norm_ee1, out.plan.predicted_wrench_norm_ee2)
    assert final <= best_first + 1e-9


def test_misses_add_free_space_and_stop_at_the_budget(setting: Setting) -> None:
    miss = Missing()
    out = _loop(setting, miss)
    assert len(miss.calls) == len(out.touches) <= PLANNER.config.confirmation.max_touches
    assert out.n_confirmed == 0
    assert len(out.contacts_m) == len(setting.probe.contacts_m)
    for (start, u), r in zip(miss.calls, out.touches, strict=True):
        np.testing.assert_allclose(start, r.target.point_m - 0.05 * r.target.direction)
        np.testing.assert_allclose(u, r.target.direction)


def test_a_contact_outside_the_model_domain_is_kept_but_not_modelled(setting: Setting) -> None:
    out = _loop(setting, FarAway())
    assert out.touches and all(not r.in_model for r in out.touches)
    assert out.n_confirmed == len(out.touches)
    assert len(out.contacts_m) == len(setting.probe.contacts_m) + len(out.touches)
    # The far contacts cannot be chosen (outside the workspace and domain).
    far = out.contacts_m[-len(out.touches) :]
    assert np.min(np.linalg.norm(far - out.plan.candidate_point_m, axis=1)) > 1.0


class Colliding:
    """A toucher whose every start lies inside the object (issue 9 §5)."""

    def touch(
        self, start_m: NDArray[np.float64], direction: NDArray[np.float64], max_distance_m: float
    ) -> Touch | None:
        from heftkit.errors import CollisionError

        raise CollisionError("guarded move starts inside the object")


def test_a_start_inside_records_no_free_space_and_no_contact(setting: Setting) -> None:
    from unittest import mock

    gp = setting.gp()
    with (
        mock.patch.object(gp, "add_free", wraps=gp.add_free) as add_free,
        mock.patch.object(gp, "add_contacts", wraps=gp.add_contacts) as add_contacts,
    ):
        out = _loop(setting, Colliding(), gp)
    assert 1 <= len(out.touches) <= PLANNER.config.confirmation.max_touches
    assert all(r.collided and r.touch is None and not r.in_model for r in out.touches)
    assert out.n_confirmed == 0
    assert add_free.call_count == 0 and add_contacts.call_count == 0
