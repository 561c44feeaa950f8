"""What a valid :class:`~heftkit.shape.GPISConfig` is: the values each of its choices may
take, the kernel-range limit :attr:`~heftkit.shape.GPISConfig.R_factor` keeps to, and the
checks its ``__post_init__`` runs (:func:`check_gpis_config`)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

import numpy as np

from heftkit._validation import check_positive
from heftkit.errors import ConfigError

if TYPE_CHECKING:
    from heftkit.shape._config import GPISConfig

__all__ = [
    "KERNELS",
    "PSD_DIAMETER_FRACTION",
    "R_FACTOR_MARGIN",
    "R_FACTOR_MIN",
    "SYMMETRIES",
    "SYMMETRY_ACCEPTANCES",
    "SYMMETRY_CANDIDATES",
    "VARIANCE_SCALES",
    "KernelName",
    "PriorMean",
    "Symmetry",
    "SymmetryAcceptance",
    "SymmetryCandidates",
    "VarianceScale",
    "check_gpis_config",
]

PriorMean = Literal["zero", "sphere"]
KernelName = Literal["thin_plate", "thin_plate_local"]
VarianceScale = Literal["model", "evidence", "loo"]
Symmetry = Literal["none", "detect"]
SymmetryCandidates = Literal["normals", "normals+extent"]
SymmetryAcceptance = Literal["greedy", "at_once"]
#: The valid values of :attr:`GPISConfig.symmetry_acceptance`.
SYMMETRY_ACCEPTANCES: tuple[str, ...] = ("greedy", "at_once")
#: The valid values of :attr:`GPISConfig.symmetry_candidates`.
SYMMETRY_CANDIDATES: tuple[str, ...] = ("normals", "normals+extent")
#: The valid values of :attr:`GPISConfig.symmetry`.
SYMMETRIES: tuple[str, ...] = ("none", "detect")
#: The valid values of :attr:`GPISConfig.variance_scale`.
VARIANCE_SCALES: tuple[str, ...] = ("model", "evidence", "loo")
#: The valid values of :attr:`GPISConfig.kernel`.
KERNELS: tuple[str, ...] = ("thin_plate", "thin_plate_local")

#: In 3-D the thin-plate kernel (2d³ − 3Rd² + R³)/12 is positive semi-definite on every point
#: set of diameter <= 3R/4 and not beyond (issue 13 §4: 1,800 points on six shells in the outer
#: 10 % of a ball give a smallest eigenvalue of +2.9e-7 k(0) at 0.75 R, −1.3e-6 at 0.78 R,
#: −3.4e-5 at 0.80 R, −9 % at R; tests/shape/test_kernels.py builds the same sets).
PSD_DIAMETER_FRACTION = 0.75
#: Relative margin kept below that limit, so rounding near the limit cannot make the kernel
#: matrix indefinite: the domain diameter is at most R / R_FACTOR_MIN = 0.714 R.
R_FACTOR_MARGIN = 0.05
#: Smallest accepted :attr:`GPISConfig.R_factor`: (1 / 0.75) · 1.05 = 1.4 (rounded to 12
#: digits, so that a typed 1.4 is accepted).
R_FACTOR_MIN = round((1.0 + R_FACTOR_MARGIN) / PSD_DIAMETER_FRACTION, 12)


def check_gpis_config(config: GPISConfig) -> None:
    """Raise :class:`~heftkit.errors.ConfigError` (naming the field and its value) when
    ``config`` breaks a rule of :class:`~heftkit.shape.GPISConfig`."""
    for name in (
        "epsilon_m",
        "boundary_scale",
        "noise_contact",
        "noise_normal",
        "noise_tangent",
        "tangent_scale",
        "noise_boundary",
        "noise_cloud",
        "cloud_voxel_m",
        "local_sigma_m",
        "local_length_m",
        "symmetry_z_cap",
        "symmetry_max_score",
        "symmetry_offset_range",
        "symmetry_noise_scale",
        "symmetry_confirm_radius",
    ):
        check_positive(float(getattr(config, name)), name)
    for name in ("length_fraction", "max_extent_m", "min_extent_m"):
        check_positive(float(getattr(config, name)), name)
    if not config.min_extent_m < config.max_extent_m:
        raise ConfigError(
            f"min_extent_m must be < max_extent_m, got {config.min_extent_m!r} and "
            f"{config.max_extent_m!r}"
        )
    if not (0.0 <= float(config.max_inward_fraction) <= 1.0):
        raise ConfigError(
            f"max_inward_fraction must lie in [0, 1], got {config.max_inward_fraction!r}"
        )
    for name in (
        "pad_fraction",
        "min_pad_m",
        "R_margin",
        "jitter",
        "free_margin_m",
        "symmetry_offset_tolerance",
        "symmetry_refine_deg",
        "symmetry_max_contradicted",
        "symmetry_fallback_score",
    ):
        check_positive(float(getattr(config, name)), name, allow_zero=True)
    if config.boundary_value is not None:
        check_positive(float(config.boundary_value), "boundary_value")
    if config.R_m is not None:
        check_positive(float(config.R_m), "R_m")
    check_positive(float(config.R_factor), "R_factor")
    if not config.R_factor >= R_FACTOR_MIN:
        raise ConfigError(
            f"R_factor must be >= {R_FACTOR_MIN:.6g} (the thin-plate kernel is a valid "
            f"covariance in 3-D only on point sets of diameter <= "
            f"{PSD_DIAMETER_FRACTION:g} R, kept with a {R_FACTOR_MARGIN:.0%} margin), "
            f"got {config.R_factor!r}"
        )
    if config.boundary_scale < 1.0:
        raise ConfigError(f"boundary_scale must be >= 1, got {config.boundary_scale!r}")
    for name, low in (
        ("n_boundary", 4),
        ("min_contacts", 1),
        ("free_max_sites", 0),
        ("free_sweeps", 0),
        ("free_ray_samples", 1),
        ("free_ray_rounds", 0),
        ("free_max_rays", 1),
        ("symmetry_score_max_contacts", 1),
        ("cloud_max_points", 1),
        ("max_contacts", 1),
        ("max_factor_bytes", 2**16),
        ("chunk_bytes", 1024),
        ("min_chunk_rows", 1),
        ("symmetry_offset_steps", 0),
        ("symmetry_max_planes", 1),
        ("symmetry_min_contradicted", 0),
    ):
        value = getattr(config, name)
        if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < low:
            raise ConfigError(f"{name} must be an integer >= {low}, got {value!r}")
    for name in ("pivot_tolerance", "free_inclusion_prob"):
        value = float(getattr(config, name))
        if not (0.0 < value < 1.0):
            raise ConfigError(f"{name} must lie in (0, 1), got {value!r}")
    if config.n_threads is not None and (
        isinstance(config.n_threads, bool)
        or not isinstance(config.n_threads, int | np.integer)
        or config.n_threads < 1
    ):
        raise ConfigError(f"n_threads must be None or an integer >= 1, got {config.n_threads!r}")
    check_positive(float(config.normal_tolerance), "normal_tolerance")
    check_positive(float(config.free_min_precision), "free_min_precision")
    if config.kernel not in KERNELS:
        raise ConfigError(f"kernel must be one of {', '.join(KERNELS)}; got {config.kernel!r}")
    if config.variance_scale not in VARIANCE_SCALES:
        raise ConfigError(
            f"variance_scale must be one of {', '.join(VARIANCE_SCALES)}; "
            f"got {config.variance_scale!r}"
        )
    if config.variance_quantile is not None:
        q = float(config.variance_quantile)
        if not (0.0 < q < 1.0):
            raise ConfigError(
                f"variance_quantile must be None or lie in (0, 1), got {config.variance_quantile!r}"
            )
        if config.variance_scale != "loo":
            raise ConfigError(
                f"variance_quantile needs variance_scale='loo' (it calibrates the "
                f"leave-one-touch-out scale), got variance_scale={config.variance_scale!r}; "
                f"valid: variance_scale='loo' with variance_quantile in (0, 1), or "
                f"variance_quantile=None"
            )
    if config.symmetry not in SYMMETRIES:
        raise ConfigError(
            f"symmetry must be one of {', '.join(SYMMETRIES)}; got {config.symmetry!r}"
        )
    if config.symmetry_acceptance not in SYMMETRY_ACCEPTANCES:
        raise ConfigError(
            f"symmetry_acceptance must be one of {', '.join(SYMMETRY_ACCEPTANCES)}; "
            f"got {config.symmetry_acceptance!r}"
        )
    if config.symmetry_candidates not in SYMMETRY_CANDIDATES:
        raise ConfigError(
            f"symmetry_candidates must be one of {', '.join(SYMMETRY_CANDIDATES)}; "
            f"got {config.symmetry_candidates!r}"
        )
    for name in ("symmetry_max_outliers", "symmetry_fallback_max_outliers"):
        if not (0.0 <= float(getattr(config, name)) <= 1.0):
            raise ConfigError(f"{name} must lie in [0, 1], got {getattr(config, name)!r}")
    if config.prior_mean not in ("zero", "sphere"):
        raise ConfigError(f"prior_mean must be 'zero' or 'sphere', got {config.prior_mean!r}")
