"""In-hand slip detection from the holding wrist's F/T stream (beyond the paper).

While the wrist is still, the load an object puts on the EE1 sensor is constant: ``f = m g_s``,
``τ = c × m g_s`` (bias and noise aside). A slip turns or shifts the object in the hand, so
the COM in the sensor frame ``c`` moves and ``τ`` changes (and, if the hand turns with the
object, the measured gravity direction ``f/‖f‖`` turns too) -- and the change *persists*.
A kick also changes the reading, but briefly, and returns; sensor drift changes it slowly.

:class:`SlipWatch` keeps one *watch* per still period (the behaviour calls :meth:`reset`
after every motion) and, for each sample, compares a rolling per-axis median of the reading
(``SlipConfig.window_s``, longer than a kick's wobble period) with the median of the watch's
first ``reference_s``: a torque change above ``max(torque_change_nm, torque_sigmas · σ_τ √3)``
(σ_τ the stream's own per-axis noise) or a turn of the force direction above
``gravity_turn_deg``, held for ``persist_s``, is a slip, detected at the sample where it
has persisted that long. A slip during a motion shows in no still reading; two more tests
catch it: :meth:`against_estimate` (the first reading after the motion against the torque
the current estimate predicts there) and :meth:`com_jump` (a new COM estimate far from the
previous one, in metres and in its standard deviations).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from heftkit.behaviour.config import SlipConfig
from heftkit.behaviour.robot import WrenchStream

__all__ = ["SlipEvidence", "SlipWatch"]

Array = NDArray[np.float64]

#: A rolling window is judged only when it holds at least this share of its samples.
_MIN_WINDOW_FILL = 0.5
#: MAD → σ for normal noise.
_MAD_TO_SIGMA = 1.4826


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
    """``"stream"`` (within a still reading), ``"prediction"`` (the first reading after a
    motion against the estimate), ``"fit_rejects"`` (the payload fit dropped the newest
    dwell) or ``"com_jump"`` (between estimates)."""


class SlipWatch:
    """Watch the EE1 stream for slips (see the module docstring).

    Parameters
    ----------
    config
        Thresholds and windows.
    """

    def __init__(self, config: SlipConfig) -> None:
        self.config = config
        self._t: list[Array] = []
        self._f: list[Array] = []
        self._tau: list[Array] = []

    def reset(self) -> None:
        """Start a new watch (call after every motion of either hand)."""
        self._t, self._f, self._tau = [], [], []

    def feed(self, stream: WrenchStream) -> SlipEvidence | None:
        """Add a still stream to the current watch; the slip it shows, if any."""
        if not self.config.enabled:
            return None
        e1 = stream.ee1
        ok = (
            np.isfinite(stream.t_s)
            & np.all(np.isfinite(e1.force_n), axis=1)
            & np.all(np.isfinite(e1.torque_nm), axis=1)
        )
        self._t.append(stream.t_s[ok])
        self._f.append(e1.force_n[ok])
        self._tau.append(e1.torque_nm[ok])
        return self._check()

    def _check(self) -> SlipEvidence | None:
        cfg = self.config
        t = np.concatenate(self._t)
        if len(t) < 4:
            return None
        f, tau = np.vstack(self._f), np.vstack(self._tau)
        ref = t <= t[0] + cfg.reference_s
        if ref.sum() < 3 or t[-1] - t[0] <= cfg.reference_s:
            return None
        ref_tau = np.median(tau[ref], axis=0)
        ref_f = np.median(f[ref], axis=0)
        sigma = _MAD_TO_SIGMA * np.median(np.abs(tau[ref] - ref_tau), axis=0)
        threshold = max(cfg.torque_change_nm, cfg.torque_sigmas * float(np.linalg.norm(sigma)))
        dt = float(np.median(np.diff(t))) if len(t) > 1 else cfg.window_s
        need = max(1, int(_MIN_WINDOW_FILL * cfg.window_s / max(dt, 1e-9)))
        run_start: float | None = None
        for i in np.flatnonzero(~ref):
            win = (t > t[i] - cfg.window_s) & (t <= t[i])
            if win.sum() < need:
                continue
            d_tau = float(np.linalg.norm(np.median(tau[win], axis=0) - ref_tau))
            turn = _angle_deg(np.median(f[win], axis=0), ref_f)
            if d_tau > threshold or turn > cfg.gravity_turn_deg:
                run_start = float(t[i]) if run_start is None else run_start
                if t[i] - run_start >= cfg.persist_s:
                    return SlipEvidence(float(t[i]), run_start, d_tau, turn, "stream")
            else:
                run_start = None
        return None

    def against_estimate(
        self,
        stream: WrenchStream,
        mass_kg: float,
        com_m: Array,
        com_cov_m2: Array,
        torque_bias_nm: Array | None,
        gravity_sensor_mps2: Array,
    ) -> SlipEvidence | None:
        """A slip that happened during a motion: the first still reading after it (median
        of its first ``prediction_s``) against the torque the current estimate predicts at
        the new orientation, ``τ = c × m g_s + b_τ``. A slip when the difference exceeds
        the torque threshold *and* its Mahalanobis distance exceeds ``torque_sigmas`` under
        the prediction's own spread (the COM covariance mapped through ``m [g_s]×``, plus a
        floor of ``(torque_change_nm / torque_sigmas)²`` per axis)."""
        if not self.config.enabled:
            return None
        e1 = stream.ee1
        ok = np.all(np.isfinite(e1.torque_nm), axis=1) & np.all(np.isfinite(e1.force_n), axis=1)
        t = stream.t_s[ok]
        if len(t) < 3:
            return None
        first = t <= t[0] + self.config.prediction_s
        tau = np.median(e1.torque_nm[ok][first], axis=0)
        w = mass_kg * np.asarray(gravity_sensor_mps2, dtype=float)
        pred = np.cross(com_m, w) + (0.0 if torque_bias_nm is None else torque_bias_nm)
        resid = tau - pred
        size = float(np.linalg.norm(resid))
        if size <= self.config.torque_change_nm:
            return None
        # τ = −[w]× c, so cov τ = [w]× Σ_c [w]×ᵀ.
        W = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
        floor = (self.config.torque_change_nm / self.config.torque_sigmas) ** 2
        cov = W @ com_cov_m2 @ W.T + floor * np.eye(3)
        distance = float(np.sqrt(max(float(resid @ np.linalg.solve(cov, resid)), 0.0)))
        if distance <= self.config.torque_sigmas:
            return None
        t_det = float(t[first][-1])
        return SlipEvidence(t_det, float(t[0]), size, float("nan"), "prediction")

    def inconsistent_dwell(self, used_fraction: float, t_s: float) -> SlipEvidence | None:
        """A slip when the payload fit rejected most of the newest dwell (a slip at the
        start of a dwell leaves it inconsistent with the others: the robust fit drops it
        rather than move the COM)."""
        if not self.config.enabled or used_fraction >= self.config.min_dwell_used:
            return None
        return SlipEvidence(t_s, t_s, float("nan"), float("nan"), "fit_rejects")

    def com_jump(
        self,
        com_before_m: Array,
        cov_before_m2: Array,
        com_after_m: Array,
        t_s: float,
        cov_after_m2: Array | None = None,
    ) -> SlipEvidence | None:
        """A slip when the COM estimate moved more than ``com_jump_m`` *and* more than
        ``com_jump_sigmas`` standard deviations along the jump, of both estimates together
        (``cov_before_m2 + cov_after_m2``; the earlier one's alone when the later is not
        given). A later estimate that lost what an earlier dwell showed (its std along the
        jump back to metres, e.g. when the robust fit rejects a tilted dwell's settling
        samples) is consistent with the earlier one, not a slip."""
        if not self.config.enabled:
            return None
        jump = np.asarray(com_after_m, dtype=float) - np.asarray(com_before_m, dtype=float)
        size = float(np.linalg.norm(jump))
        if size <= self.config.com_jump_m:
            return None
        u = jump / size
        cov = np.asarray(cov_before_m2, dtype=float)
        if cov_after_m2 is not None:
            cov = cov + np.asarray(cov_after_m2, dtype=float)
        std = float(np.sqrt(max(float(u @ cov @ u), 0.0)))
        if size <= self.config.com_jump_sigmas * std:
            return None
        return SlipEvidence(t_s, t_s, float("nan"), float("nan"), "com_jump")


def _angle_deg(a: Array, b: Array) -> float:
    na, nb = float(np.linalg.norm(a)), float(np.linalg.norm(b))
    if na == 0 or nb == 0:
        return 0.0
    c = float(np.clip(a @ b / (na * nb), -1.0, 1.0))
    return float(np.degrees(np.arccos(c)))
