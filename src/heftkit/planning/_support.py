"""The support force EE2 applies at each candidate point, and the wrench norms that follow.

Three force models (:attr:`heftkit.planning.ForceConfig.model`):

``"minimax"``
    A frictionless contact transmits only a push along the inward normal ``u``:
    ``f₂ = s u, s ≥ 0``. The magnitude minimises the larger of the two expected norms,
    ``max(E‖w_r¹(s)‖, s)``. ``E‖w_r¹(s)‖`` is a weighted sum of ``‖a − s u‖ + ‖c − s d‖``
    (convex in ``s``) and ``s`` is increasing, so the maximum is convex: a golden-section
    search over ``[0, E‖w_r¹(0)‖]`` (the optimum cannot exceed the norm at ``s = 0``),
    vectorised over all particles at once on per-particle scalar coefficients.
``"internal_free"``
    The minimum-norm load distribution through the grasp-matrix pseudo-inverse: with
    ``G = [I₆, (u, d)]`` mapping EE1's wrench and EE2's push to the object, the solution
    ``G⁺(−w_g¹)`` of ``min ‖w_r¹‖²_M + s²`` (metric ``‖f‖² + ‖τ‖²/L²``) is orthogonal to
    ``null(G)``, the squeeze the two hands could exert on each other, so it holds no internal
    force (Erhart & Hirche, "Internal force analysis and load distribution for cooperative
    multi-robot manipulation", IEEE T-RO 31(5), 2015). Closed form, clipped to ``s ≥ 0``.
``"half_weight"``
    The paper's model: EE2 pushes against gravity with half the (mean) weight.

Expectations over the COM/weight posterior use :class:`PayloadHypotheses`; with the single
mean hypothesis they reduce to the paper's point-estimate statics.

The statics are :mod:`heftkit.planning._statics`'s, not a second model:
:class:`NormalForceProblem` takes EE1's remainder at no push (``−w_g¹``,
:func:`~heftkit.planning._statics.gravity_wrench`) and the wrench of a unit push
(:func:`~heftkit.planning._statics.support_wrench`) and expands the norm of
``w_r¹(s) = −w_g¹ − s w_u`` into scalar coefficients along the push ray.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from heftkit._validation import as_array
from heftkit.planning._config import ForceConfig
from heftkit.planning._statics import check_gravity, gravity_wrench, support_wrench
from heftkit.planning._uncertainty import PayloadHypotheses

__all__ = ["NormalForceProblem", "SupportForces", "best_probed_contact", "choose_support_forces"]

Array = NDArray[np.float64]

#: Golden ratio conjugate (√5 − 1)/2, the bracket's shrink factor per iteration.
_GOLDEN = (np.sqrt(5.0) - 1.0) / 2.0


@dataclass(frozen=True)
class NormalForceProblem:
    """Scalar coefficients of ``‖w_r¹(s)‖`` for a push ``s u`` at each particle.

    For hypothesis ``k`` (mass ``m``, COM ``c``) and particle ``p`` (point ``x``, unit push
    direction ``u``): EE1's remainder without support is ``(a, b) = −w_g¹ = (−m g, −c × m g)``
    and a unit push has the wrench ``(u, d) = (u, x × u)``, so
    ``w_r¹(s) = (a − s u, b − s d)`` and its norm ``‖f‖ + ‖τ‖ / L`` (:func:`wrench_norms
    <heftkit.planning._statics.wrench_norms>`) is
    ``‖w_r¹(s)‖ = √(A0 − 2 s A1 + s²) + √(B0 − 2 s B1 + s² D)`` with the torque terms
    already divided by ``L`` (``b/L``, ``d/L``).
    """

    A0: Array
    """``‖a‖²`` (k,), N²."""
    A1: Array
    """``⟨a, u⟩`` (p, k), N."""
    B0: Array
    """``‖b‖²`` (k,), N²·m²."""
    B1: Array
    """``⟨b, d⟩`` (p, k), N·m²."""
    D: Array
    """``‖d‖²`` (p,), m²."""
    weights: Array
    """Hypothesis weights (k,)."""
    torque_length_m: float = 1.0
    """``L`` of the norm, m (the torque terms are divided by it)."""

    @classmethod
    def build(
        cls,
        points_m: ArrayLike,
        directions: ArrayLike,
        hypotheses: PayloadHypotheses,
        gravity_mps2: ArrayLike,
        torque_length_m: float = 1.0,
    ) -> NormalForceProblem:
        """Coefficients for points (p, 3), unit directions (p, 3), gravity (3,) m/s² in EE1
        and the norm's length ``L`` (m)."""
        x = as_array(points_m, (None, 3), "points_m")
        u = as_array(directions, (len(x), 3), "directions")
        g, _ = check_gravity(gravity_mps2)
        rest = -gravity_wrench(hypotheses.masses_kg, hypotheses.coms_m, g)
        a, b = rest[:, :3], rest[:, 3:] / torque_length_m
        d = support_wrench(x, u)[:, 3:] / torque_length_m
        return cls(
            A0=np.einsum("ki,ki->k", a, a),
            A1=u @ a.T,
            B0=np.einsum("ki,ki->k", b, b),
            B1=d @ b.T,
            D=np.einsum("pi,pi->p", d, d),
            weights=hypotheses.weights,
            torque_length_m=torque_length_m,
        )

    def ee1_parts(self, s: Array) -> tuple[Array, Array]:
        """Expected ``E‖f₁‖`` (p,), N, and ``E‖τ₁‖`` (p,), N·m, of EE1's remainder."""
        sc = s[:, None]
        f2 = np.maximum(sc * (sc - 2.0 * self.A1) + self.A0, 0.0)
        t2 = np.maximum(sc * (sc * self.D[:, None] - 2.0 * self.B1) + self.B0, 0.0)
        force = np.sqrt(f2) @ self.weights
        torque = (np.sqrt(t2) @ self.weights) * self.torque_length_m
        return np.asarray(force, dtype=np.float64), np.asarray(torque, dtype=np.float64)

    def norm_ee1(self, s: Array) -> Array:
        """Expected ``E‖w_r¹(s)‖`` (p,) for push magnitudes ``s`` (p,), N."""
        sc = s[:, None]
        f2 = sc - 2.0 * self.A1
        f2 *= sc
        f2 += self.A0
        t2 = (sc * self.D[:, None]) - 2.0 * self.B1
        t2 *= sc
        t2 += self.B0
        np.maximum(f2, 0.0, out=f2)
        np.maximum(t2, 0.0, out=t2)
        np.sqrt(f2, out=f2)
        np.sqrt(t2, out=t2)
        f2 += t2
        return np.asarray(f2 @ self.weights, dtype=np.float64)

    def robust_norm_ee1(
        self, s: Array, alternative: NormalForceProblem | None = None, share: Array | None = None
    ) -> Array:
        """``E‖w_r¹(s)‖``, or its maximum with the alternative-normal outcome.

        ``alternative`` holds the coefficients for another plausible true normal ``v`` at each
        particle and ``share`` (p,) = ``max(⟨u, v⟩, 0)``: pushing ``s u`` on a frictionless
        surface of normal ``v`` transmits ``s ⟨u, v⟩ v``.
        """
        n1 = self.norm_ee1(s)
        if alternative is None or share is None:
            return n1
        return np.maximum(n1, alternative.norm_ee1(s * share))

    def take(self, rows: NDArray[np.intp]) -> NormalForceProblem:
        """The problem restricted to the particles ``rows``."""
        return NormalForceProblem(
            A0=self.A0,
            A1=self.A1[rows],
            B0=self.B0,
            B1=self.B1[rows],
            D=self.D[rows],
            weights=self.weights,
            torque_length_m=self.torque_length_m,
        )

    def minimax(
        self,
        iterations: int,
        alternative: NormalForceProblem | None = None,
        share: Array | None = None,
        coarse: tuple[NormalForceProblem, NormalForceProblem | None] | None = None,
        window_fraction: float = 0.03,
        refine_iterations: int = 8,
        coarse_iterations: int = 22,
        max_push_n: float = np.inf,
    ) -> Array:
        """Magnitudes (p,) minimising ``max(E‖w_r¹(s)‖, s)`` over ``0 ≤ s ≤ max_push_n``
        (golden section; the cost is convex, so the capped optimum is the clipped one).

        With ``alternative``/``share`` (see :meth:`robust_norm_ee1`) the EE1 norm is the
        worse of the two normal hypotheses, still convex in ``s``.

        With ``coarse`` (the same problem, and its alternative, for the posterior mean only)
        the search runs ``coarse_iterations`` steps on the cheap mean problem (enough to land
        well inside the window), then
        ``refine_iterations`` (0: none, the force is optimal for the mean) on the full
        expectation within ``± window_fraction`` of the
        bracket around that answer; a particle whose refined answer sits on a window edge
        (the optimum may lie outside) is searched again over the whole bracket.
        """
        zero = np.zeros(len(self.D))
        hi = np.minimum(self.robust_norm_ee1(zero, alternative, share), max_push_n)

        def cost(s: Array) -> Array:
            return np.maximum(self.robust_norm_ee1(s, alternative, share), s)

        if coarse is None:
            best = _golden_section(cost, zero, hi, iterations)
        else:
            mean, mean_alt = coarse

            def mean_cost(s: Array) -> Array:
                return np.maximum(mean.robust_norm_ee1(s, mean_alt, share), s)

            mean_hi = np.minimum(mean.robust_norm_ee1(zero, mean_alt, share), max_push_n)
            s1 = _golden_section(mean_cost, zero, mean_hi, coarse_iterations)
            if refine_iterations == 0:
                return np.where(cost(zero) <= cost(s1), 0.0, s1)
            half = window_fraction * hi
            lo2, hi2 = np.maximum(s1 - half, 0.0), np.minimum(s1 + half, hi)
            best = _golden_section(cost, lo2, hi2, refine_iterations)
            tol = 2.0 * _GOLDEN**refine_iterations * (hi2 - lo2)
            edge = ((best - lo2 <= tol) & (lo2 > 0)) | ((hi2 - best <= tol) & (hi2 < hi))
            if np.any(edge):
                rows = np.flatnonzero(edge)
                sub = self.take(rows)
                sub_alt = None if alternative is None else alternative.take(rows)
                sub_share = None if share is None else share[rows]

                def sub_cost(s: Array) -> Array:
                    return np.maximum(sub.robust_norm_ee1(s, sub_alt, sub_share), s)

                best[rows] = _golden_section(sub_cost, zero[rows], hi[rows], iterations)
        # Not pushing at all is exact where it is best (a push would only add load).
        return np.where(cost(zero) <= cost(best), 0.0, best)

    def internal_free(self, torque_length_m: float) -> Array:
        """Minimum-norm magnitudes (p,): ``argmin E[‖f₁‖² + ‖τ₁‖²/L²] + s²``, clipped ≥ 0."""
        # B1 and D already carry 1/L_norm²: rescale them to the metric's L.
        inv_l2 = (self.torque_length_m / torque_length_m) ** 2
        num = self.A1 @ self.weights + inv_l2 * (self.B1 @ self.weights)
        return np.asarray(np.maximum(num / (2.0 + inv_l2 * self.D), 0.0), dtype=np.float64)


@dataclass(frozen=True)
class SupportForces:
    """The chosen support force at every particle and the expected norms it leads to."""

    magnitudes_n: Array
    """Push magnitudes ``s`` (p,), N."""
    forces_n: Array
    """Forces EE2 applies to the object (p, 3) in EE1, N."""
    norm_ee1: Array
    """Expected EE1 wrench norm ``E‖w_r¹‖`` (p,), N + N·m."""
    norm_ee2: Array
    """EE2 wrench norm ``‖f₂‖`` (p,) (a frictionless contact: no torque at EE2), N."""
    within_limits: NDArray[np.bool_]
    """Mask (p,): EE1's expected force and torque stay within its limits (EE2's push is
    capped at its own)."""


def _golden_section(cost: Callable[[Array], Array], lo: Array, hi: Array, iterations: int) -> Array:
    """Vectorised golden-section search: per-row minimisers (p,) of a unimodal ``cost``."""
    lo, hi = lo.copy(), hi.copy()
    c = hi - _GOLDEN * (hi - lo)
    d = lo + _GOLDEN * (hi - lo)
    fc, fd = cost(c), cost(d)
    for _ in range(iterations):
        left = fc < fd
        lo = np.where(left, lo, c)
        hi = np.where(left, d, hi)
        new = np.where(left, hi - _GOLDEN * (hi - lo), lo + _GOLDEN * (hi - lo))
        fnew = cost(new)
        c, d = np.where(left, new, d), np.where(left, c, new)
        fc, fd = np.where(left, fnew, fd), np.where(left, fc, fnew)
    return np.asarray(0.5 * (lo + hi), dtype=np.float64)


def choose_support_forces(
    points_m: ArrayLike,
    inward_normals: ArrayLike,
    hypotheses: PayloadHypotheses,
    gravity_mps2: ArrayLike,
    config: ForceConfig | None = None,
    *,
    check_normals: ArrayLike | None = None,
) -> SupportForces:
    """Choose EE2's force at each particle and evaluate both hands' expected wrench norms.

    Parameters
    ----------
    points_m
        Candidate support points (p, 3) in EE1, m.
    inward_normals
        Unit inward surface normals (p, 3) there (the only direction a frictionless push
        can take).
    hypotheses
        Weighted (mass, COM) posterior hypotheses.
    gravity_mps2
        Gravity vector (3,) in EE1, m/s².
    config
        Force model (module docstring) and its search; default :class:`ForceConfig`.
    check_normals
        Optional second plausible inward normal (p, 3) per particle (e.g. the measured normal
        of the nearest probed contact). The push stays along ``inward_normals``, but the EE1
        norm reported (and, for ``"minimax"``, minimised) is the worse of the outcomes on a
        surface with either normal: a frictionless contact transmits only the true normal's
        share of the push, so a point whose estimated normal disagrees with the measured
        one is judged by the worse case.
    """
    cfg = config or ForceConfig()
    x = as_array(points_m, (None, 3), "points_m")
    u = as_array(inward_normals, (len(x), 3), "inward_normals")
    g, g_norm = check_gravity(gravity_mps2)
    if cfg.model == "half_weight":
        u = np.broadcast_to(-g / g_norm, x.shape).copy()
    length = cfg.norm_length_m
    problem = NormalForceProblem.build(x, u, hypotheses, g, length)
    alternative: NormalForceProblem | None = None
    share: Array | None = None
    v = u
    if check_normals is not None:
        v = as_array(check_normals, (len(x), 3), "check_normals")
        alternative = NormalForceProblem.build(x, v, hypotheses, g, length)
        share = np.maximum(np.einsum("pi,pi->p", u, v), 0.0)
    if cfg.model == "minimax":
        coarse = None
        if len(hypotheses) > 1:
            mean_hyp = PayloadHypotheses(
                np.array([hypotheses.weights @ hypotheses.masses_kg]),
                (hypotheses.weights @ hypotheses.coms_m)[None, :],
                np.ones(1),
            )
            coarse = (
                NormalForceProblem.build(x, u, mean_hyp, g, length),
                None
                if check_normals is None
                else NormalForceProblem.build(x, v, mean_hyp, g, length),
            )
        s = problem.minimax(
            cfg.golden_iterations,
            alternative,
            share,
            coarse,
            refine_iterations=cfg.refine_iterations,
            max_push_n=cfg.ee2.max_force_n,
        )
    elif cfg.model == "internal_free":
        s = problem.internal_free(cfg.torque_length_m)
    else:
        mean_mass = float(hypotheses.weights @ hypotheses.masses_kg)
        s = np.full(len(x), 0.5 * mean_mass * g_norm)
    s = np.minimum(s, cfg.ee2.max_force_n)
    force, torque = problem.ee1_parts(s)
    if alternative is not None and share is not None:
        alt_force, alt_torque = alternative.ee1_parts(s * share)
        force, torque = np.maximum(force, alt_force), np.maximum(torque, alt_torque)
    return SupportForces(
        magnitudes_n=s,
        forces_n=s[:, None] * u,
        norm_ee1=problem.robust_norm_ee1(s, alternative, share),
        norm_ee2=s.copy(),
        within_limits=(force <= cfg.ee1.max_force_n) & (torque <= cfg.ee1.max_torque_nm),
    )


def best_probed_contact(
    contacts_m: ArrayLike,
    outward_normals: ArrayLike,
    hypotheses: PayloadHypotheses,
    gravity_mps2: ArrayLike,
    config: ForceConfig | None = None,
) -> tuple[int, SupportForces]:
    """The simple baseline: the already-probed contact with the smallest larger norm.

    Parameters
    ----------
    contacts_m
        Probed contact points (n, 3) in EE1, m.
    outward_normals
        Their measured outward unit normals (n, 3).
    hypotheses, gravity_mps2, config
        As for :func:`choose_support_forces` (default: the ``"minimax"`` force).

    Returns
    -------
    index, forces
        The best contact's index and the forces/norms at every contact.
    """
    n_out = as_array(outward_normals, (None, 3), "outward_normals")
    unit = n_out / np.linalg.norm(n_out, axis=1, keepdims=True)
    forces = choose_support_forces(contacts_m, -unit, hypotheses, gravity_mps2, config)
    return int(np.argmin(np.maximum(forces.norm_ee1, forces.norm_ee2))), forces
