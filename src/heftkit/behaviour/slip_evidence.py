"""A detected slip (:class:`SlipEvidence`), as the slip watch (:mod:`heftkit.behaviour.slip`)
reports it."""

from __future__ import annotations

from dataclasses import dataclass

from heftkit.behaviour.slip_change import PersistentChange

__all__ = ["SlipEvidence"]


@dataclass(frozen=True)
class SlipEvidence:
    """A detected slip."""

    t_s: float
    """Robot-clock time of the detection, s."""
    onset_t_s: float
    """Time the persistent change began (first flagged sample), s."""
    torque_change_nm: float
    """Change of the smoothed EE1 torque from the reference, N·m."""
    gravity_turn_deg: float
    """Turn of the smoothed force direction from the reference, deg."""
    source: str
    """``"stream"`` (within a still reading), ``"motion"`` (in the readings a motion of
    the second hand recorded), ``"turn"`` (in those of a wrist turn), ``"prediction"``
    (the first reading after a turn against the estimate), ``"fit_rejects"`` (the payload
    fit dropped the newest dwell) or ``"com_jump"`` (between estimates)."""


def _evidence(change: PersistentChange | None, source: str) -> SlipEvidence | None:
    """A still reading's persistent change as slip evidence from ``source``."""
    if change is None:
        return None
    return SlipEvidence(
        change.t_s, change.onset_t_s, change.torque_change_nm, change.gravity_turn_deg, source
    )
