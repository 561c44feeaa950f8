"""Where to turn the wrist next: the dwell pose with the largest expected information gain.

A dwell of n samples at sensor orientation R adds the information ``n A(g_s)ᵀ W A(g_s)``
to the posterior of θ = (m, m·c, b_f, b_τ), with ``g_s = Rᵀ (0, 0, −g)``; because the
model is linear-Gaussian the posterior covariance after the dwell is known before moving.
The expected information gain about the COM is

    EIG = ½ log det Σ_c − ½ log det Σ_c',

the mutual information between the COM and the new data (Lindley, *Ann. Math. Stat.*
1956; Chaloner & Verdinelli, *Stat. Sci.* 1995 for the linear-Gaussian case). Candidates
tilt the reference orientation about horizontal world axes, up to ``max_tilt_deg``; a
rotation about the vertical leaves ``g_s`` unchanged and so teaches nothing.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from heftkit._validation import as_array, check_positive_fields
from heftkit.errors import ConfigError
from heftkit.estimation._linear_model import com_from_params, design_matrices, information
from heftkit.estimation._result import PayloadEstimate
from heftkit.estimation._samples import WORLD_GRAVITY_DIRECTION

__all__ = ["NextPoseConfig", "PoseProposal", "propose_from_estimate", "propose_next_pose"]


@dataclass(frozen=True)
class NextPoseConfig:
    """Candidate set and the size of the next dwell."""

    max_tilt_deg: float = 35.0
    """Largest tilt of a candidate from the reference orientation, deg."""
    tilt_step_deg: float = 5.0
    """Spacing of candidate tilts, deg."""
    azimuth_step_deg: float = 15.0
    """Spacing of candidate tilt axes in azimuth, deg."""
    n_samples: int = 200
    """Samples the next dwell will give (e.g. 2 s at 100 Hz), unless the estimate says."""
    force_noise_n: float = 0.3
    """Force noise σ_f, N, unless the estimate carries its own."""
    torque_noise_nm: float = 0.02
    """Torque noise σ_τ, N·m, unless the estimate carries its own."""

    def __post_init__(self) -> None:
        if not 0 < self.max_tilt_deg <= 90:
            raise ConfigError(
                f"NextPoseConfig.max_tilt_deg must be in (0, 90], got {self.max_tilt_deg}"
            )
        check_positive_fields(
            self, "tilt_step_deg", "azimuth_step_deg", "force_noise_n", "torque_noise_nm"
        )
        if self.n_samples < 1:
            raise ConfigError(f"NextPoseConfig.n_samples must be >= 1, got {self.n_samples}")


@dataclass(frozen=True)
class PoseProposal:
    """One candidate dwell pose and what it is expected to teach."""

    quat_world_sensor_wxyz: NDArray[np.float64]
    """Sensor orientation to move to, unit quaternion (w, x, y, z), sensor in world."""
    tilt_deg: float
    """Tilt from the reference orientation, deg."""
    tilt_axis_world: NDArray[np.float64]
    """Horizontal world axis of the tilt (3,)."""
    expected_info_gain_nats: float
    """Expected information gain about the COM, nats."""
    com_std_after_m: NDArray[np.float64]
    """Predicted posterior std of the COM along the sensor axes after the dwell (3,), m."""

    def to_json_dict(self) -> dict[str, object]:
        return {
            "quat_world_sensor_wxyz": self.quat_world_sensor_wxyz.tolist(),
            "tilt_deg": self.tilt_deg,
            "tilt_axis_world": self.tilt_axis_world.tolist(),
            "expected_info_gain_nats": self.expected_info_gain_nats,
            "com_std_after_m": self.com_std_after_m.tolist(),
        }


def propose_next_pose(
    theta: NDArray[np.float64],
    theta_cov: NDArray[np.float64],
    reference_quat_wxyz: NDArray[np.float64],
    *,
    gravity_mps2: float,
    config: NextPoseConfig | None = None,
) -> list[PoseProposal]:
    """Rank candidate dwell poses by expected information gain about the COM (best first).

    Parameters
    ----------
    theta, theta_cov
        Current posterior of θ (p,), (p, p); p = 10 with bias, 4 without.
    reference_quat_wxyz
        Orientation the tilts are measured from (w, x, y, z), sensor in world.
    gravity_mps2
        Gravity magnitude, m/s².
    """
    cfg = config or NextPoseConfig()
    p = theta.shape[0]
    if p not in (4, 10):
        raise ConfigError(f"theta must have 4 or 10 entries, got {p}")
    cov = as_array(theta_cov, (p, p), "theta_cov")
    R_ref = Rotation.from_quat(
        as_array(reference_quat_wxyz, (4,), "reference_quat_wxyz"), scalar_first=True
    )
    tilts = np.arange(0.0, cfg.max_tilt_deg + 1e-9, cfg.tilt_step_deg)
    azimuths = np.deg2rad(np.arange(0.0, 360.0, cfg.azimuth_step_deg))
    cands: list[tuple[float, NDArray[np.float64], Rotation]] = [
        (0.0, np.array([1.0, 0.0, 0.0]), R_ref)
    ]
    for tilt in tilts[tilts > 0]:
        for az in azimuths:
            axis = np.array([np.cos(az), np.sin(az), 0.0])
            cands.append((float(tilt), axis, Rotation.from_rotvec(np.deg2rad(tilt) * axis) * R_ref))
    rots = Rotation.concatenate([c[2] for c in cands])
    g_s = gravity_mps2 * rots.inv().apply(WORLD_GRAVITY_DIRECTION)
    A = design_matrices(g_s, p == 10)
    W = np.array([cfg.force_noise_n**-2] * 3 + [cfg.torque_noise_nm**-2] * 3)
    prec = np.linalg.inv(0.5 * (cov + cov.T))
    _, com_cov = com_from_params(theta, cov)
    logdet0 = np.linalg.slogdet(com_cov)[1]
    out = []
    for k, (tilt, axis, rot) in enumerate(cands):
        info, _ = information(A[k : k + 1], None, W * cfg.n_samples)
        post = np.linalg.inv(prec + info)
        _, c_after = com_from_params(theta, post)
        eig = 0.5 * (logdet0 - np.linalg.slogdet(c_after)[1])
        out.append(
            PoseProposal(
                quat_world_sensor_wxyz=np.asarray(rot.as_quat(scalar_first=True)),
                tilt_deg=tilt,
                tilt_axis_world=axis,
                expected_info_gain_nats=float(eig),
                com_std_after_m=np.sqrt(np.clip(np.diag(c_after), 0.0, None)),
            )
        )
    out.sort(key=lambda prop: -prop.expected_info_gain_nats)
    return out


def propose_from_estimate(
    estimate: PayloadEstimate, config: NextPoseConfig | None = None
) -> list[PoseProposal]:
    """:func:`propose_next_pose` from an estimate (fitted, or read back from EST.json).

    Uses the full posterior of θ (``estimate.theta``, ``estimate.theta_cov``) and, from
    ``estimate.diagnostics``, the noise levels, the dwell size and the first dwell's
    orientation; with an estimate from elsewhere (contract fields only) it falls back to
    θ = (m, m·c) with the COM covariance and the mass std taken as independent, the
    configured noise and dwell size, and the identity orientation.

    Parameters
    ----------
    estimate
        The current payload estimate.
    config
        Candidate set; its noise levels and dwell size are used only where the estimate
        carries none.

    Returns
    -------
    list of PoseProposal
        Candidates, best first.
    """
    cfg = config or NextPoseConfig()
    if estimate.theta is not None and estimate.theta_cov is not None:
        theta, cov = estimate.theta, estimate.theta_cov
    else:
        m, c, sm = estimate.mass_kg, estimate.com_m, estimate.mass_std_kg
        theta = np.concatenate([[m], m * c])
        cov = np.zeros((4, 4))
        cov[0, 0] = sm**2
        cov[0, 1:] = cov[1:, 0] = sm**2 * c
        cov[1:, 1:] = m**2 * estimate.com_cov_m2 + sm**2 * np.outer(c, c)
    diag = estimate.diagnostics
    ref = np.array([1.0, 0, 0, 0])
    if diag is not None:
        cfg = replace(
            cfg,
            n_samples=max(int(diag.samples_per_dwell), 1),
            force_noise_n=diag.force_noise_n,
            torque_noise_nm=diag.torque_noise_nm,
        )
        if diag.n_dwell:
            ref = diag.dwell_quats_wxyz[0]
    return propose_next_pose(theta, cov, ref, gravity_mps2=estimate.gravity_mps2, config=cfg)
