"""The dwell-level model: what the dwells say about θ, with a random effect per dwell.

Each dwell d contributes its mean wrench ``ȳ_d = Ā_d θ + u_d + ē_d``: ``ē_d`` the averaged
sensor noise (variance from the within-dwell residuals, :mod:`._dwell`) and ``u_d`` the
dwell's own systematic offset, a random effect with two physical sources:

* an orientation error δ_d of the dwell's reported pose (kinematic calibration),
  ``δ_d ~ N(0, s_δ² I₃)``, which moves the gravity vector by ``δ × g`` and so the wrench by
  ``J_d δ_d`` with ``J_d = [−m [g]×; −[h]× [g]×]`` (6 × 3; m, h = m c from θ);
* a bias that wanders from dwell to dwell (slow drift), ``N(0, s_bf² I₃)`` on force and
  ``N(0, s_bτ² I₃)`` on torque.

So ``Cov(ȳ_d) = V_d = s_δ² J_d J_dᵀ + diag(s_bf² I₃, s_bτ² I₃) + N_d``. The three variance
components ψ = (s_δ², s_bf², s_bτ²) maximise the evidence (the marginal likelihood with θ
integrated over its Gaussian prior; with a weak prior this is REML, Patterson & Thompson,
Biometrika 1971), found by Fisher scoring (Harville, JASA 1977) projected onto ψ ≥ 0. Given
ψ, θ's posterior is the exact generalised least squares one. With no systematic error the
evidence peaks at ψ = 0 and the fit is the ordinary one.

The variance components are estimated from few dwells, so the posterior of θ is inflated
by the Student-t factor of the dwell-level residual degrees of freedom, in proportion to
the share of θ's variance that the random effect carries.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray
from scipy import special

from heftkit.estimation._linear_model import spd_inverse, spd_solve

__all__ = [
    "DwellFit",
    "fit_dwell_model",
    "orientation_jacobians",
    "payload_columns",
    "student_t_inflation",
    "with_payload_blocks",
]

#: Two-sided probability mass inside ±3σ of a Gaussian: the coverage the reported
#: covariance is made to have for a 1-D quantity when ψ is estimated from few dwells.
THREE_SIGMA_MASS = 0.9973002039367398
#: Fisher-scoring iterations on ψ and step halvings per iteration.
MAX_SCORING_ITERATIONS = 30
MAX_HALVINGS = 6
#: Relative change of the evidence at which scoring stops.
EVIDENCE_TOLERANCE = 1e-9


class DwellFit(NamedTuple):
    """The dwell-level posterior of θ and the variance components."""

    theta: NDArray[np.float64]
    """Posterior mean of θ (p,)."""
    cov: NDArray[np.float64]
    """Posterior covariance of θ (p, p), with the small-sample inflation."""
    information: NDArray[np.float64]
    """Posterior information of θ (p, p), prior included, without the inflation."""
    psi: NDArray[np.float64]
    """Variance components (3,): s_δ² (rad²), s_bf² (N²), s_bτ² (N²·m²)."""
    log_evidence: float
    """Log marginal likelihood of the dwell means at ψ."""
    chi2_noise: float
    """χ² of the dwell means against noise alone (ψ = 0)."""
    dof: float
    """Residual degrees of freedom of the dwell means, ``6k − p_eff``."""
    residual_z: NDArray[np.float64]
    """Dwell-mean residuals over their noise-only std (k, 6) at ψ = 0."""


def _skew(v: NDArray[np.float64]) -> NDArray[np.float64]:
    """[v]× for each row of v (k, 3) → (k, 3, 3)."""
    out = np.zeros((*v.shape[:-1], 3, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


def orientation_jacobians(
    g_sensor: NDArray[np.float64], mass_kg: NDArray[np.float64], h_kg_m: NDArray[np.float64]
) -> NDArray[np.float64]:
    """``J_d`` (k, 6, 3): the wrench's change per rad of orientation error of each dwell.

    Parameters
    ----------
    g_sensor
        Gravity in the sensor frame of each dwell (k, 3), m/s².
    mass_kg, h_kg_m
        The payload each dwell holds: mass (k,) and mass × COM (k, 3).
    """
    G = _skew(g_sensor)
    J = np.empty((g_sensor.shape[0], 6, 3))
    J[:, 0:3] = -mass_kg[:, None, None] * G
    J[:, 3:6] = -np.einsum("kij,kjl->kil", _skew(h_kg_m), G)
    return J


#: Parameters of one payload in θ: mass and mass × COM (the bias is the sensor's, shared).
PAYLOAD_PARAMS = 4


def with_payload_blocks(
    A: NDArray[np.float64],
    prior_mean: NDArray[np.float64],
    prior_prec: NDArray[np.float64],
    payload_of_dwell: NDArray[np.int64],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Design (k, 6, p + 4(b − 1)) and prior of a model with b payloads sharing one bias.

    Dwells of payload 0 use θ's own columns 0–3; payload j ≥ 1 its own four columns
    appended after θ, with the same prior as payload 0.
    """
    k, _, p = A.shape
    b = int(payload_of_dwell.max()) + 1
    q = p + PAYLOAD_PARAMS * (b - 1)
    X = np.zeros((k, 6, q))
    X[:, :, :p] = A
    mean = np.concatenate([prior_mean] + [prior_mean[:PAYLOAD_PARAMS]] * (b - 1))
    prec = np.zeros((q, q))
    prec[:p, :p] = prior_prec
    for j in range(1, b):
        cols = slice(p + PAYLOAD_PARAMS * (j - 1), p + PAYLOAD_PARAMS * j)
        prec[cols, cols] = prior_prec[:PAYLOAD_PARAMS, :PAYLOAD_PARAMS]
        sel = payload_of_dwell == j
        X[sel, :, cols] = A[sel, :, :PAYLOAD_PARAMS]
        X[sel, :, :PAYLOAD_PARAMS] = 0.0
    return X, mean, prec


def payload_columns(p: int, block: int) -> slice:
    """Columns of payload ``block``'s (m, h) in a :func:`with_payload_blocks` θ."""
    if block == 0:
        return slice(0, PAYLOAD_PARAMS)
    return slice(p + PAYLOAD_PARAMS * (block - 1), p + PAYLOAD_PARAMS * block)


class _Eval(NamedTuple):
    log_ev: float
    theta: NDArray[np.float64]
    H: NDArray[np.float64]
    grad: NDArray[np.float64]
    fisher: NDArray[np.float64]
    r: NDArray[np.float64]
    p_eff: float


def _evaluate(
    psi: NDArray[np.float64],
    X: NDArray[np.float64],
    y: NDArray[np.float64],
    D: NDArray[np.float64],
    G: list[NDArray[np.float64]],
    prior_mean: NDArray[np.float64],
    prior_prec: NDArray[np.float64],
    logdet_prior: float,
) -> _Eval:
    """Evidence, posterior, score and Fisher information of ψ at one ψ.

    The dwells are independent given θ, so ``V = diag(D) + Σ ψ_j G_j`` is block diagonal
    (one 6 × 6 block per dwell): X (k, 6, q), y and D (k, 6) and each G_j (k, 6, 6) are
    kept per dwell, and the traces of ``P = V⁻¹ − V⁻¹X H⁻¹ XᵀV⁻¹`` are expanded so that
    nothing of size 6k × 6k is formed (the cost is linear in the number of dwells).
    """
    V = D[:, :, None] * np.eye(6)[None] + sum(p * g for p, g in zip(psi, G, strict=True))
    L = np.linalg.cholesky(V)
    Linv = np.linalg.inv(L)
    Vinv = np.einsum("kji,kjl->kil", Linv, Linv)
    VX = Vinv @ X
    H = prior_prec + np.einsum("kip,kiq->pq", X, VX)
    theta = spd_solve(H, prior_prec @ prior_mean + np.einsum("kip,ki->p", VX, y))
    r = y - X @ theta
    a = np.einsum("kij,kj->ki", Vinv, r)
    dt = theta - prior_mean
    _, logdet_H = np.linalg.slogdet(H)
    log_ev = -0.5 * (
        2.0 * float(np.log(np.diagonal(L, axis1=1, axis2=2)).sum())
        + logdet_H
        - logdet_prior
        + float(np.sum(r * a))
        + float(dt @ prior_prec @ dt)
    )
    Hinv = spd_inverse(H)
    # tr(P G) = Σ_d tr(V_d⁻¹ G_d) − tr(H⁻¹ N),  N = Σ_d U_dᵀ G_d U_d,  U = V⁻¹X;
    # tr(P Ga P Gb) = Σ_d tr(V_d⁻¹ Ga V_d⁻¹ Gb) − 2 tr(H⁻¹ Σ_d U_dᵀ Ga V_d⁻¹ Gb U_d)
    #                 + tr(H⁻¹ Na H⁻¹ Nb).
    BG = [Vinv @ g for g in G]
    N = [np.einsum("kip,kij,kjq->pq", VX, g, VX) for g in G]
    HN = [Hinv @ nj for nj in N]
    grad = np.array(
        [
            -0.5
            * (
                float(np.einsum("kii->", bg))
                - float(np.trace(hn))
                - float(np.einsum("ki,kij,kj->", a, g, a))
            )
            for bg, hn, g in zip(BG, HN, G, strict=True)
        ]
    )
    nG = len(G)
    fisher = np.empty((nG, nG))
    for i in range(nG):
        for j in range(i, nG):
            t1 = float(np.einsum("kij,kji->", BG[i], BG[j]))
            M = np.einsum("kip,kij,kjq->pq", VX, G[i] @ BG[j], VX)
            t2 = float(np.sum(Hinv * M.T))
            t4 = float(np.sum(HN[i] * HN[j].T))
            fisher[i, j] = fisher[j, i] = 0.5 * (t1 - 2.0 * t2 + t4)
    p_eff = float(np.sum(VX * (X @ Hinv)))
    return _Eval(log_ev, theta, H, grad, fisher, r.reshape(-1), p_eff)


def student_t_inflation(dof: float) -> float:
    """Variance factor that gives a Student-t quantity with ``dof`` degrees of freedom the
    Gaussian's 3σ coverage: ``(t_ν(q) / z(q))²`` at ``q = (1 + THREE_SIGMA_MASS)/2``."""
    q = 0.5 * (1.0 + THREE_SIGMA_MASS)
    return float((special.stdtrit(max(dof, 1.0), q) / special.ndtri(q)) ** 2)


def fit_dwell_model(
    A: NDArray[np.float64],
    y: NDArray[np.float64],
    noise_var: NDArray[np.float64],
    prior_mean: NDArray[np.float64],
    prior_prec: NDArray[np.float64],
    *,
    random_effect: bool = True,
    payload_of_dwell: NDArray[np.int64] | None = None,
) -> DwellFit:
    """Posterior of θ from the dwell means, with the per-dwell random effect.

    Parameters
    ----------
    A
        Mean design matrix of each dwell (k, 6, p).
    y
        Mean wrench of each dwell (k, 6), N and N·m.
    noise_var
        Noise variance of each dwell mean (k, 6).
    prior_mean, prior_prec
        Gaussian prior of θ (p,), (p, p).
    random_effect
        Estimate ψ (True) or fix it at 0 (the dwells agree up to noise).
    payload_of_dwell
        Which payload each dwell holds (k,), 0..b−1, for a model of a payload change
        (:func:`with_payload_blocks`); None: one payload. θ then has p + 4(b − 1) entries.
    """
    k, _, p0 = A.shape
    blocks = np.zeros(k, dtype=np.int64) if payload_of_dwell is None else payload_of_dwell
    g_sensor = A[:, 0:3, 0].copy()
    if payload_of_dwell is not None and int(blocks.max()) > 0:
        A, prior_mean, prior_prec = with_payload_blocks(A, prior_mean, prior_prec, blocks)
    X = A
    ys = y
    D = noise_var
    force_rows = np.r_[np.ones(3), np.zeros(3)]
    G_bias = [
        np.broadcast_to(np.diag(force_rows), (k, 6, 6)).copy(),
        np.broadcast_to(np.diag(1.0 - force_rows), (k, 6, 6)).copy(),
    ]
    _, logdet_prior = np.linalg.slogdet(prior_prec)

    def components(theta: NDArray[np.float64]) -> list[NDArray[np.float64]]:
        payload = np.stack([theta[payload_columns(p0, int(b))] for b in blocks])
        J = orientation_jacobians(g_sensor, payload[:, 0], payload[:, 1:4])
        return [np.einsum("kij,klj->kil", J, J), *G_bias]

    args = (X, ys, D)
    zero = np.zeros(3)
    base = _evaluate(zero, *args, components(prior_mean), prior_mean, prior_prec, logdet_prior)
    base = _evaluate(zero, *args, components(base.theta), prior_mean, prior_prec, logdet_prior)
    D_flat = D.reshape(6 * k)
    chi2_noise = float(np.sum(base.r**2 / D_flat))
    dof = max(6.0 * k - base.p_eff, 0.0)
    residual_z = (base.r / np.sqrt(D_flat)).reshape(k, 6)
    psi, best = zero, base
    if random_effect and dof > 1.0:
        G = components(base.theta)
        for _it in range(MAX_SCORING_ITERATIONS):
            step = np.linalg.lstsq(best.fisher + 1e-300 * np.eye(3), best.grad, rcond=None)[0]
            improved = False
            for _h in range(MAX_HALVINGS):
                cand = np.maximum(psi + step, 0.0)
                try:
                    ev = _evaluate(cand, *args, G, prior_mean, prior_prec, logdet_prior)
                except np.linalg.LinAlgError:  # ψ so large that V lost definiteness
                    step = 0.5 * step
                    continue
                if ev.log_ev >= best.log_ev:
                    improved = True
                    break
                step = 0.5 * step
            if not improved:
                break
            gain = ev.log_ev - best.log_ev
            psi, best = cand, ev
            G_next = components(best.theta)
            try:
                best = _evaluate(psi, *args, G_next, prior_mean, prior_prec, logdet_prior)
                G = G_next
            except np.linalg.LinAlgError:
                break
            if gain <= EVIDENCE_TOLERANCE * max(abs(best.log_ev), 1.0):
                break
    cov = spd_inverse(best.H)
    if np.any(psi > 0):
        # Share of the payload parameters' variance carried by the random effect, 0 (none)
        # to 1 (all), averaged over mass and mass × COM (variance ratios, which stay
        # accurate where the information matrices are ill-conditioned).
        var_base = np.diag(spd_inverse(base.H))[:PAYLOAD_PARAMS]
        share = 1.0 - float(np.mean(np.minimum(var_base / np.diag(cov)[:PAYLOAD_PARAMS], 1.0)))
        dof_re = max(dof - float(np.count_nonzero(psi > 0)) + 1.0, 1.0)
        cov = cov * (1.0 + share * (student_t_inflation(dof_re) - 1.0))
    return DwellFit(best.theta, cov, best.H, psi, best.log_ev, chi2_noise, dof, residual_z)
