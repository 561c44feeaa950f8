"""Support-force choice: minimax against brute force, the internal-force-free split, baselines."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from heftkit.errors import ConfigError, InvalidValueError
from heftkit.planning import ForceConfig
from heftkit.planning._statics import (
    gravity_wrench,
    remainder_wrench_ee1,
    support_wrench,
    wrench_norms,
)
from heftkit.planning._support import (
    NormalForceProblem,
    best_probed_contact,
    choose_support_forces,
)
from heftkit.planning._uncertainty import PayloadHypotheses

G = np.array([0.0, 0.0, -9.81])


def _mean_only(mass: float, com: np.ndarray) -> PayloadHypotheses:
    return PayloadHypotheses(np.array([mass]), np.asarray(com, float)[None], np.ones(1))


def _ee1_norm(mass: float, com: np.ndarray, x: np.ndarray, f: np.ndarray) -> float:
    w = remainder_wrench_ee1(gravity_wrench(mass, com, G), support_wrench(x[None], f[None]))
    return float(wrench_norms(w)[0])


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    mass=st.floats(0.5, 30.0),
)
def test_minimax_matches_brute_force(seed: int, mass: float) -> None:
    rng = np.random.default_rng(seed)
    com = rng.uniform(-0.5, 0.5, 3)
    x = rng.uniform(-0.8, 0.8, (5, 3))
    n = rng.normal(size=(5, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    # The paper's norm ‖f‖ + ‖τ‖, as the brute force below computes it.
    paper = ForceConfig(model="minimax", wrench_norm="paper")
    out = choose_support_forces(x, n, _mean_only(mass, com), G, paper)
    assert np.all(out.magnitudes_n >= 0)
    for p in range(5):
        grid = np.linspace(0.0, 2.5 * mass * 9.81, 4001)
        w_n = np.r_[n[p], np.cross(x[p], n[p])]
        rem = -gravity_wrench(mass, com, G)[None, :] - grid[:, None] * w_n[None, :]
        best = float(np.min(np.maximum(wrench_norms(rem), grid)))
        got = max(out.norm_ee1[p], out.norm_ee2[p])
        assert got <= best + 1e-6 * mass * 9.81 + 1e-9
        assert got >= best - (grid[1] - grid[0]) * 3.0
        # The reported norms are the statics of the reported force.
        assert out.norm_ee1[p] == pytest.approx(
            _ee1_norm(mass, com, x[p], out.forces_n[p]), rel=1e-9, abs=1e-9
        )
        assert out.norm_ee2[p] == pytest.approx(np.linalg.norm(out.forces_n[p]))


def test_minimax_under_the_com_on_a_flat_bottom() -> None:
    # Support straight under the COM pushing up: the best split equalises the hands.
    mass, com = 10.0, np.array([0.0, 0.0, 0.3])
    out = choose_support_forces(
        com[None] + [[0, 0, -0.2]], [[0.0, 0.0, 1.0]], _mean_only(mass, com), G
    )
    # N1(s) = (W − s) + |τ| with τ = 0 on that line; N2 = s: equal at s = W/2.
    assert out.magnitudes_n[0] == pytest.approx(0.5 * mass * 9.81, rel=1e-6)
    assert out.norm_ee1[0] == pytest.approx(out.norm_ee2[0], rel=1e-6)


def test_pushing_down_is_never_chosen() -> None:
    mass, com = 10.0, np.array([0.0, 0.0, 0.3])
    # A point on top whose inward normal points down (along gravity): pushing only adds load.
    out = choose_support_forces([[0.0, 0.0, 0.6]], [[0.0, 0.0, -1.0]], _mean_only(mass, com), G)
    assert out.magnitudes_n[0] == pytest.approx(0.0, abs=1e-6)
    assert out.norm_ee1[0] == pytest.approx(wrench_norms(gravity_wrench(mass, com, G)), rel=1e-6)


def test_internal_free_is_the_weighted_pseudo_inverse() -> None:
    rng = np.random.default_rng(7)
    mass, com = 7.0, np.array([0.2, -0.1, 0.3])
    L = 0.5
    for _ in range(5):
        x = rng.uniform(-0.5, 0.5, 3)
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        out = choose_support_forces(
            x[None],
            n[None],
            _mean_only(mass, com),
            G,
            ForceConfig(model="internal_free", torque_length_m=L),
        )
        # Grasp matrix G = [I6, (n, x × n)] in scaled coordinates (f, τ/L): the minimum-norm
        # solution G⁺ (−w_g) of y + s M w_n = −M w_g with y = M w_r¹.
        M = np.diag([1, 1, 1, 1 / L, 1 / L, 1 / L])
        Gm = np.hstack([np.eye(6), (M @ np.r_[n, np.cross(x, n)])[:, None]])
        sol = np.linalg.pinv(Gm) @ (M @ -gravity_wrench(mass, com, G))
        s_ref = max(sol[6], 0.0)
        assert out.magnitudes_n[0] == pytest.approx(s_ref, rel=1e-9, abs=1e-9)
        if sol[6] > 0:
            # No internal force: orthogonal to the null space (−(n, x×n), 1) in the metric.
            w1 = sol[:6]
            null = np.r_[-(M @ np.r_[n, np.cross(x, n)]), 1.0]
            assert np.dot(np.r_[w1, sol[6]], null) == pytest.approx(0.0, abs=1e-9)


def test_half_weight_pushes_against_gravity() -> None:
    mass, com = 6.0, np.array([0.1, 0.0, 0.2])
    out = choose_support_forces(
        [[0.3, 0.0, 0.0]],
        [[1.0, 0.0, 0.0]],
        _mean_only(mass, com),
        G,
        ForceConfig(model="half_weight"),
    )
    np.testing.assert_allclose(out.forces_n[0], -0.5 * mass * G)
    assert out.norm_ee2[0] == pytest.approx(0.5 * mass * 9.81)


def test_expected_norm_is_weighted_mean_over_hypotheses() -> None:
    rng = np.random.default_rng(8)
    hyp = PayloadHypotheses(
        np.array([9.0, 10.0, 11.0]), rng.normal(0, 0.1, (3, 3)), np.array([0.25, 0.5, 0.25])
    )
    x, n = rng.normal(size=(4, 3)), rng.normal(size=(4, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    prob = NormalForceProblem.build(x, n, hyp, G)
    s = rng.uniform(0, 50, 4)
    expected = prob.norm_ee1(s)
    for p in range(4):
        per = [_ee1_norm(hyp.masses_kg[k], hyp.coms_m[k], x[p], s[p] * n[p]) for k in range(3)]
        assert expected[p] == pytest.approx(float(np.dot(hyp.weights, per)), rel=1e-10)


def test_best_probed_contact_is_the_argmin() -> None:
    mass, com = 10.0, np.array([0.0, 0.0, 0.3])
    contacts = np.array([[0.0, 0.0, 0.6], [0.0, 0.1, 0.1], [0.0, 0.0, 0.5]])
    normals = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [0.0, 0.0, -1.0]])  # outward
    idx, forces = best_probed_contact(contacts, normals, _mean_only(mass, com), G)
    larger = np.maximum(forces.norm_ee1, forces.norm_ee2)
    assert idx == int(np.argmin(larger))
    assert idx == 2  # the underside, beyond the COM from EE1


def test_bad_arguments() -> None:
    hyp = _mean_only(1.0, np.zeros(3))
    with pytest.raises(ConfigError, match="minimax"):
        ForceConfig(model="magic")  # type: ignore[arg-type]
    with pytest.raises(InvalidValueError):
        choose_support_forces([[0, 0, 1.0]], [[0, 0, 1.0]], hyp, [0.0, 0.0, 0.0])


def test_expectation_refinement_beats_the_mean_force() -> None:
    rng = np.random.default_rng(11)
    x = rng.uniform(-0.5, 0.5, (400, 3))
    n = rng.normal(size=(400, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    hyp = PayloadHypotheses(
        np.array([9.0, 10.0, 11.0]),
        np.array([[0.0, 0.0, 0.25], [0.05, 0.0, 0.3], [0.0, -0.05, 0.35]]),
        np.array([0.25, 0.5, 0.25]),
    )
    mean_force = choose_support_forces(x, n, hyp, G, ForceConfig(refine_iterations=0))
    refined = choose_support_forces(x, n, hyp, G, ForceConfig(refine_iterations=8))
    lm = np.maximum(mean_force.norm_ee1, mean_force.norm_ee2)
    lr = np.maximum(refined.norm_ee1, refined.norm_ee2)
    assert np.all(lr <= lm + 1e-6 * lm)
    assert np.mean(lr < lm - 1e-9 * lm) > 0.1  # the expectation's optimum differs
    # Against a dense grid on the expectation the refined answer is within 0.5 %.
    prob = NormalForceProblem.build(x, n, hyp, G, ForceConfig().norm_length_m)
    grid = np.linspace(0.0, 1.0, 2001)
    hi = prob.norm_ee1(np.zeros(len(x)))
    best = np.min([np.maximum(prob.norm_ee1(t * hi), t * hi) for t in grid], axis=0)
    assert np.all(lr <= best * 1.005 + 1e-9)
