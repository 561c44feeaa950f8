"""MuJoCo's wrist force/torque readings in heftkit's sign convention.

A MuJoCo ``force``/``torque`` sensor pair at a site reports, in the site frame and about the
site, the wrench the site body's *parent* exerts on the site body's subtree: a held weight
reads ``+m g`` upward. heftkit's readings are the load **on the sensor** (the wrench the
subtree exerts on the parent), with the hand's own weight tared off, as a real F/T driver
with tool compensation reports it::

    f_heftkit = −f_mujoco − m_hand g_s
    τ_heftkit = −τ_mujoco − c_hand × m_hand g_s

(``g_s`` gravity in the sensor frame, ``m_hand`` and ``c_hand`` the mass and centre of mass
of the hand subtree past the sensor, in the sensor frame). A held object of mass m at c then
reads ``f = m g_s``, ``τ = c × m g_s``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["to_heftkit_wrench"]

Array = NDArray[np.float64]


def to_heftkit_wrench(
    force_mujoco_n: Array,
    torque_mujoco_nm: Array,
    gravity_sensor_mps2: Array,
    hand_mass_kg: float,
    hand_com_sensor_m: Array,
) -> tuple[Array, Array]:
    """heftkit's (f, τ) (3,), (3,) in N, N·m from MuJoCo's sensor values (3,), (3,).

    Parameters
    ----------
    force_mujoco_n, torque_mujoco_nm
        MuJoCo ``force`` and ``torque`` sensor values at the site, site frame (3,).
    gravity_sensor_mps2
        Gravity in the sensor frame (3,), m/s².
    hand_mass_kg
        Mass of the hand subtree past the sensor (tared off), kg.
    hand_com_sensor_m
        Its centre of mass in the sensor frame (3,), m.
    """
    hand_weight = hand_mass_kg * np.asarray(gravity_sensor_mps2, dtype=float)
    f = -np.asarray(force_mujoco_n, dtype=float) - hand_weight
    tau = -np.asarray(torque_mujoco_nm, dtype=float) - np.cross(hand_com_sensor_m, hand_weight)
    return f, tau
