"""Configuration of the payload estimators: frozen dataclasses, units and defaults per field."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from heftkit._validation import check_positive_fields
from heftkit.errors import ConfigError
from heftkit.estimation._result import STANDARD_GRAVITY_MPS2

__all__ = [
    "BIAS_MODES",
    "SEGMENT_CHOICES",
    "BiasMode",
    "HeteroscedasticCOMConfig",
    "NormalGammaConfig",
    "PayloadConfig",
    "PayloadPrior",
    "PlausibilityConfig",
    "QuasiStaticConfig",
    "RobustConfig",
    "SegmentChoice",
]

BiasMode = Literal["estimate", "none"]
#: Valid values of :attr:`PayloadConfig.bias`.
BIAS_MODES: tuple[str, ...] = ("estimate", "none")
SegmentChoice = Literal["first", "last", "longest"]
#: Valid values of :attr:`PayloadConfig.segment`.
SEGMENT_CHOICES: tuple[str, ...] = ("first", "last", "longest")


@dataclass(frozen=True)
class PayloadPrior:
    """Gaussian prior of the joint payload model (mass, COM, sensor bias)."""

    mass_mean_kg: float = 10.0
    """Prior mean of the mass, kg (weak: see ``mass_std_kg``)."""
    mass_std_kg: float = 100.0
    """Prior standard deviation of the mass, kg. Default 100 kg: practically flat."""
    com_std_m: float = 1.0
    """Prior standard deviation of each COM coordinate about the sensor origin, m (objects up
    to ~1 m). The prior on mass × COM uses the mass found from the forces."""
    force_bias_std_n: float = 5.0
    """Prior standard deviation of each force-bias component, N."""
    torque_bias_std_nm: float = 0.5
    """Prior standard deviation of each torque-bias component, N·m."""

    def __post_init__(self) -> None:
        check_positive_fields(
            self, "mass_std_kg", "com_std_m", "force_bias_std_n", "torque_bias_std_nm"
        )


@dataclass(frozen=True)
class QuasiStaticConfig:
    """Selection of quasi-static samples (the wrist not rotating, so no inertial forces)."""

    max_angular_rate_rad_s: float = 0.01
    """A sample is static when the wrist's angular rate stays below this, rad/s."""
    settle_s: float = 0.15
    """The angular rate must stay below the threshold this long before and after, s."""
    rate_window_s: float = 0.1
    """The angular rate is measured over this window, so encoder jitter averages out, s."""

    def __post_init__(self) -> None:
        check_positive_fields(self, "max_angular_rate_rad_s")
        check_positive_fields(self, "settle_s", "rate_window_s", allow_zero=True)


@dataclass(frozen=True)
class RobustConfig:
    """Outlier handling: hard rejection of gross errors and a Student-t likelihood."""

    reject_sigma: float = 6.0
    """Samples whose standardised residual exceeds this many σ are rejected."""
    reject_dilate_s: float = 0.1
    """Rejections spread this far either side in time (a kick's edges), s."""
    disturbance_window_s: float = 0.2
    """Window of the sustained-disturbance test (the wobble after a kick), s."""
    disturbance_ratio: float = 2.0
    """A window whose mean squared standardised residual exceeds this many times its
    clean expectation is rejected."""
    student_t_dof: float = 4.0
    """Degrees of freedom ν of the Student-t likelihood (stochastic per-sample precision
    ``λ_i ~ Gamma(ν/2, ν/2)``); smaller is more robust."""
    max_iterations: int = 20
    """Iterations of the EM (iteratively re-weighted) fit."""
    tolerance: float = 1e-9
    """Relative change of the parameters at which EM stops."""
    min_force_noise_n: float = 1e-3
    """Floor of the estimated force noise σ_f, N (a perfect synthetic log would give 0)."""
    min_torque_noise_nm: float = 1e-4
    """Floor of the estimated torque noise σ_τ, N·m."""
    correct_autocorrelation: bool = True
    """Inflate the covariance by the residuals' lag-1 autocorrelation (1 + ρ)/(1 − ρ), so a
    low-pass-filtered sensor does not give an overconfident posterior."""
    dwell_random_effect: bool = True
    """Model each dwell's own systematic offset (orientation error of its pose, bias
    wander) as a random effect whose variance is estimated, when the dwells disagree beyond
    the noise (``dwell_disagreement_p``); False treats them as agreeing up to noise always
    (the pre-issue-11 model)."""
    dwell_disagreement_p: float = 1e-3
    """Dwells whose means disagree beyond the noise at this significance (χ² test) are
    reported (warning and ``dwell_disagreement`` event); also the screen for a payload
    change."""
    payload_change_log_odds: float = 10.0
    """A payload change between two dwells is reported when the log evidence of "a new
    payload from here on" exceeds that of "one payload" by this much (natural log)."""
    min_payload_change_kg: float = 0.1
    """...and the mass changed by at least this, kg, or the COM moved by at least
    ``min_com_change_m`` (smaller changes are left to the random effect)."""
    min_com_change_m: float = 0.02
    """The smallest COM displacement reported as a payload change when the mass stays
    within ``min_payload_change_kg``, m (default 0.02 m)."""
    clip_min_repeats: int = 5
    """A channel is inferred to clip when at least this many samples sit exactly at its
    extreme value while the other channels vary (a sensor range not given)."""
    mid_dwell_change: bool = True
    """Test each dwell for a step in the wrench (a payload swapped while the wrist holds
    still) and split it there, so the dwell-level change test can see it. Default True."""
    step_min_samples: int = 10
    """Samples a dwell's part before and after a step must each have at least (default
    10)."""

    def __post_init__(self) -> None:
        if not 0 < self.dwell_disagreement_p < 1:
            raise ConfigError(
                f"RobustConfig.dwell_disagreement_p must be in (0, 1), got "
                f"{self.dwell_disagreement_p}"
            )
        check_positive_fields(
            self, "payload_change_log_odds", "min_payload_change_kg", "min_com_change_m"
        )
        if self.step_min_samples < 1:
            raise ConfigError(
                f"RobustConfig.step_min_samples must be >= 1, got {self.step_min_samples}"
            )
        if self.clip_min_repeats < 2:
            raise ConfigError(
                f"RobustConfig.clip_min_repeats must be >= 2, got {self.clip_min_repeats}"
            )
        check_positive_fields(
            self, "reject_sigma", "student_t_dof", "tolerance", "disturbance_window_s"
        )
        if self.disturbance_ratio <= 1:
            raise ConfigError(
                f"RobustConfig.disturbance_ratio must be > 1, got {self.disturbance_ratio}"
            )
        check_positive_fields(
            self, "min_force_noise_n", "min_torque_noise_nm", "reject_dilate_s", allow_zero=True
        )
        if self.max_iterations < 1:
            raise ConfigError(
                f"RobustConfig.max_iterations must be >= 1, got {self.max_iterations}"
            )


@dataclass(frozen=True)
class PlausibilityConfig:
    """Physical limits a payload estimate must meet; outside them the fit raises
    :class:`~heftkit.errors.ImplausibleEstimateError` naming the likely cause (sign, units,
    quaternion order or direction, an empty gripper)."""

    check: bool = True
    """Check the limits (False accepts any estimate, e.g. to look at a broken log)."""
    min_mass_kg: float = 0.05
    """Smallest payload, kg: below it the sensor sees nothing held (an empty gripper, or a
    sensor tared with the payload on). Default 0.05 kg."""
    min_mass_sigma: float = 3.0
    """The mass must also exceed this many of its own std (otherwise it is not told from
    zero). Default 3."""
    max_mass_kg: float = 500.0
    """Largest plausible payload, kg (far above any arm's payload; a log in millinewtons
    gives a thousand times the mass). Default 500 kg."""
    max_com_m: float = 2.0
    """The COM must lie within this distance of the sensor origin, m (the reach of what a
    hand holds; torques in N·mm put it a thousand times further). Default 2 m."""
    max_dwell_orientation_error_deg: float = 3.0
    """Dwells whose orientations seem off by more than this (std of the per-dwell random
    effect), deg, point at a wrong quaternion convention rather than calibration.
    Default 3°."""

    max_force_bias_wander_n: float = 2.0
    """Dwells whose force offsets seem to wander by more than this (std between dwells), N,
    point at a wrong log (units, quaternion convention) rather than drift. Default 2 N."""
    max_torque_bias_wander_nm: float = 0.2
    """The same for the torque offsets, N·m. Default 0.2 N·m."""

    def __post_init__(self) -> None:
        check_positive_fields(
            self, "min_mass_sigma", "max_mass_kg", "max_com_m", "max_dwell_orientation_error_deg"
        )
        check_positive_fields(self, "max_force_bias_wander_n", "max_torque_bias_wander_nm")
        check_positive_fields(self, "min_mass_kg", allow_zero=True)
        if self.max_mass_kg <= self.min_mass_kg:
            raise ConfigError(
                f"PlausibilityConfig.max_mass_kg ({self.max_mass_kg}) must exceed min_mass_kg "
                f"({self.min_mass_kg})"
            )


@dataclass(frozen=True)
class PayloadConfig:
    """Configuration of :class:`~heftkit.estimation.JointPayloadEstimator`."""

    gravity_mps2: float = STANDARD_GRAVITY_MPS2
    """Magnitude of gravity, m/s²; world gravity is along −z."""
    bias: BiasMode = "estimate"
    """``"estimate"`` the F/T offsets jointly, or ``"none"`` for a tared sensor."""
    prior: PayloadPrior = field(default_factory=PayloadPrior)
    """Gaussian prior of the parameters."""
    quasi_static: QuasiStaticConfig = field(default_factory=QuasiStaticConfig)
    """Quasi-static sample selection."""
    robust: RobustConfig = field(default_factory=RobustConfig)
    """Outlier handling."""
    force_noise_n: float = 0.3
    """Force noise σ_f per axis, N: the starting value of batch fits (which re-estimate it)
    and the fixed value of online updates."""
    torque_noise_nm: float = 0.02
    """Torque noise σ_τ per axis, N·m (as ``force_noise_n``)."""
    poorly_observed_ratio: float = 0.3
    """A COM direction whose posterior std exceeds this share of its prior std is reported as
    poorly observed."""
    poorly_observed_std_m: float = 0.01
    """...and only if that std also exceeds this, m."""
    segment: SegmentChoice = "last"
    """After a payload change, which payload to estimate: ``"first"``, ``"last"`` (default)
    or ``"longest"`` (the most samples)."""
    force_range_n: float | None = None
    """The sensor's force range, N: samples with a force channel at or beyond ± this are
    clipped and left out. None (default): inferred from flat extremes."""
    torque_range_nm: float | None = None
    """The sensor's torque range, N·m (as ``force_range_n``)."""
    plausibility: PlausibilityConfig = field(default_factory=PlausibilityConfig)
    """Physical limits of the estimate."""

    def __post_init__(self) -> None:
        if self.segment not in SEGMENT_CHOICES:
            raise ConfigError(
                f"PayloadConfig.segment must be one of {', '.join(SEGMENT_CHOICES)}, "
                f"got {self.segment!r}"
            )
        for name in ("force_range_n", "torque_range_nm"):
            if getattr(self, name) is not None:
                check_positive_fields(self, name)
        check_positive_fields(self, "gravity_mps2", "force_noise_n", "torque_noise_nm")
        check_positive_fields(self, "poorly_observed_ratio", "poorly_observed_std_m")
        if self.bias not in BIAS_MODES:
            raise ConfigError(
                f"PayloadConfig.bias must be one of {', '.join(BIAS_MODES)}, got {self.bias!r}"
            )


@dataclass(frozen=True)
class HeteroscedasticCOMConfig:
    """The paper's heteroscedastic COM model (Section III-A) with stochastic precision."""

    sigma_perp_m: float = 0.005
    """Std of a single COM measurement μ_m orthogonal to gravity, m ("constant small")."""
    sigma_par_m: float = 2.0
    """Std along gravity, m ("constant large": the direction a wrench cannot see)."""
    prior_mean_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Prior mean μ0 of the COM, m."""
    prior_std_m: float = 1.0
    """Prior std of each COM coordinate (Λ0 = prior_std² I), m."""
    student_t_dof: float = 4.0
    """ν of the per-measurement Gamma precision (footnote 1's stochastic precision)."""
    stochastic_precision: bool = True
    """Student-t weights and an estimated, discounted noise scale; False is the paper's
    constant-precision formula."""
    scale_prior_shape: float = 2.0
    """Shape α0 of the Gamma prior on the in-plane noise scale (its mean is 1)."""
    scale_discount: float = 0.98
    """Discount δ of the scale's Gamma posterior per measurement (memory ≈ 1/(1 − δ))."""
    min_force_n: float = 1.0
    """Wrenches with ‖f‖ below this carry no COM information and are skipped, N."""
    orientation_clusters: bool = True
    """Group measurements by orientation (force directions within
    ``direction_resolution_rad``): each group's plane ⟂ gravity is that of its mean force,
    and its along-gravity term σ∥ counts once, not once per sample. Without it the force
    noise tilts every sample's plane a little and the along-gravity COM is "learnt" from
    noise (one orientation: a confident wrong answer). False is the paper's per-sample
    formula."""
    direction_resolution_rad: float = 0.03
    """Force directions closer than this are one orientation, rad (default 0.03 rad ≈ 1.7°:
    several times the direction noise of a 3 kg payload on a 0.3 N sensor)."""

    def __post_init__(self) -> None:
        check_positive_fields(self, "sigma_perp_m", "sigma_par_m", "prior_std_m", "student_t_dof")
        check_positive_fields(self, "direction_resolution_rad")
        check_positive_fields(self, "scale_prior_shape", "min_force_n")
        if not 0 < self.scale_discount <= 1:
            raise ConfigError(f"scale_discount must be in (0, 1], got {self.scale_discount}")
        if len(self.prior_mean_m) != 3:
            raise ConfigError(f"prior_mean_m must have 3 entries, got {len(self.prior_mean_m)}")


@dataclass(frozen=True)
class NormalGammaConfig:
    """Normal-Gamma prior NG(μ0, κ0, α0, β0) on the weight ‖f‖ (paper Section III-B)."""

    mu0_n: float = 100.0
    """Prior mean weight μ0, N."""
    kappa0: float = 1e-3
    """Prior pseudo-count of the mean κ0 (small: weak)."""
    alpha0: float = 1.0
    """Gamma shape α0 of the precision."""
    beta0_n2: float = 1.0
    """Gamma rate β0 of the precision, N²."""
    gravity_mps2: float = STANDARD_GRAVITY_MPS2
    """Gravity used to turn weight into mass, m/s²."""

    def __post_init__(self) -> None:
        check_positive_fields(self, "kappa0", "alpha0", "beta0_n2", "gravity_mps2")
