"""Configuration of the support planner: frozen dataclasses, a docstring (unit, default) per field.

Every constant the planning algorithms use lives here; the algorithms hold no magic numbers.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, get_args

from heftkit._validation import check_positive_fields
from heftkit.errors import ConfigError

__all__ = [
    "FORCE_MODELS",
    "REFINEMENTS",
    "UNCERTAINTY_MODES",
    "WRENCH_REFERENCES",
    "ConfirmationConfig",
    "DecisionConfig",
    "ForceConfig",
    "ForceModel",
    "HeuristicConfig",
    "PlannerConfig",
    "RefinementConfig",
    "RefinementMode",
    "UncertaintyConfig",
    "UncertaintyMode",
    "WrenchNorm",
    "WrenchReference",
]

ForceModel = Literal["minimax", "internal_free", "half_weight"]
#: Valid values of :attr:`ForceConfig.model`.
FORCE_MODELS: tuple[str, ...] = get_args(ForceModel)

WrenchNorm = Literal["limits", "paper"]
#: Valid values of :attr:`ForceConfig.wrench_norm`.
WRENCH_NORMS: tuple[str, ...] = get_args(WrenchNorm)

WrenchReference = Literal["max", "ee2"]
#: Valid values of :attr:`HeuristicConfig.wrench_reference`.
WRENCH_REFERENCES: tuple[str, ...] = get_args(WrenchReference)

UncertaintyMode = Literal["unscented", "samples", "none"]
#: Valid values of :attr:`UncertaintyConfig.mode`.
UNCERTAINTY_MODES: tuple[str, ...] = get_args(UncertaintyMode)

RefinementMode = Literal["none", "cross_entropy"]
#: Valid values of :attr:`RefinementConfig.mode`.
REFINEMENTS: tuple[str, ...] = get_args(RefinementMode)


def _choice(obj: object, name: str, allowed: tuple[str, ...]) -> None:
    value = getattr(obj, name)
    if value not in allowed:
        raise ConfigError(f"{type(obj).__name__}.{name} must be one of {allowed}, got {value!r}")


def _int_at_least(obj: object, name: str, low: int) -> None:
    value = getattr(obj, name)
    if not isinstance(value, int) or isinstance(value, bool) or value < low:
        raise ConfigError(f"{type(obj).__name__}.{name} must be an integer >= {low}, got {value!r}")


def _unit_interval(obj: object, name: str, *, open_low: bool = False) -> None:
    value = float(getattr(obj, name))
    ok = (0.0 < value <= 1.0) if open_low else (0.0 <= value <= 1.0)
    if not ok:
        bound = "(0, 1]" if open_low else "[0, 1]"
        raise ConfigError(f"{type(obj).__name__}.{name} must lie in {bound}, got {value!r}")


@dataclass(frozen=True)
class HeuristicConfig:
    """Constants (C1, C2) of the paper's three heuristics (Section V A–C), each positive."""

    shape_c1: float = 40000.0
    """C1 of ``h_shape`` on the squared GPIS mean ``μ(x)²``, 1/m² (μ read as a signed distance
    near the surface). Default 40 000: ``μ = 5 mm`` scores e^{-1}."""
    shape_c2: float = 110000.0
    """C2 of ``h_shape`` on the GPIS predictive variance ``σ(x)²`` in the GPIS's units
    (m² for a distance-like implicit function). Default 110 000: ``σ = 3 mm`` scores e^{-1}
    (tuned on bench_planning: looser values pick points on thin parts whose estimated normal
    is wrong)."""
    wrench_c1: float = 4.0
    """C1 of ``h_we`` on the squared imbalance ``(1 − ‖w_r¹‖/‖w_r²‖)²`` (dimensionless).
    Default 4: a 50 % imbalance scores e^{-1}."""
    wrench_c2: float = 25.0
    """C2 of ``h_we`` on ``(1 − ‖w‖/‖w‖_min)²`` (dimensionless): how fast the score falls as the
    norm exceeds the smallest over the set. Default 25: 20 % above the minimum scores e^{-1}."""
    wrench_reference: WrenchReference = "max"
    """Which norm the minimisation term of ``h_we`` compares with its set minimum: ``"ee2"`` is
    the paper's ``‖w_r²‖``; ``"max"`` (default) the larger of the two hands' norms. With the
    frictionless-contact EE2 wrench (see :mod:`heftkit.planning._statics`) ``‖w_r²‖`` is the
    pushing force itself, whose minimum (0, not helping at all) is no goal."""
    mass_c1: float = 100.0
    """C1 of ``h_m`` on the trace of the COM covariance ``Tr Λ``, 1/m². Default 100: a 3 cm
    standard deviation on every axis scores e^{-0.27}."""
    mass_c2: float = 20.0
    """C2 of ``h_m`` on the weight's **relative** standard deviation ``σ_m / m``
    (dimensionless, so the confidence does not depend on the payload's size). Default 20:
    1 % scores e^{-0.2} ≈ 0.82 (what 0.1 kg on a 10 kg payload scored before)."""

    def __post_init__(self) -> None:
        check_positive_fields(
            self, "shape_c1", "shape_c2", "wrench_c1", "wrench_c2", "mass_c1", "mass_c2"
        )
        _choice(self, "wrench_reference", WRENCH_REFERENCES)


@dataclass(frozen=True)
class UncertaintyConfig:
    """How the COM and weight posteriors are propagated into expected wrench norms."""

    mode: UncertaintyMode = "unscented"
    """``"unscented"`` (default): 2·4+1 sigma points of (COM, mass); ``"samples"``: Monte
    Carlo draws; ``"none"``: the posterior mean only (the paper)."""
    kappa: float = 1.0
    """Unscented-transform spread κ ≥ 0 (Julier & Uhlmann 1997); κ ≥ 0 keeps every weight
    non-negative, so an expected norm stays convex in the force magnitude. Default 1."""
    n_samples: int = 64
    """Monte Carlo draws when ``mode == "samples"``. Default 64."""

    def __post_init__(self) -> None:
        _choice(self, "mode", UNCERTAINTY_MODES)
        check_positive_fields(self, "kappa", allow_zero=True)
        _int_at_least(self, "n_samples", 1)


@dataclass(frozen=True)
class RefinementConfig:
    """The dynamic particle set (the paper's future work): cross-entropy refinement."""

    mode: RefinementMode = "cross_entropy"
    """``"cross_entropy"`` (default) or ``"none"`` (the paper's fixed set)."""
    n_iterations: int = 6
    """Refinement iterations after the initial set; the particle budget is split evenly over
    the initial set and these iterations, so the GPIS evaluations equal a fixed set's."""
    elite_fraction: float = 0.05
    """Fraction of the evaluated particles kept as elites each iteration, (0, 1]."""
    initial_scale_m: float = 0.05
    """Standard deviation of the Gaussian moves around elites in the first iteration, m."""
    scale_decay: float = 0.6
    """Factor the move scale shrinks by each iteration, (0, 1]."""
    snap_to_surface: bool = True
    """Move each new particle onto the GPIS mean surface with one Newton step
    ``x ← x − μ ∇μ / ‖∇μ‖²`` before it is evaluated."""
    max_snap_m: float = 0.05
    """Largest accepted Newton snap, m; longer steps are shortened to this length."""

    def __post_init__(self) -> None:
        _choice(self, "mode", REFINEMENTS)
        _int_at_least(self, "n_iterations", 1)
        _unit_interval(self, "elite_fraction", open_low=True)
        _unit_interval(self, "scale_decay", open_low=True)
        check_positive_fields(self, "initial_scale_m", "max_snap_m")


@dataclass(frozen=True)
class DecisionConfig:
    """The Fig. 8 decision and the choice of the next probe."""

    h_threshold: float = 0.85
    """``h_th``: grasp only when the best combined heuristic (in [0, 1]) reaches this."""
    surface_band_m: float = 0.01
    """A particle counts as "on the mean surface" for the next shape probe when ``|μ|`` is at
    most this, m."""
    probe_wrench_quantile: float = 0.5
    """The next shape probe is the most uncertain on-surface particle among those whose
    ``h_we`` reaches this quantile of the on-surface particles' ``h_we`` (probe where a good
    support could be), [0, 1]; 0 means the most uncertain anywhere on the mean surface."""
    max_grasp_offset_m: float = 0.35
    """EE1 holds the object, so its origin lies on the surface: the plan is refused
    (:class:`~heftkit.errors.PlausibilityError`) when the origin is outside the surface
    model's domain or ``|μ(0)|`` exceeds this, m. A coarse check against contacts given in
    a far-off frame, not a calibration check: far from every contact a GPIS's mean is an
    extrapolation, not a distance. On bench_planning's 96 correct cases ``|μ(0)|`` reached
    0.10 m with 30 contacts and 0.31 m with 10 (none within 15 cm of the hand), so the
    earlier 0.15 refused 8 of them. Contacts given in the object's own frame whose origin
    lies on its surface pass this check; the confirming touch (EE2 commits only to
    measured surface) is what protects the robot then. Default 0.35."""

    def __post_init__(self) -> None:
        _unit_interval(self, "h_threshold")
        _unit_interval(self, "probe_wrench_quantile")
        check_positive_fields(self, "surface_band_m", "max_grasp_offset_m")


@dataclass(frozen=True)
class ConfirmationConfig:
    """Confirming touches: try a support off the probed contacts before EE2 commits.

    The GPIS variance cannot tell a face that ends a centimetre past a touch from one that
    continues (measured, docs/benchmarks-planning.md), so a support off the touches is only
    trusted once a touch has confirmed it (:mod:`heftkit.planning._confirmation`).
    """

    margin: float = 0.01
    """A touch is proposed only when the candidate's expected larger wrench norm beats the
    best probed contact's by this fraction of the initial EE1 norm (dimensionless). Default
    0.01."""
    max_surface_offset_m: float = 0.005
    """Particles count as candidates only when ``|μ|`` is at most this (on the mean surface),
    m. Default 5 mm."""
    min_seed_distance_m: float = 0.003
    """Particles nearer than this to a probed contact are that contact, not a new candidate,
    m. Default 3 mm."""
    local_radius_m: float = 0.01
    """Curvature-following candidates: the step along the surface from a probed contact at
    the largest tilt (smaller tilts step proportionally less), m. On a convex part the
    outward normal turns towards the direction of travel, so a contact whose normal is
    tilted from the ideal push has a better support a short step away. Default 1 cm."""
    local_tilts_deg: tuple[float, ...] = (15.0, 30.0, 45.0, 60.0)
    """Tilts of the hypothesised normal from the contact's measured normal, degrees in
    (0, 90)."""
    local_azimuths: int = 12
    """Tilt directions around each contact's normal. Default 12 (30° apart)."""
    exclusion_radius_m: float = 0.005
    """Candidates within this distance of an earlier confirming touch's target are not
    proposed again, m. Default 5 mm."""
    approach_m: float = 0.05
    """A confirming touch starts this far outside the candidate along the push and searches
    twice as far (the EE2 approach), m. Default 5 cm."""
    max_touches: int = 3
    """Largest number of confirming touches one planning loop spends. Default 3."""

    def __post_init__(self) -> None:
        check_positive_fields(
            self,
            "max_surface_offset_m",
            "min_seed_distance_m",
            "local_radius_m",
            "exclusion_radius_m",
            "approach_m",
        )
        check_positive_fields(self, "margin", allow_zero=True)
        _int_at_least(self, "local_azimuths", 1)
        _int_at_least(self, "max_touches", 0)
        tilts = tuple(float(t) for t in self.local_tilts_deg)
        if not tilts or any(not 0.0 < t < 90.0 for t in tilts):
            raise ConfigError(
                f"ConfirmationConfig.local_tilts_deg must be non-empty, each in (0, 90), "
                f"got {self.local_tilts_deg!r}"
            )


@dataclass(frozen=True)
class HandLimits:
    """What one hand (its wrist sensor and arm) may carry: a force and a torque limit.

    The defaults are placeholders sized for the paper's objects on a RoboSimian-class limb
    (the 25 kg chair held 0.36 m from its COM needs 245 N and 89 N·m at EE1); set them from
    the robot (a driver reports them; they are never to be assumed).
    """

    max_force_n: float = 400.0
    """Largest force magnitude, N. Default 400."""
    max_torque_nm: float = 120.0
    """Largest torque magnitude about the hand's origin, N·m. Default 120."""

    def __post_init__(self) -> None:
        check_positive_fields(self, "max_force_n", "max_torque_nm")

    @property
    def torque_length_m(self) -> float:
        """``max_torque_nm / max_force_n``, m: the lever at which a force and a torque use the
        same share of the hand's capacity."""
        return self.max_torque_nm / self.max_force_n


@dataclass(frozen=True)
class ForceConfig:
    """How EE2's support force is chosen at a candidate point (:mod:`heftkit.planning._support`).

    The one home of the force-model settings: the planner's particles and the confirming
    touch's candidates are both evaluated with it.
    """

    model: ForceModel = "minimax"
    """Support force: ``"minimax"`` (default) along the estimated inward normal with the
    magnitude minimising the larger expected wrench norm; ``"internal_free"`` the minimum-norm
    (no internal force) split via the grasp-matrix pseudo-inverse; ``"half_weight"`` the paper's
    half of the weight, pushing against gravity."""
    torque_length_m: float = 1.0
    """Length turning torque into force in the ``"internal_free"`` metric ‖f‖² + ‖τ‖²/L², m.
    Default 1."""
    golden_iterations: int = 30
    """Golden-section iterations of the ``"minimax"`` force search; the bracket (at most the
    initial EE1 norm) shrinks 0.618× each, so 30 leave ~5e-7 of it. Default 30."""
    refine_iterations: int = 8
    """Golden-section steps of the ``"minimax"`` force on the full posterior expectation after
    the search on the posterior mean, in a ±3 % window; 0 keeps the mean's optimal force
    (faster; the reported norms are expectations either way). Default 8."""
    wrench_norm: WrenchNorm = "limits"
    """How a wrench ``(f, τ)`` becomes one number, ``‖f‖ + ‖τ‖ / L``: ``"limits"`` (default)
    takes ``L = ee1.max_torque_nm / ee1.max_force_n``, so the norm is EE1's share of its
    capacity (in newtons of its force limit) and does not change with the units or the
    lever; ``"paper"`` is the paper's ``‖f‖ + ‖τ‖`` (``L = 1 m``: N and N·m added, so the
    split depends on the units and on where EE1's origin is)."""
    ee1: HandLimits = field(default_factory=HandLimits)
    """The holding hand's limits: an estimate it could not be holding alone is refused, and a
    support leaving it above either limit is not chosen."""
    ee2: HandLimits = field(default_factory=HandLimits)
    """The supporting hand's limits: its push is capped at ``max_force_n`` (a frictionless
    point push carries no torque about the contact, so ``max_torque_nm`` does not bind)."""

    def __post_init__(self) -> None:
        _choice(self, "model", FORCE_MODELS)
        _choice(self, "wrench_norm", WRENCH_NORMS)
        for name in ("ee1", "ee2"):
            if not isinstance(getattr(self, name), HandLimits):
                raise ConfigError(f"ForceConfig.{name} must be a HandLimits")
        check_positive_fields(self, "torque_length_m")
        _int_at_least(self, "golden_iterations", 1)
        _int_at_least(self, "refine_iterations", 0)

    @property
    def norm_length_m(self) -> float:
        """``L`` of the wrench norm ``‖f‖ + ‖τ‖ / L`` (:attr:`wrench_norm`), m."""
        return self.ee1.torque_length_m if self.wrench_norm == "limits" else 1.0


@dataclass(frozen=True)
class PlannerConfig:
    """Everything the :class:`~heftkit.planning.SupportPlanner` needs."""

    n_particles: int = 10000
    """Particle budget: GPIS evaluations of one plan (the fixed set's size). Default 10 000."""
    normal_check_radius_m: float = 0.05
    """A particle within this distance of a seed with a measured normal (a probed contact) is
    also judged as if the true normal were that measured one (the worse outcome counts), m."""
    push_along_measured: bool = True
    """Within ``normal_check_radius_m`` of a seed, push along the seed's measured normal and
    check against the GPIS normal (True, default), or the other way round (False)."""
    seed_snap_m: float = 0.003
    """A best particle this close to a seed with a measured normal (a probed contact) is
    answered by that seed: its point and normal are measured, the particle's interpolated
    (a few mm can cross an edge or a facet), m. 0 disables. Default 3 mm."""
    min_normal_gradient: float = 1e-9
    """Particles whose ‖∇μ‖ is below this have no usable normal and are scored zero."""
    seed: int = 0
    """Seed of the planner's random generator (particles, resampling, moves)."""
    gravity_rel_tolerance: float = 0.02
    """The gravity vector's magnitude must lie within this fraction of the estimate's
    ``gravity_mps2`` (the mass was computed with it): a unit vector or a wrong unit would
    scale every force silently. Raise it to override. Default 0.02 (Earth's surface gravity
    spans 9.78–9.83 m/s², 0.5 %)."""
    force: ForceConfig = field(default_factory=ForceConfig)
    """Support force model and its search."""
    heuristics: HeuristicConfig = field(default_factory=HeuristicConfig)
    """Heuristic constants."""
    uncertainty: UncertaintyConfig = field(default_factory=UncertaintyConfig)
    """Posterior propagation."""
    refinement: RefinementConfig = field(default_factory=RefinementConfig)
    """Dynamic particle set."""
    decision: DecisionConfig = field(default_factory=DecisionConfig)
    """Fig. 8 decision and next probe."""
    confirmation: ConfirmationConfig = field(default_factory=ConfirmationConfig)
    """Confirming touches off the probed contacts."""

    def __post_init__(self) -> None:
        _int_at_least(self, "n_particles", 2)
        check_positive_fields(
            self, "min_normal_gradient", "normal_check_radius_m", "gravity_rel_tolerance"
        )
        check_positive_fields(self, "seed_snap_m", allow_zero=True)
        _int_at_least(self, "seed", 0)
        for name, cls in (
            ("force", ForceConfig),
            ("heuristics", HeuristicConfig),
            ("uncertainty", UncertaintyConfig),
            ("refinement", RefinementConfig),
            ("decision", DecisionConfig),
            ("confirmation", ConfirmationConfig),
        ):
            if not isinstance(getattr(self, name), cls):
                raise ConfigError(f"PlannerConfig.{name} must be a {cls.__name__}")
