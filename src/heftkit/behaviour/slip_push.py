"""EE2's push in the holding wrist's reading, for the slip watch (:mod:`heftkit.behaviour.slip`).

While EE2 holds a push, or moves on the object, EE1 reads the object's load plus that push;
the watch takes the push out before it looks for a slip. This module turns EE2's reading
into the push in EE1's frame (:func:`_push_in_ee1`), falls back on the push EE1 itself
carries when EE2's reading cannot be trusted (:func:`_carried_push`), and bounds what the
compensation may be off by (:func:`_compensation_slack`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import median_filter
from scipy.spatial.transform import Rotation

from heftkit.behaviour.config import SlipConfig
from heftkit.behaviour.robot import WrenchStream
from heftkit.behaviour.slip_change import step_spread

__all__: list[str] = []

Array = NDArray[np.float64]

#: Smallest EE1 load the force-direction tolerance is taken against, N.
_TINY_N = 1e-9
#: Smallest lever a torque tolerance is turned into a force with, m.
_TINY_M = 1e-9
#: Smallest sample spacing a window is counted in samples with, s.
_TINY_S = 1e-9


def _push_in_ee1(stream: WrenchStream, ok: NDArray[np.bool_], f_ee2: Array) -> Array:
    """EE2's push on the object in EE1's sensor frame (n, 3), N: ``−R_ee1ᵀ R_ee2 f_ee2``
    (EE2 reads the push's reaction) at the samples ``ok`` of ``stream``."""
    R1 = Rotation.from_quat(stream.ee1.quat_world_sensor_wxyz[ok], scalar_first=True)
    R2 = Rotation.from_quat(stream.ee2.quat_world_sensor_wxyz[ok], scalar_first=True)
    out: Array = -R1.inv().apply(R2.apply(f_ee2))
    return out


def _carried_push(
    push_n: Array,
    push_ref_n: Array,
    f1_n: Array,
    t_s: Array,
    ref: NDArray[np.bool_],
    lever_m: float,
    cfg: SlipConfig,
) -> Array:
    """EE2's push (n, 3) in EE1's frame, N, while EE2's reading of it can be trusted, else
    the push EE1 carries at every sample: the reference's push ``push_ref_n`` (3,) plus the
    change of EE1's raw force ``f1_n`` (n, 3) at the times ``t_s`` (n,) since its reference
    (``ref`` (n,) marks the reference's samples), smoothed over ``window_s``. A slip turns
    the object in the hand but leaves EE1's force as it was (the weight in a still sensor
    frame, plus the push), so that change is the push's. EE2's reading is not trusted once
    the two changes differ, at any sample, by more than ``torque_sigmas`` σ of EE1's force
    noise, or than what makes ``torque_change_nm`` at the contact's lever ``lever_m`` (m)
    if that is more: EE2 then reads its own tool ringing on the contact, not a push the
    object passes to the hand (MuJoCo pallet g0, seed 0, clean: EE2 held on its last touch
    read 2.5-15 N from sample to sample while EE1's force moved 3 N, and the "compensated"
    torque, that swing times a 0.5 m lever, was a 7 N·m false slip)."""
    change = push_n - push_ref_n
    f_ref = np.median(f1_n[ref], axis=0)
    f_change = f1_n - f_ref
    # EE1's own noise: EE2's spread would count its ringing as noise
    sigma_n = float(np.linalg.norm(step_spread(f1_n[ref]))) / np.sqrt(2.0)
    gate_n = max(cfg.torque_sigmas * sigma_n, cfg.torque_change_nm / max(lever_m, _TINY_M))
    if not np.any(np.linalg.norm(change - f_change, axis=1) > gate_n):
        return push_n
    # one reading EE1 does not carry and EE2's whole stream is suspect: a mix of the two
    # estimates, sample by sample, would itself swing the compensated torque. EE1's force
    # is smoothed over ``window_s`` first (a held push settles slowly; its noise times the
    # lever would raise the torque threshold past a slip's change)
    size = max(1, round(cfg.window_s / max(float(np.median(np.diff(t_s))), _TINY_S)))
    smooth = median_filter(f1_n, size=(size, 1), mode="nearest")
    out: Array = push_ref_n + smooth - f_ref
    return out


def _compensation_slack(
    push_n: Array, lever_m: float, f_ref_n: Array, cfg: SlipConfig
) -> tuple[Array, Array]:
    """What taking a push of size ``push_n`` (n,) out of EE1's reading may be off by: the
    contact point by ``contact_point_tol_m`` and the push by ``push_force_tol`` of itself.

    Returns the extra torque threshold (n,), N·m, and the extra force-direction turn (n,),
    degrees, against the reference load ``f_ref_n`` (m, 3)."""
    extra_nm = (cfg.contact_point_tol_m + cfg.push_force_tol * lever_m) * push_n
    weight = max(float(np.median(np.linalg.norm(f_ref_n, axis=1))), _TINY_N)
    extra_deg = np.degrees(np.arctan(cfg.push_force_tol * push_n / weight))
    return extra_nm, extra_deg
