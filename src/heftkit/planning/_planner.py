"""The support planner: particles, statics, heuristics, resampling and the Fig. 8 decision.

One call to :meth:`SupportPlanner.plan` runs paper Sec. V end to end:

1. particles uniform in the workspace box (∩ the GPIS's valid domain), plus optional seeds
   (e.g. the probed contacts, known surface points);
2. at each particle the GPIS mean, variance and gradient; the inward normal ``−∇μ/‖∇μ‖``;
   the support force and both hands' expected wrench norms
   (:func:`~heftkit.planning._support.choose_support_forces`, posterior propagated by
   :func:`~heftkit.planning._uncertainty.payload_hypotheses`);
3. the three heuristics and their combination, low-variance resampling;
4. optionally cross-entropy refinement (:mod:`heftkit.planning._refinement`), with the same
   total number of surface evaluations as the fixed set;
5. the best particle by combined heuristic; the Fig. 8 decision over the elite set.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from heftkit._validation import as_array, as_unit_vectors
from heftkit.errors import InsufficientDataError
from heftkit.estimation import PayloadEstimate
from heftkit.planning._config import PlannerConfig
from heftkit.planning._confirmation import ConfirmingTouch, propose_confirming_touch
from heftkit.planning._decision import (
    NextProbe,
    decide,
    next_com_probe,
    next_shape_probe,
)
from heftkit.planning._heuristics import HeuristicValues, combine_heuristics
from heftkit.planning._particles import Workspace, sample_particles
from heftkit.planning._plausibility import check_estimate, check_grasp_on_surface
from heftkit.planning._pool import ParticleEvaluation, ParticleOrigin
from heftkit.planning._refinement import elite_indices, propose_moves
from heftkit.planning._resampling import low_variance_resample
from heftkit.planning._result import SupportPlan
from heftkit.planning._statics import check_gravity, gravity_wrench, wrench_norms
from heftkit.planning._support import choose_support_forces
from heftkit.planning._surface import evaluate_surface, inward_normals
from heftkit.planning._uncertainty import PayloadHypotheses, payload_hypotheses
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
        origin: ParticleOrigin = ParticleOrigin.SAMPLED,
    ) -> ParticleEvaluation:
        """Normals, support forces and expected norms at particles with known surface values.

        ``measured`` is a KD-tree of seed points with their measured inward normals (k, 3):
        particles within ``normal_check_radius_m`` of a seed are also judged against the
        nearest seed's normal (:func:`~heftkit.planning._support.choose_support_forces`).
        ``origin`` is recorded for every particle of the set.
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
            points_m, n_in, hypotheses, gravity_mps2, cfg.force, check_normals=check
        )
        tags = np.full(len(points_m), origin, dtype=np.int8)
        return ParticleEvaluation(points_m, surface, n_in, valid, forces, tags)

    def score(self, evaluation: ParticleEvaluation, estimate: PayloadEstimate) -> HeuristicValues:
        """The three heuristics over the set.

        Particles without a normal, and those whose support would leave EE1 beyond its force
        or torque limit, score 0. ``h_m`` reads the mass's relative std ``σ_m / m``.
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
            estimate.mass_std_kg / estimate.mass_kg,
            self.config.heuristics,
        )
        shape, wrench, combined = (np.zeros(len(v)) for _ in range(3))
        shape[v], wrench[v], combined[v] = h.shape, h.wrench, h.combined
        combined[~evaluation.forces.within_limits] = 0.0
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
        h = self.score(ev, estimate)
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
            a :class:`~heftkit.planning.ConfirmingTouch` when a support off the
            seeds is predicted to beat them (``confirm_touch``).
        excluded_m
            Targets (e, 3) of earlier confirming touches, not proposed again.

        Raises
        ------
        PlausibilityError
            If ``‖g‖`` is not within ``gravity_rel_tolerance`` of the estimate's gravity, the
            estimate puts more on EE1 than its limits allow, or the surface does not pass near
            EE1's origin (:mod:`heftkit.planning._plausibility`).
        """
        cfg = self.config
        g, _ = check_gravity(gravity_mps2, estimate.gravity_mps2, cfg.gravity_rel_tolerance)
        check_estimate(estimate, g, cfg.force.ee1)
        check_grasp_on_surface(surface_model, cfg.decision.max_grasp_offset_m)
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
            h = self.score(pool, estimate)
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
                parts.append(self.evaluate(new, surf, hyp, g, measured, ParticleOrigin.REFINED))
                pool = ParticleEvaluation.concat(parts)
        h = self.score(pool, estimate)
        best = self._commit_to_contact(
            pool, h, self._snap_to_contact(pool, int(np.argmax(h.combined)), measured)
        )
        self.pool_, self.heuristics_, self.best_index_ = pool, h, best
        initial = float(
            wrench_norms(
                gravity_wrench(estimate.mass_kg, estimate.com_m, g), cfg.force.norm_length_m
            )
        )
        confirm = propose_confirming_touch(
            pool,
            hyp,
            g,
            initial,
            config=cfg.confirmation,
            force_config=cfg.force,
            excluded_m=excluded_m,
        )
        answer = self._answer(
            estimate=estimate,
            pool=pool,
            heuristics=h,
            best=best,
            domain_fraction=fraction,
            rng=rng,
            initial_norm=initial,
            confirm=confirm,
        )
        # What it was planned under, so a controller can check it against its own state.
        return replace(
            answer,
            gravity_ee1_mps2=g.copy(),
            mass_kg=float(estimate.mass_kg),
            com_m=np.asarray(estimate.com_m, dtype=np.float64).copy(),
            standoff_m=cfg.confirmation.approach_m,
        )

    @staticmethod
    def _commit_to_contact(pool: ParticleEvaluation, h: HeuristicValues, best: int) -> int:
        """EE2 commits only to measured surface: an off-contact best gives way to the best
        probed contact (the better off-contact support is what ``confirm_touch`` names);
        without any probed contact ``best`` stays, and the plan does not grasp."""
        contact = pool.is_from(ParticleOrigin.PROBED_CONTACT) & pool.valid
        if contact[best] or not np.any(contact):
            return best
        rows = np.flatnonzero(contact)
        return int(rows[np.argmax(h.combined[rows])])

    def _snap_to_contact(
        self, pool: ParticleEvaluation, best: int, measured: tuple[cKDTree, Array] | None
    ) -> int:
        """``best``, or the probed contact within ``seed_snap_m`` of it (its point and normal
        are measured, the particle's interpolated)."""
        contact = pool.is_from(ParticleOrigin.PROBED_CONTACT)
        if measured is None or contact[best] or not self.config.seed_snap_m > 0:
            return best
        dist, nearest = measured[0].query(pool.points_m[best])
        row = int(np.flatnonzero(contact)[int(nearest)])  # the tree holds the contacts in order
        if float(dist) <= self.config.seed_snap_m and pool.valid[row]:
            return row
        return best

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
            return [self.evaluate(seeds, surface, hyp, g, origin=ParticleOrigin.SEED)], None
        # The measured normal as the gradient of a distance-like φ (unit length).
        surface = SurfaceSample(surface.mean, surface.var, normals[keep])
        part = self.evaluate(seeds, surface, hyp, g, origin=ParticleOrigin.PROBED_CONTACT)
        return [part], (cKDTree(seeds), -normals[keep])

    @staticmethod
    def _admissible(points: Array, workspace: Workspace, model: SurfaceModel) -> Array:
        keep = workspace.contains(points)
        if len(points):
            keep &= np.asarray(model.in_domain(points), dtype=bool)
        return points[keep]

    def _answer(
        self,
        *,
        estimate: PayloadEstimate,
        pool: ParticleEvaluation,
        heuristics: HeuristicValues,
        best: int,
        domain_fraction: float,
        rng: np.random.Generator,
        initial_norm: float,
        confirm: ConfirmingTouch | None,
    ) -> SupportPlan:
        """The plan of the chosen particle ``best`` and the Fig. 8 decision over the elites."""
        cfg = self.config
        h = heuristics
        confidence = float(np.clip(h.combined[best], 0.0, 1.0))
        elite = elite_indices(h.combined, cfg.refinement.elite_fraction, pool.valid)
        counts = np.bincount(
            low_variance_resample(h.combined[elite], rng=rng), minlength=len(elite)
        )
        action, com_fraction = decide(
            confidence, h.shape[elite], h.mass, cfg.decision.h_threshold, counts
        )
        reason = self._reason(pool, best, action, confidence)
        if action == "grasp" and not pool.is_from(ParticleOrigin.PROBED_CONTACT)[best]:
            action = "probe_shape"  # EE2 pushes only on measured surface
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
        point = pool.points_m[best].copy()
        normal = -pool.inward_normals[best]
        force = pool.forces.forces_n[best].copy()
        grasp = action == "grasp"
        return SupportPlan(
            support_point_m=point if grasp else None,
            support_normal=normal if grasp else None,
            support_force_n=force if grasp else None,
            candidate_point_m=point,
            candidate_normal=normal,
            candidate_force_n=force,
            decision_reason=reason,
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
            domain_fraction=domain_fraction,
            force_model=cfg.force.model,
            wrench_norm=cfg.force.wrench_norm,
            norm_length_m=cfg.force.norm_length_m,
            confirm_touch=confirm,
        )

    def _reason(self, pool: ParticleEvaluation, best: int, action: str, confidence: float) -> str:
        """Why the plan decided as it did, in words a user can act on."""
        th = self.config.decision.h_threshold
        if action != "grasp" and not np.any(pool.forces.within_limits & pool.valid):
            return (
                "no candidate support keeps EE1 within its force and torque limits "
                "(ForceConfig.ee1): EE1 keeps the load"
            )
        if action == "grasp" and not pool.is_from(ParticleOrigin.PROBED_CONTACT)[best]:
            return (
                "no probed contact with a measured normal to commit to: EE2 pushes only on "
                "measured surface, so the shape is probed first"
            )
        if action == "grasp":
            return f"confidence {confidence:.3f} >= h_threshold {th:g} at a probed contact"
        weaker = "COM/weight" if action == "probe_com" else "shape"
        return (
            f"confidence {confidence:.3f} < h_threshold {th:g}; the {weaker} is the weaker "
            "knowledge over the elite set"
        )
