"""Configuration of the shape GP (:class:`~heftkit.shape.GPIS`)."""

from __future__ import annotations

from dataclasses import dataclass, replace
from dataclasses import fields as dataclass_fields

from heftkit._validation import UNIT_TOLERANCE
from heftkit.errors import ConfigError
from heftkit.shape._config_checks import KERNELS as KERNELS
from heftkit.shape._config_checks import (
    PSD_DIAMETER_FRACTION,
    R_FACTOR_MARGIN,
    R_FACTOR_MIN,
    KernelName,
    PriorMean,
    Symmetry,
    SymmetryAcceptance,
    SymmetryCandidates,
    VarianceScale,
    check_gpis_config,
)
from heftkit.shape._config_checks import SYMMETRIES as SYMMETRIES
from heftkit.shape._config_checks import SYMMETRY_ACCEPTANCES as SYMMETRY_ACCEPTANCES
from heftkit.shape._config_checks import SYMMETRY_CANDIDATES as SYMMETRY_CANDIDATES
from heftkit.shape._config_checks import VARIANCE_SCALES as VARIANCE_SCALES

__all__ = [
    "GPIS_PRESETS",
    "PSD_DIAMETER_FRACTION",
    "R_FACTOR_MARGIN",
    "R_FACTOR_MIN",
    "THIN_MEMBERS_R_FACTOR",
    "GPISConfig",
]

#: Names :meth:`GPISConfig.preset` accepts: ``"paper"`` (the paper's model, ``GPISConfig()``)
#: and ``"thin_members"`` (the model chosen on generated furniture, issue 13).
GPIS_PRESETS = ("paper", "thin_members")
#: Kernel range of the ``"thin_members"`` preset, × the domain diameter (docs/benchmarks-
#: shape.md, session 11b: 1.4 / 1.7 / 2.0 measured on the dev set, 1.7 best at 15 and 40).
THIN_MEMBERS_R_FACTOR = 1.7
#: The ``"thin_members"`` preset's leave-one-touch-out σ quantile (session 7 chose 0.95).
THIN_MEMBERS_VARIANCE_QUANTILE = 0.95


@dataclass(frozen=True)
class GPISConfig:
    """Settings of the GP implicit surface; every length in metres, every variance in m².

    The implicit function φ is signed-distance-like: its values are metres, > 0 outside.
    """

    epsilon_m: float = 0.01
    """Normal offset ε, m: each contact x adds φ(x ± ε n) = ±ε (paper Sec. IV). Default 0.01.
    On objects smaller than ``epsilon_m / length_fraction`` (bounding-box diagonal of the
    contacts, 0.2 m by default) the fit shrinks it, see :attr:`length_fraction`."""
    length_fraction: float = 0.05
    """Largest ε as a fraction of the contacts' bounding-box diagonal D. With
    ``s = min(1, length_fraction · D / epsilon_m)`` a fit uses ε = s · epsilon_m (so the
    tangent offset is s · tangent_scale · epsilon_m), the normal and tangent noise variances
    times s² and the least padding s · min_pad_m (:meth:`for_extent`): the absolute defaults
    made a 1 cm sphere 2.6× too large in volume, scaled it is 1.11× as at 5 cm (1.08×) and
    10 cm (1.03×, s = 1). Objects of D >= 0.2 m (the whole catalogue) are unaffected. 0.05."""
    tangent_points: bool = True
    """Also add φ = 0 at three points x + ε_t t (tangents t 120° apart, ε_t =
    tangent_scale · ε) of each contact, so the normal fixes the whole gradient of φ at x
    (∇φ ∥ n), not just its normal component as the paper's two points x ± εn do. Default
    True (6 rows per contact instead of 3; measured mean Chamfer 3.6 % vs 4.5 % of the bbox
    diagonal with 15 contacts, 2.1 % vs 2.6 % with 40)."""
    tangent_scale: float = 2.0
    """Offset of the tangent points as a multiple of ε. 2.0 (measured best of 1, 2, 3)."""
    noise_tangent: float = 4e-6
    """Noise variance of the tangent points, m² (covers the surface's curvature, ε²/2r). 4e-6."""
    boundary_value: float | None = None
    """Value σ of φ on the exterior boundary points S, m. None (default): the prior mean's
    value there (the distance of S to the prior sphere), so S pins the far field without
    bending the surface; with ``prior_mean="zero"`` None means the radius of S."""
    n_boundary: int = 48
    """Number of exterior boundary points S, spread evenly (Fibonacci) on a sphere. 48."""
    boundary_scale: float = 1.0
    """Radius of the sphere S as a multiple of the half-diagonal of the padded data box. 1.0."""
    pad_fraction: float = 0.15
    """Padding of the data bounding box on each side, as a fraction of its diagonal; the
    padded box is :attr:`GPIS.bounds_m_`, the suggested meshing domain. 0.15."""
    min_pad_m: float = 0.02
    """Least padding of the data box on each side, m. 0.02."""
    R_margin: float = 0.02
    """The domain ball (radius ρ) is this fraction larger than the ball through S and the
    corners of the padded box. 0.02."""
    R_factor: float = R_FACTOR_MIN
    """Kernel range as a multiple of the domain diameter: R = R_factor · 2ρ. The paper's rule
    needs R_factor >= 1 (R at least the largest distance between points), but in 3-D the
    thin-plate kernel is positive semi-definite only on point sets of diameter <= 3R/4
    (:data:`PSD_DIAMETER_FRACTION`; beyond it shells of points give negative eigenvalues),
    so R_factor must be >= 4/3; heftkit keeps a 5 % margin (:data:`R_FACTOR_MARGIN`) and
    accepts R_factor >= :data:`R_FACTOR_MIN` = 1.4, the default."""
    R_m: float | None = None
    """Fixed kernel range R, m; None (default) chooses it from the geometry. When given, the
    domain radius is R / (2 R_factor) and the data must fit in it."""
    prior_mean: PriorMean = "zero"
    """Prior mean of φ: ``"zero"`` (the paper's zero-mean GP, default) or ``"sphere"`` (signed
    distance to a sphere fitted to the contacts and normals; measured slightly worse on the
    catalogue shapes, better for blob-like objects)."""
    kernel: KernelName = "thin_plate"
    """Covariance of φ: ``"thin_plate"`` (the paper's Eq. 3, default) or ``"thin_plate_local"``
    (thin-plate plus a compact Wendland term of variance ``local_sigma_m²`` and support
    ``local_length_m``, which lets φ bend on the scale of thin members; issue 13)."""
    local_sigma_m: float = 0.03
    """σ of the local term, m (``kernel="thin_plate_local"`` only). 0.03."""
    local_length_m: float = 0.1
    """Support radius ℓ of the local term, m (``kernel="thin_plate_local"`` only). 0.1."""
    variance_scale: VarianceScale = "model"
    """How the reported σ² is scaled: ``"model"`` (the GP's own, the paper; default) or
    ``"evidence"`` (times ĉ = rᵀK⁻¹r/n, the maximum-likelihood common scale of kernel and
    noise for this object; the mean and the fit are unchanged) or ``"loo"`` (times the
    leave-one-out cross-validation scale mean(α_i²/[K⁻¹]_ii), more robust when the kernel is
    misspecified). See :mod:`heftkit.shape._model.calibration`."""
    variance_quantile: float | None = None
    """With ``variance_scale="loo"``: None (default) takes the mean rule ĉ_LOO; a share q in
    (0, 1) takes the least scale >= ĉ_LOO under which a share q of the left-out touch rows
    lie in their central q band (``max(ĉ_LOO, Q_q(z²)/χ²₁(q))``, z the rows' leave-one-touch-
    out standardised residuals, dimensionless): on thin members the residuals are heavy-tailed
    and the mean rule leaves 2σ bands too narrow (session 7, docs/benchmarks-shape.md, chose
    0.95 on the dev set). See :func:`~heftkit.shape._model.calibration.
    loo_quantile_variance_scale`."""
    symmetry: Symmetry = "none"
    """Mirror symmetry: ``"none"`` (the paper) or ``"detect"``: planes the touches support
    (:mod:`heftkit.shape._model.symmetry`) mirror every contact and free point, so touches of
    one side inform the other (:attr:`GPIS.symmetry_planes_`). Default "none"."""
    symmetry_candidates: SymmetryCandidates = "normals"
    """Candidate plane normals: ``"normals"`` (the eigenvectors of Σ n nᵀ over the contact
    normals, default) or ``"normals+extent"`` (also the principal axes of the contacts where
    they differ, e.g. for objects of round members)."""
    symmetry_acceptance: SymmetryAcceptance = "greedy"
    """How the accepted planes are chosen: ``"greedy"`` (default) keeps the plane the
    at-once test accepts best (or its fallback plane), then tests the other candidates again
    with the copies of the kept planes in the model, one plane at a time
    (:mod:`heftkit.shape._model.symmetry_greedy`; one mirrored fit more per plane kept
    beyond the first); ``"at_once"`` accepts every candidate that passes the tests with the
    model of the real evidence alone (sessions 3-9). Chosen on the dev set of
    ``heftkit.sim.shapes``, probe seeds 0-2 (docs/benchmarks-shape.md, session 11)."""
    symmetry_z_cap: float = 3.0
    """Standardised residual c at which a mirrored contact row counts as contradicted (and
    its z² is capped). 3.0."""
    symmetry_max_score: float = 4.5
    """Largest mean of min(z², c²) over a plane's mirrored contact rows for it to be
    accepted (1 would be a perfect fit of honest σ; the model's σ is too small on thin
    members, so true planes score 1.5-4.5). Chosen on the dev set of ``heftkit.sim.shapes``
    (2.5 / 3 / 3.5 / 4 / 4.5 / 5 tried, docs/benchmarks-shape.md). 4.5."""
    symmetry_max_outliers: float = 0.3
    """Largest share of a plane's mirrored contact rows with |z| > c. 0.3."""
    symmetry_offset_range: float = 0.1
    """The plane offset is searched within this fraction of the contacts' half-extent along
    its normal about their middle. 0.1."""
    symmetry_offset_steps: int = 20
    """Offsets tried on each side of the middle. 20."""
    symmetry_offset_tolerance: float = 0.1
    """Offsets whose score is within this relative margin of the best count as equally good;
    the plane takes the middle one (the score is flat where few touches face along the
    normal). 0.1."""
    symmetry_refine_deg: float = 0.0
    """First step of the local search over each candidate plane's normal, degrees (tilts
    of ±step about two axes, the step halved three times); 0 (default) keeps the eigenvectors."""
    symmetry_noise_scale: float = 10.0
    """Noise variances of a mirror copy's rows as a multiple of the touched contact's: > 1
    trusts a copy less than a touch. Measured on the dev subset: 1 / 10 / 100 give the same
    Chamfer at 1 and 10 (100 is worse) and 10 the most honest σ. 10.0."""
    symmetry_max_planes: int = 3
    """Most planes accepted (2^k copies of every contact). 3."""
    symmetry_score_max_contacts: int = 64
    """Candidate mirror planes are scored, and their support counted, on at most this many
    contacts, evenly spaced in input order: each contact's three rows are mirrored at
    ``2 · symmetry_offset_steps + 1`` offsets per candidate normal and predicted with their
    variance, so the cost grows with contacts × training rows (300 touches: 48 s of a 55 s
    fit, session 17). The touch counts the model was chosen on (15, 40) are below it. 64."""
    symmetry_max_contradicted: float = 2.0
    """A plane is also refused when the touches do not *support* it: when more than this
    many contacts' mirror images are contradicted by the model (a row with |z| > c) per
    image confirmed by another touch, plus one (contradicted > r · (confirmed + 1)); an
    image is confirmed when another touch lies within ``symmetry_confirm_radius`` ε of it,
    on its tangent plane within ε, normals within 30°. Images in untouched places count
    neither way. 0 turns the test off (the round-3 detector). Chosen on the dev set with
    ``symmetry_min_contradicted`` (docs/benchmarks-shape.md, round 4). 2.0."""
    symmetry_min_contradicted: int = 6
    """The support test (``symmetry_max_contradicted``) refuses a plane only when at least
    this many images are contradicted: fewer are too little evidence against it (on sparse
    touches true planes have a few contradicted images and no confirmed one). 6."""
    symmetry_confirm_radius: float = 10.0
    """Radius of the patch round a touch within which a mirror image can confirm it, as a
    multiple of ε (10 × 1 cm = 10 cm). 10.0."""
    symmetry_fallback_score: float = 6.0
    """When no candidate plane passes the tests, still accept the best-scoring one if its
    score (mean of min(z², c²) over its mirrored contact rows, dimensionless; at most c² = 9)
    is at most this and at most ``symmetry_fallback_max_outliers`` of those rows have
    |z| > c; 0 turns the fallback off (the session-7 detector). Most furniture has at least
    one mirror plane, and on 15 touches of thin members the true one often fails the score,
    outlier or support test by a little (chairs, stools, brackets: scores 4-5.5, 30-47 %
    outliers) while scoring best of the candidates. Only that one plane is taken. Chosen on
    the dev set of ``heftkit.sim.shapes`` (5 / 5.5 / 6 / 6.5 / 7 / 8 tried on probe seed 0,
    then seeds 1-2; docs/benchmarks-shape.md, session 8). 6.0."""
    symmetry_fallback_max_outliers: float = 0.5
    """Largest share of the fallback plane's mirrored contact rows with |z| > c: the
    majority of its images must not be contradicted. Without it (1.0) the fallback took
    false planes on probe seeds 1-2 of the dev set (tilted ladder planes, a bracket's
    top-bottom plane, 53-58 % outliers) and the 15-contact mean rose there; 0.45 / 0.5 / 0.55
    tried (session 8). 0.5."""
    noise_contact: float = 1e-6
    """Observation noise variance of a contact point (φ = 0), m². 1e-6."""
    noise_normal: float = 4e-6
    """Noise variance of the two normal points x ± εn (φ = ±ε), m². 4e-6."""
    noise_boundary: float = 1e-4
    """Noise variance of the boundary points S, m². 1e-4."""
    noise_cloud: float = 1e-5
    """Noise variance of a point-cloud surface point (φ = 0), m². 1e-5."""
    jitter: float = 1e-10
    """Added to the kernel diagonal, relative to the prior variance R³/12. 1e-10."""
    pivot_tolerance: float = 0.5
    """A new Cholesky pivot must satisfy ``l_ii² >= pivot_tolerance · (noise_i + jitter)``
    (exact arithmetic gives ``>= noise_i + jitter``); otherwise NumericalError. 0.5."""
    normal_tolerance: float = UNIT_TOLERANCE
    """Contact normals must have unit length within this absolute tolerance. Default
    ``heftkit._validation.UNIT_TOLERANCE`` (1e-3, the tolerance of every unit vector heftkit
    reads, CONTACTS.csv included)."""
    min_contacts: int = 4
    """Fewest contacts :meth:`GPIS.fit` accepts (InsufficientDataError below). 4."""
    free_inclusion_prob: float = 0.05
    """A free point enters as an inequality site when the posterior probability that φ <= 0
    there exceeds this. 0.05."""
    free_max_sites: int = 200
    """Most free-space sites kept in the factor. 200."""
    free_sweeps: int = 3
    """Passes of site inclusion over the pending free points per fit/update. 3."""
    free_margin_m: float = 0.0
    """Free points are evidence for φ > free_margin_m, m. 0.0."""
    free_min_precision: float = 1e-3
    """Sites whose precision, relative to the inverse posterior variance, is below this add
    too little to be worth a row and are skipped. 1e-3."""
    free_ray_samples: int = 64
    """Points sampled evenly along each free segment given to :meth:`GPIS.fit` (``free_rays_m``)
    or :meth:`GPIS.add_free_rays`; a round places at most one free point per segment, at the
    sample the posterior most puts inside (:mod:`heftkit.shape._model.free_rays`). 64."""
    free_ray_rounds: int = 4
    """Rounds of that placement (each after the posterior has absorbed the last round's
    points, so it opens the next worst crossing of the mean along the path); 0 ignores free
    segments. Session 7 measured 2 and 4 on the dev set (docs/benchmarks-shape.md). 4."""
    free_max_rays: int = 128
    """Most free segments a fit (``free_rays_m``) or :meth:`GPIS.add_free_rays` uses; more
    are thinned to this many, evenly spaced in input order. Each round predicts every
    segment at ``free_ray_samples`` points with its variance, so the cost grows with their
    number (2,010 segments took ~100 s of a 2,000-touch fit, session 17); the touch counts
    the model was chosen on give 25-50. 128."""
    cloud_voxel_m: float = 0.01
    """Voxel size of the point-cloud subsampling grid, m (one point per voxel). 0.01."""
    cloud_max_points: int = 400
    """Most point-cloud points kept after voxel subsampling (the voxel grows until they
    fit). 400."""
    max_extent_m: float = 3.0
    """Largest bounding-box diagonal of the contacts (and cloud points), m: the reach of the
    robot that touched them. Beyond it the fit raises
    :class:`~heftkit.errors.PlausibilityError` naming the rows far from the others (a row in
    millimetres, contacts from two frames). 3.0 (the catalogue's largest object spans 1.2 m)."""
    min_extent_m: float = 0.02
    """Smallest bounding-box diagonal of the contacts, m; below it the fit raises
    :class:`~heftkit.errors.PlausibilityError`. The valid size range of the model is
    [min_extent_m, max_extent_m]. Note that σ is not scale-free: the prior variance R³/12
    grows with the object (R ≈ 2.4 D), so σ at a given relative distance from the contacts is
    larger on large objects. 0.02."""
    max_inward_fraction: float = 0.8
    """Largest fraction of contact normals that may point toward the contacts' centroid;
    beyond it the fit raises :class:`~heftkit.errors.PlausibilityError` naming those rows
    (normals of flipped sign). Outward normals on thin-membered objects do so in places
    (inner faces of legs and struts): simulated probes of the catalogue (6, 15 and 40
    contacts, 3 seeds) reach 0.67 (truss, stool, hand truck), so flipped normals are caught
    on compact objects (~1.0) but not on open frames (~0.5). 0.8."""
    max_contacts: int = 500
    """Most contacts a fit uses. A larger set (a tactile sweep, a dense probe log) is thinned
    as point clouds are: one real contact (with its normal) per voxel, the voxel growing until
    at most this many remain (:attr:`GPIS.n_contacts_` tells how many). Bounds the model at
    ``6 · max_contacts`` contact rows: 500 give ~3,300 rows, a 170 MB factor and a 64³ mesh
    with σ in seconds; 2,000 contacts took 2 min 19 s and 6.7 GB unthinned. :meth:`GPIS.
    add_contacts` past it raises :class:`~heftkit.errors.CapacityError` (refit instead). 500."""
    max_factor_bytes: int = 2**31
    """Most memory the Cholesky factor may take, bytes (L and L⁻¹: 16 n² for n training rows;
    a fit's peak is about three times that). Beyond it the fit or update raises
    :class:`~heftkit.errors.CapacityError` with the sizes before allocating. 2 GiB (~11,500
    rows)."""
    chunk_bytes: int = 2**20
    """Target size of one (chunk, n) float64 kernel block of a variance query, bytes; a
    chunk has at least ``min_chunk_rows`` rows. 1 MiB: the block stays in cache between the
    kernel fill, the triangular product and the sum of squares (docs/benchmarks-gpis.md)."""
    min_chunk_rows: int = 256
    """Fewest query rows per chunk, so large n still gives BLAS wide products. 256."""
    float32_variance: bool = False
    """Compute the predictive variance's triangular product in float32 (scipy's ``strmm``,
    which holds the GIL, so the query chunks run one after the other: slower than the
    two-thread float64 path, with variance errors up to ~2e-6 m², i.e. useless for σ below
    ~1.5 mm; docs/benchmarks-gpis.md). Kept for single-core machines; False."""
    n_threads: int | None = None
    """Threads the hot paths (queries, watched-set updates) run on, the caller's included;
    None (default): every core this process may use (its affinity mask). 1 runs everything
    on the calling thread. Results do not depend on it beyond rounding (~1e-12)."""

    def __post_init__(self) -> None:
        check_gpis_config(self)

    @classmethod
    def preset(cls, name: str, **fields: object) -> GPISConfig:
        """A named model, with ``fields`` replaced (any :class:`GPISConfig` field).

        Parameters
        ----------
        name : {"paper", "thin_members"}
            ``"paper"``: the paper's model (Sec. IV; the same as ``GPISConfig()``: no
            symmetry, the GP's own σ, kernel range 1.4 × the domain diameter), the one the
            behaviour's shape probe fits after every touch. ``"thin_members"``: the model
            chosen by measurement on generated furniture with legs, rails, slats and thin
            plates (issue 13, ``benchmarks/bench_shape_hard.py``): mirror planes detected from
            the touches (``symmetry="detect"``, greedy acceptance), σ² scaled by the
            leave-one-touch-out 95 % quantile (``variance_scale="loo"``,
            ``variance_quantile=0.95``) and kernel range :data:`THIN_MEMBERS_R_FACTOR`. With
            the probes' free segments (``GPIS.fit(free_rays_m=...)``) it measured 2.96 / 2.93 /
            2.51 % mean Chamfer (of the bounding-box diagonal) at 15 contacts on the
            development, held-out and catalogue parts, 1.48 / 1.65 / 1.34 % at 40, 2σ band
            coverage 93-94 % at 15; the paper's model, given the same evidence, 4.29 / 4.24 /
            3.23 % and 2.34 / 2.28 / 1.68 %, coverage 64-70 % (probe seeds 0-2,
            docs/benchmarks-shape.md, session 17). It costs a second, mirrored fit per
            accepted plane (median 0.19 s against 0.085 s at 15 contacts).
        **fields
            :class:`GPISConfig` fields to set on top of the preset.

        Raises
        ------
        ConfigError
            ``name`` is not one of :data:`GPIS_PRESETS` (the message lists them), or a field
            is unknown or invalid.
        """
        if name not in GPIS_PRESETS:
            raise ConfigError(f"GPIS preset must be one of {GPIS_PRESETS}, got {name!r}")
        base: dict[str, object] = {}
        if name == "thin_members":
            base = {
                "symmetry": "detect",
                "symmetry_acceptance": "greedy",
                "variance_scale": "loo",
                "variance_quantile": THIN_MEMBERS_VARIANCE_QUANTILE,
                "R_factor": THIN_MEMBERS_R_FACTOR,
            }
        unknown = sorted(set(fields) - {f.name for f in dataclass_fields(cls)})
        if unknown:
            raise ConfigError(f"GPISConfig has no field(s) {', '.join(unknown)}")
        return cls(**{**base, **fields})  # type: ignore[arg-type]

    def length_scale(self, extent_m: float) -> float:
        """The factor s <= 1 the absolute lengths shrink by on an object of bounding-box
        diagonal ``extent_m``, m (see :attr:`length_fraction`)."""
        return min(1.0, self.length_fraction * float(extent_m) / self.epsilon_m)

    def for_extent(self, extent_m: float) -> GPISConfig:
        """The settings a fit uses on an object of bounding-box diagonal ``extent_m``, m: ε,
        the tangent and padding lengths times s, the normal and tangent noise variances times
        s² (s = :meth:`length_scale`); ``self`` when s = 1."""
        s = self.length_scale(extent_m)
        if s >= 1.0:
            return self
        return replace(
            self,
            epsilon_m=s * self.epsilon_m,
            min_pad_m=s * self.min_pad_m,
            noise_normal=s * s * self.noise_normal,
            noise_tangent=s * s * self.noise_tangent,
        )
