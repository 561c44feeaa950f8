"""The support planner: particles, statics, heuristics, resampling and the Fig. 8 decision.

One call to :meth:`SupportPlanner.plan` runs paper Sec. V end to end:

1. particles uniform in the workspace box (∩ the GPIS's valid domain), plus optional seeds
   (e.g. the probed contacts, known surface points);
2. at each particle the GPIS mean, variance and gradient; the inward normal ``−∇μ/‖∇μ‖``;
   the support force and both hands' expected wrench norms
   (:func:`~heftkit.planning.support.choose_support_forces`, posterior propagated by
   :func:`~heftkit.planning.uncertainty.payload_hypotheses`);
3. the three heuristics and their combination, low-variance resampling;
4. optionally cross-entropy refinement (:mod:`heftkit.planning.refinement`), with the same
   total number of surface evaluations as the fixed set;
5. the best particle by combined heuristic; the Fig. 8 decision over the elite set.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from heftkit._validation import as_array, as_unit_vectors
from heftkit.errors import InsufficientDataError, InvalidValueError
from heftkit.estimation import PayloadEstimate
from heftkit.planning.config import PlannerConfig
from heftkit.planning.confirmation import ConfirmingTouch, propose_confirming_touch
from heftkit.planning.decision import (
    NextProbe,
    decide,
    next_com_probe,
    next_shape_probe,
)
from heftkit.planning.heuristics import HeuristicValues, combine_heuristics
from heftkit.planning.particles import Workspace, sample_particles
from heftkit.planning.refinement import elite_indices, propose_moves
from heftkit.planning.resampling import low_variance_resample
from heftkit.planning.result import ParticleEvaluation, SupportPlan
from heftkit.planning.statics import gravity_wrench, wrench_norms
from heftkit.planning.support import choose_support_forces
from heftkit.planning.surface import evaluate_surface, inward_normals
from heftkit.planning.uncertainty import PayloadHypotheses, payload_hypotheses
from heftkit.surface import SurfaceModel, SurfaceSample

__all__ = ["SupportPlanner"]

Array = NDArray[np.float64]


class SupportPlanner:
    """Choose where EE2 supports a held object (paper Sec. V, extended; module docstring).

    After :meth:`plan`, ``pool_`` holds every evaluated particle, ``heuristics_`` their
    heuristics and ``best_index_`` the chosen one.
    """

    def __init__(self, config: PlannerConfig | None = None) -> None:
        self.config = config or PlannerConfig()
        self.pool_: ParticleEvaluation | None = None
        self.heuristics_: HeuristicValues | None = None
        self.best_index_: int | None = None

    def evaluate(
        self,
        points_m: Array,
        surface: SurfaceSample,
        hypotheses: PayloadHypotheses,
        gravity_mps2: Array,
        measured: tuple[cKDTree, Array] | None = None,
    ) -> ParticleEvaluation:
        """Normals, support forces and expected norms at particles with known surface values.

        ``measured`` is a KD-tree of seed points with their measured inward normals (k, 3):
        particles within ``normal_check_radius_m`` of a seed are also judged against the
        nearest seed's normal (:func:`~heftkit.planning.support.choose_support_forces`).
        """
        cfg = self.config
        n_in, valid = inward_normals(surface.grad, cfg.min_normal_gradient)
        check = None
        if measured is not None and len(points_m):
            tree, seed_normals = measured
            dist, found = tree.query(points_m, distance_upper_bound=cfg.normal_check_radius_m)
            near = np.isfinite(np.asarray(dist))
            idx = np.asarray(found, dtype=np.intp)
            check = n_in.copy()
            check[near] = seed_normals[idx[near]]
            if cfg.push_along_measured:
                n_in, check = check, n_in
        forces = choose_support_forces(
            points_m,
            n_in,
            hypotheses,
            gravity_mps2,
            force_model=cfg.force_model,
            golden_iterations=cfg.golden_iterations,
            torque_length_m=cfg.torque_length_m,
            check_normals=check,
            refine_iterations=cfg.expectation_refine_iterations,
        )
        return ParticleEvaluation(points_m, surface, n_in, valid, forces)

    def score(
        self, evaluation: ParticleEvaluation, estimate: PayloadEstimate, gravity_norm_mps2: float
    ) -> HeuristicValues:
        """The three heuristics over the set (particles without a normal score 0).

        The weight's standard deviation is ``mass_std_kg · ‖g‖`` for the gravity in use.
        """
        v = evaluation.valid
        if not np.any(v):
            raise InsufficientDataError("no particle has a usable surface normal")
        h = combine_heuristics(
            evaluation.surface.mean[v],
            evaluation.surface.var[v],
            evaluation.forces.norm_ee1[v],
            evaluation.forces.norm_ee2[v],
            estimate.com_cov_m2,
            estimate.mass_std_kg * gravity_norm_mps2,
            self.config.heuristics,
        )
        shape, wrench, combined = (np.zeros(len(v)) for _ in range(3))
        shape[v], wrench[v], combined[v] = h.shape, h.wrench, h.combined
        return HeuristicValues(shape=shape, wrench=wrench, mass=h.mass, combined=combined)

    def step(
        self,
        points_m: Array,
        surface: SurfaceSample,
        hypotheses: PayloadHypotheses,
        estimate: PayloadEstimate,
        gravity_mps2: Array,
        rng: np.random.Generator,
    ) -> tuple[ParticleEvaluation, HeuristicValues, NDArray[np.intp]]:
        """One paper planning step on a fixed set: statics, heuristics, LVS resampling."""
        ev = self.evaluate(points_m, surface, hypotheses, gravity_mps2)
        h = self.score(ev, estimate, float(np.linalg.norm(gravity_mps2)))
        return ev, h, low_variance_resample(h.combined, rng=rng)

    def plan(
        self,
        estimate: PayloadEstimate,
        surface_model: SurfaceModel,
        gravity_mps2: ArrayLike,
        workspace: Workspace,
        seeds_m: ArrayLike | None = None,
        seed_normals: ArrayLike | None = None,
        excluded_m: ArrayLike | None = None,
    ) -> SupportPlan:
        """Plan EE2's support for a held object.

        Parameters
        ----------
        estimate
            COM/weight posterior in the EE1 frame.
        surface_model
            Fitted implicit surface (e.g. a GPIS) in the EE1 frame.
        gravity_mps2
            Gravity vector (3,) in EE1, m/s² (the weight is ``mass_kg · ‖g‖`` along it).
        workspace
            Box of reachable EE2 contact points in EE1.
        seeds_m
            Extra candidate points (k, 3) (e.g. the probed contacts); those inside the
            workspace and domain join the initial set.
        seed_normals
            Measured outward unit normals (k, 3) at the seeds. When given, a seed pushes along
            its measured normal instead of the GPIS gradient there: the gradient is a smoothed
            normal that tilts near edges and thin parts, and a frictionless contact transmits
            only the true normal's share of the push. With seed normals the plan also names
            a :class:`~heftkit.planning.confirmation.ConfirmingTouch` when a support off the
            seeds is predicted to beat them (``confirm_touch``).
        excluded_m
            Targets (e, 3) of earlier confirming touches, not proposed again.
        """
        cfg = self.config
        g = as_array(gravity_mps2, (3,), "gravity_mps2")
        g_norm = float(np.linalg.norm(g))
        if not g_norm > 0:
            raise InvalidValueError("gravity_mps2 must not be the zero vector")
        if estimate.mass_kg <= 0:
            raise InvalidValueError(f"estimated mass must be > 0, got {estimate.mass_kg!r} kg")
        rng = np.random.default_rng(cfg.seed)
        hyp = payload_hypotheses(estimate, cfg.uncertainty, rng)
        ref = cfg.refinement
        n_iter = ref.n_iterations if ref.mode == "cross_entropy" else 0
        n_initial = max(1, cfg.n_particles // (n_iter + 1))
        parts: list[ParticleEvaluation] = []
        measured: tuple[cKDTree, Array] | None = None
        if seeds_m is not None:
            parts, measured = self._seed_part(
                seeds_m, seed_normals, workspace, surface_model, hyp, g
            )
        points, fraction = sample_particles(workspace, n_initial, rng, surface_model)
        surf = evaluate_surface(surface_model, points)
        parts.append(self.evaluate(points, surf, hyp, g, measured))
        pool = ParticleEvaluation.concat(parts)
        n_move = (cfg.n_particles - n_initial) // max(n_iter, 1)
        for it in range(n_iter):
            h = self.score(pool, estimate, g_norm)
            elite = elite_indices(h.combined, ref.elite_fraction, pool.valid)
            new = propose_moves(
                pool.points_m[elite],
                pool.surface.mean[elite],
                pool.surface.grad[elite],
                h.combined[elite],
                n_move,
                ref.initial_scale_m * ref.scale_decay**it,
                rng,
                snap=ref.snap_to_surface,
                max_snap_m=ref.max_snap_m,
                min_gradient=cfg.min_normal_gradient,
            )
            new = self._admissible(workspace.clip(new), workspace, surface_model)
            if len(new):
                surf = evaluate_surface(surface_model, new)
                parts.append(self.evaluate(new, surf, hyp, g, measured))
                pool = ParticleEvaluation.concat(parts)
        h = self.score(pool, estimate, g_norm)
        best = int(np.argmax(h.combined))
        if measured is not None and best >= len(parts[0]) and cfg.seed_snap_m > 0:
            dist, nearest = measured[0].query(pool.points_m[best])
            if float(dist) <= cfg.seed_snap_m and pool.valid[int(nearest)]:
                best = int(nearest)  # the seeds lead the pool, in the tree's order
        self.pool_, self.heuristics_, self.best_index_ = pool, h, best
        initial = float(wrench_norms(gravity_wrench(estimate.mass_kg, estimate.com_m, g)))
        confirm = None
        if measured is not None:
            confirm = propose_confirming_touch(
                pool, len(parts[0]), -measured[1], hyp, g, cfg, initial, excluded_m
            )
        return self._answer(estimate, pool, h, best, fraction, rng, initial, confirm)

    def _seed_part(
        self,
        seeds_m: ArrayLike,
        seed_normals: ArrayLike | None,
        workspace: Workspace,
        model: SurfaceModel,
        hyp: PayloadHypotheses,
        g: Array,
    ) -> tuple[list[ParticleEvaluation], tuple[cKDTree, Array] | None]:
        seeds = as_array(seeds_m, (None, 3), "seeds_m")
        normals = None
        if seed_normals is not None:
            normals = as_unit_vectors(seed_normals, (len(seeds), 3), "seed_normals")
        keep = workspace.contains(seeds)
        if len(seeds):
            keep &= np.asarray(model.in_domain(seeds), dtype=bool)
        seeds = seeds[keep]
        if len(seeds) == 0:
            return [], None
        surface = evaluate_surface(model, seeds)
        if normals is None:
            return [self.evaluate(seeds, surface, hyp, g)], None
        # The measured normal as the gradient of a distance-like φ (unit length).
        surface = SurfaceSample(surface.mean, surface.var, normals[keep])
        return [self.evaluate(seeds, surface, hyp, g)], (cKDTree(seeds), -normals[keep])

    @staticmethod
    def _admissible(points: Array, workspace: Workspace, model: SurfaceModel) -> Array:
        keep = workspace.contains(points)
        if len(points):
            keep &= np.asarray(model.in_domain(points), dtype=bool)
        return points[keep]

    def _answer(
        self,
        estimate: PayloadEstimate,
        pool: ParticleEvaluation,
        h: HeuristicValues,
        best: int,
        fraction: float,
        rng: np.random.Generator,
        initial_norm: float,
        confirm: ConfirmingTouch | None,
    ) -> SupportPlan:
        cfg = self.config
        confidence = float(np.clip(h.combined[best], 0.0, 1.0))
        elite = elite_indices(h.combined, cfg.refinement.elite_fraction, pool.valid)
        counts = np.bincount(
            low_variance_resample(h.combined[elite], rng=rng), minlength=len(elite)
        )
        action, com_fraction = decide(
            confidence, h.shape[elite], h.mass, cfg.decision.h_threshold, counts
        )
        probe: NextProbe | None = None
        if action == "probe_com":
            probe = next_com_probe(estimate.com_m, estimate.com_cov_m2)
        elif action == "probe_shape":
            v = pool.valid
            probe = next_shape_probe(
                pool.points_m[v],
                pool.surface.mean[v],
                pool.surface.var[v],
                pool.inward_normals[v],
                h.wrench[v],
                cfg.decision,
            )
        return SupportPlan(
            support_point_m=pool.points_m[best].copy(),
            support_normal=-pool.inward_normals[best],
            support_force_n=pool.forces.forces_n[best].copy(),
            initial_wrench_norm_ee1=initial_norm,
            predicted_wrench_norm_ee1=float(pool.forces.norm_ee1[best]),
            predicted_wrench_norm_ee2=float(pool.forces.norm_ee2[best]),
            confidence=confidence,
            decision=action,
            next_probe=probe,
            h_shape=float(h.shape[best]),
            h_wrench=float(h.wrench[best]),
            h_mass=float(h.mass),
            com_fraction=com_fraction,
            gpis_mean=float(pool.surface.mean[best]),
            gpis_std=float(np.sqrt(pool.surface.var[best])),
            n_evaluated=len(pool),
            domain_fraction=fraction,
            force_model=cfg.force_model,
            confirm_touch=confirm,
        )
