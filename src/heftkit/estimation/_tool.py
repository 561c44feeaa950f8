"""Tool compensation: the hand between the sensor and the payload is always in the wrench.

The static model is linear in θ = (m, h = m·c, b_f, b_τ), and a rigid hand adds its own
``(m_hand, h_hand)`` to the measured (m, h): what the sensor sees is one rigid body, hand
plus payload. So the payload is the total minus the hand, in θ-space, exactly:

    θ_payload = θ_total − (m_hand, h_hand, 0, 0),   Cov_payload = Cov_total + Cov_hand,

with the hand's (m, h) known from a datasheet (zero covariance, or a stated std) or fitted
from a log taken with the hand empty (its posterior (m, h) block; that log's bias is its
own and is not used). The bias stays the total fit's.

A payload is reported in the frame the user asks: the sensor frame, or a hand / grasp frame
*H* at ``T_sensor_hand`` (``c_H = R_S_Hᵀ (c_S − p_S_H)``, ``Σ_H = R_S_Hᵀ Σ_S R_S_H``).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from heftkit._validation import as_array, check_positive
from heftkit.errors import InvalidValueError
from heftkit.estimation._linear_model import com_from_params
from heftkit.estimation._result import PayloadEstimate
from heftkit.spatial import Transform

__all__ = ["ToolModel", "com_in_frame", "subtract_tool"]


@dataclass(frozen=True)
class ToolModel:
    """Mass properties of the hand (tool) between the sensor and the payload.

    Build it from a datasheet (:meth:`from_mass_com`) or from an empty-hand estimate
    (:meth:`from_estimate`).
    """

    mass_kg: float
    """Hand mass, kg (≥ 0)."""
    com_sensor_m: NDArray[np.float64]
    """Hand COM in the sensor frame (3,), m."""
    mass_moment_cov: NDArray[np.float64] = field(default_factory=lambda: np.zeros((4, 4)))
    """Covariance (4, 4) of (m, m·c) of the hand (kg, kg·m); zeros for datasheet values."""
    source: str = "given"
    """Where the values came from (``"given"`` or ``"empty-hand log"``), for the report."""

    def __post_init__(self) -> None:
        check_positive(self.mass_kg, "ToolModel.mass_kg", allow_zero=True)
        object.__setattr__(self, "mass_kg", float(self.mass_kg))
        object.__setattr__(self, "com_sensor_m", as_array(self.com_sensor_m, (3,), "com_sensor_m"))
        cov = as_array(self.mass_moment_cov, (4, 4), "mass_moment_cov")
        cov = 0.5 * (cov + cov.T)
        if np.min(np.linalg.eigvalsh(cov)) < -1e-12 * max(1.0, float(np.max(np.abs(cov)))):
            raise InvalidValueError("ToolModel.mass_moment_cov must be positive semi-definite")
        object.__setattr__(self, "mass_moment_cov", cov)

    @classmethod
    def from_mass_com(
        cls,
        mass_kg: float,
        com_hand_m: ArrayLike,
        T_sensor_hand: Transform | None = None,
        *,
        mass_std_kg: float = 0.0,
        com_std_m: float = 0.0,
    ) -> ToolModel:
        """From datasheet values: mass (kg) and COM in the hand frame (3,), m, with the hand
        frame's pose in the sensor frame (identity if None); optional stds (kg, m) give a
        diagonal covariance, first order in (m, m·c)."""
        T = T_sensor_hand or Transform.identity()
        c = T.apply(as_array(com_hand_m, (3,), "com_hand_m"))
        check_positive(mass_std_kg, "mass_std_kg", allow_zero=True)
        check_positive(com_std_m, "com_std_m", allow_zero=True)
        # Cov(m, m c) to first order: J diag(σ_m², σ_c² I) Jᵀ with J = [[1, 0], [c, m I]].
        J = np.zeros((4, 4))
        J[0, 0] = 1.0
        J[1:, 0] = c
        J[1:, 1:] = mass_kg * np.eye(3)
        cov = J @ np.diag([mass_std_kg**2] + [com_std_m**2] * 3) @ J.T
        return cls(mass_kg, c, cov, "given")

    @classmethod
    def from_estimate(cls, empty_hand: PayloadEstimate) -> ToolModel:
        """From the estimate of a log taken with the hand empty (its θ posterior)."""
        if empty_hand.theta is None or empty_hand.theta_cov is None:
            raise InvalidValueError(
                "an empty-hand estimate needs its θ posterior (fit with JointPayloadEstimator)"
            )
        if not empty_hand.mass_kg > 0:
            raise InvalidValueError(
                f"the empty-hand log gives mass {empty_hand.mass_kg:.4g} kg; a hand has mass "
                "> 0 (is the log of the empty hand, with the sensor's sign convention?)"
            )
        return cls(
            empty_hand.mass_kg,
            empty_hand.com_m,
            empty_hand.theta_cov[:4, :4],
            "empty-hand log",
        )

    @property
    def mass_moment(self) -> NDArray[np.float64]:
        """(m, m·c) of the hand (4,), kg and kg·m."""
        return np.concatenate([[self.mass_kg], self.mass_kg * self.com_sensor_m])


def subtract_tool(total: PayloadEstimate, tool: ToolModel) -> PayloadEstimate:
    """The payload alone: ``total`` (hand + payload, sensor frame) minus the hand.

    Needs ``total.theta`` (a :class:`~heftkit.estimation.JointPayloadEstimator` or least
    squares fit). The result's mass, COM and their covariance come from the subtracted θ;
    bias, counts and diagnostics are the total fit's; a warning says what was subtracted.

    Raises
    ------
    InvalidValueError
        Without θ, or if the payload's mass is not positive (the hand model is wrong, or
        there is no payload).
    """
    if total.theta is None or total.theta_cov is None:
        raise InvalidValueError("tool compensation needs the estimate's θ posterior")
    theta = total.theta.copy()
    cov = total.theta_cov.copy()
    theta[:4] -= tool.mass_moment
    cov[:4, :4] += tool.mass_moment_cov
    mass = float(theta[0])
    if not mass > 0:
        raise InvalidValueError(
            f"after subtracting the hand ({tool.mass_kg:.4g} kg, {tool.source}) the payload's "
            f"mass is {mass:.4g} kg (total {total.mass_kg:.4g} kg): no payload, or the hand "
            "model is wrong"
        )
    com, com_cov = com_from_params(theta, cov)
    note = (
        f"hand subtracted ({tool.source}): {tool.mass_kg:.4g} kg at "
        f"{np.array2string(tool.com_sensor_m, precision=4)} m in the sensor frame"
    )
    return replace(
        total,
        mass_kg=mass,
        mass_std_kg=float(np.sqrt(cov[0, 0])),
        com_m=com,
        com_cov_m2=com_cov,
        theta=theta,
        theta_cov=cov,
        warnings=(*total.warnings, note),
    )


def com_in_frame(
    estimate: PayloadEstimate, T_sensor_frame: Transform
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The COM (3,) and its covariance (3, 3) in a frame *F* at ``T_sensor_frame``, m, m².

    ``c_F = R_S_Fᵀ (c_S − p_S_F)``, ``Σ_F = R_S_Fᵀ Σ_S R_S_F``.
    """
    T_frame_sensor = T_sensor_frame.inverse()
    R = T_frame_sensor.rotation_matrix
    return T_frame_sensor.apply(estimate.com_m), R @ estimate.com_cov_m2 @ R.T
