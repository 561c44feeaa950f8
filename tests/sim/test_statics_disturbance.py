"""The statics robot's disturbances (wobble after a turn, kicks) and injected slips."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from heftkit.sim.logs import KickConfig
from heftkit.sim.statics import SlipInjection, StaticsConfig
from heftkit.sim.statics.disturbance import Disturbances
from heftkit.sim.statics.slip import injected_slip
from heftkit.spatial import Transform

_IDENTITY = Rotation.identity()


def _loads(d: Disturbances, t: np.ndarray, com: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n = len(t)
    slips = Rotation.from_rotvec(np.zeros((n, 3)))
    return d.loads(t, np.tile(com, (n, 1)), _IDENTITY, slips, Transform(_IDENTITY), 100.0)


def test_no_turn_and_no_kicks_add_nothing() -> None:
    d = Disturbances(StaticsConfig(), np.zeros(3), np.random.default_rng(0))
    f, tau = _loads(d, np.linspace(0.0, 5.0, 50), np.array([0.3, 0.0, 0.1]))
    assert d.kick_times_s.size == 0
    assert not f.any() and not tau.any()


def test_the_wobble_after_a_turn_decays_along_its_direction_with_its_moment() -> None:
    cfg = StaticsConfig()
    d = Disturbances(cfg, np.zeros(3), np.random.default_rng(0))
    direction = np.array([0.0, 1.0, 0.0])
    d.start_wobble(2.0, direction)
    t = np.array([1.0, 2.0 + 0.25 / cfg.settle_hz, 2.0 + 10 * cfg.settle_tau_s])
    com = np.array([0.3, 0.0, 0.1])
    f, tau = _loads(d, t, com)
    assert not f[0].any()  # before the turn ended
    peak = cfg.settle_share * 100.0 * np.exp(-0.25 / cfg.settle_hz / cfg.settle_tau_s)
    np.testing.assert_allclose(f[1], peak * direction, rtol=1e-12)
    np.testing.assert_allclose(tau, np.cross(com, f), atol=1e-12)
    assert np.linalg.norm(f[2]) < 1e-3 * np.linalg.norm(f[1])


def test_kicks_are_drawn_sorted_inside_their_window_and_push_near_the_com() -> None:
    cfg = StaticsConfig(kicks=KickConfig(n_kicks=4), kick_window_s=12.0)
    d = Disturbances(cfg, np.array([0.1, 0.0, 0.2]), np.random.default_rng(3))
    t0 = d.kick_times_s
    assert len(t0) == 4 and np.all(np.diff(t0) >= 0)
    assert np.all((t0 >= 1.0) & (t0 <= 12.0))
    t = t0[:1] + 0.5 * cfg.kicks.duration_s  # the first kick at its peak
    f, _ = _loads(d, t, np.zeros(3))
    lo, hi = cfg.kicks.force_range_n
    assert lo - 1e-9 <= np.linalg.norm(f[0]) <= hi * 2  # later kicks may overlap


@settings(max_examples=50, deadline=None)
@given(
    com=st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3),
    g=st.lists(st.floats(-10.0, 10.0), min_size=3, max_size=3),
)
def test_an_injected_slip_without_an_axis_swings_the_com_toward_gravity(
    com: list[float], g: list[float]
) -> None:
    c, gv = np.array(com), np.array(g)
    if np.linalg.norm(gv) < 1.0:
        gv = np.array([0.0, 0.0, -9.81])
    inj = SlipInjection(t_s=1.0, angle_rad=0.1, rate_rad_s=0.5)
    slip = injected_slip(inj, 2.0, c, gv)
    assert slip.t_s == 2.0 and slip.cause == "injected"
    assert abs(np.linalg.norm(slip.axis_ee1) - 1.0) < 1e-12
    assert abs(slip.axis_ee1 @ gv) < 1e-9 * np.linalg.norm(gv)  # horizontal
    lever = np.cross(c, gv)
    if np.linalg.norm(lever) > 1e-6:
        # A small turn about the axis moves the COM along gravity (it gives, not lifts).
        moved = Rotation.from_rotvec(1e-4 * slip.axis_ee1).apply(c) - c
        assert moved @ gv > 0


def test_an_injected_slip_keeps_its_configured_axis() -> None:
    inj = SlipInjection(t_s=0.0, axis_ee1=(0.0, 0.0, 2.0))
    slip = injected_slip(inj, 0.5, np.array([0.2, 0.0, 0.0]), np.array([0.0, 0.0, -9.81]))
    np.testing.assert_allclose(slip.axis_ee1, [0.0, 0.0, 1.0])
    assert slip.angle_rad == inj.angle_rad and slip.rate_rad_s == inj.rate_rad_s
