"""The dwell-level model's block-diagonal evaluation against the dense 6k × 6k formulas."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from heftkit.estimation._dwell_model import _evaluate, orientation_jacobians
from heftkit.estimation._linear_model import design_matrices, spd_inverse, spd_solve


def _dense(psi, X, y, D, G, prior_mean, prior_prec):  # type: ignore[no-untyped-def]
    """The textbook forms with the full V (6k, 6k): log evidence, score, Fisher, p_eff."""
    V = np.diag(D) + sum(p * g for p, g in zip(psi, G, strict=True))
    Vinv = np.linalg.inv(V)
    H = prior_prec + X.T @ Vinv @ X
    theta = spd_solve(H, prior_prec @ prior_mean + X.T @ Vinv @ y)
    r = y - X @ theta
    a = Vinv @ r
    dt = theta - prior_mean
    log_ev = -0.5 * (
        np.linalg.slogdet(V)[1]
        + np.linalg.slogdet(H)[1]
        - np.linalg.slogdet(prior_prec)[1]
        + r @ a
        + dt @ prior_prec @ dt
    )
    Hinv = spd_inverse(H)
    P = Vinv - Vinv @ X @ Hinv @ X.T @ Vinv
    grad = np.array([-0.5 * (np.trace(P @ g) - a @ g @ a) for g in G])
    fisher = np.array([[0.5 * np.trace(P @ ga @ P @ gb) for gb in G] for ga in G])
    p_eff = float(np.trace(Hinv @ X.T @ Vinv @ X))
    return log_ev, theta, grad, fisher, p_eff


def _block_diag(blocks: np.ndarray) -> np.ndarray:
    k = blocks.shape[0]
    out = np.zeros((6 * k, 6 * k))
    for d in range(k):
        out[6 * d : 6 * d + 6, 6 * d : 6 * d + 6] = blocks[d]
    return out


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    k=st.integers(2, 7),
    psi=st.tuples(*[st.floats(0.0, 1e-3)] * 3),
)
def test_block_evaluation_equals_the_dense_one(seed: int, k: int, psi: tuple[float, ...]) -> None:
    rng = np.random.default_rng(seed)
    g = rng.normal(size=(k, 3))
    g *= 9.81 / np.linalg.norm(g, axis=1, keepdims=True)
    X = design_matrices(g, True)
    theta_true = np.r_[5.0, rng.normal(scale=0.3, size=3), rng.normal(size=6)]
    D = rng.uniform(1e-4, 1e-2, size=(k, 6))
    y = np.einsum("kcp,p->kc", X, theta_true) + rng.normal(size=(k, 6)) * np.sqrt(D)
    J = orientation_jacobians(g, np.full(k, 5.0), np.tile(theta_true[1:4], (k, 1)))
    fr = np.r_[np.ones(3), np.zeros(3)]
    G = [
        np.einsum("kij,klj->kil", J, J),
        np.tile(np.diag(fr), (k, 1, 1)),
        np.tile(np.diag(1 - fr), (k, 1, 1)),
    ]
    prior_mean = np.r_[10.0, np.zeros(9)]
    prior_prec = np.diag(1.0 / np.r_[100.0, [5.0] * 3, [5.0] * 3, [0.5] * 3] ** 2)
    ld = float(np.linalg.slogdet(prior_prec)[1])
    p = np.asarray(psi)
    ev = _evaluate(p, X, y, D, G, prior_mean, prior_prec, ld)
    ref = _dense(
        p, X.reshape(6 * k, -1), y.reshape(-1), D.reshape(-1), [_block_diag(b) for b in G],
        prior_mean, prior_prec,
    )  # fmt: skip
    assert ev.log_ev == np.float64(ref[0]) or abs(ev.log_ev - ref[0]) < 1e-9 * abs(ref[0])
    np.testing.assert_allclose(ev.theta, ref[1], rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(ev.grad, ref[2], rtol=1e-7, atol=1e-9 * np.abs(ref[2]).max())
    np.testing.assert_allclose(ev.fisher, ref[3], rtol=1e-7, atol=1e-9 * np.abs(ref[3]).max())
    assert abs(ev.p_eff - ref[4]) < 1e-8 * ref[4]
