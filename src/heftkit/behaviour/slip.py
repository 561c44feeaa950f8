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
has persisted that long. While EE2 holds a push (a watch started with its contact point:
after a push, or a guarded move that ended in contact), EE2's measured push and its torque
about EE1 are taken out of the reading first, as during a motion: a force-held push wanders
by a few N, which at a half-metre lever is more torque than a slip's. A slip during a
motion shows in no still reading; two more tests
catch it: :meth:`against_estimate` (the first reading after the motion against the torque
the current estimate predicts there) and :meth:`com_jump` (a new COM estimate far from the
previous one, in metres and in its standard deviations).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from heftkit.behaviour.config import SlipConfig
from heftkit.behaviour.robot import WrenchStream
from heftkit.behaviour.slip_change import persistent_change
from heftkit.behaviour.slip_evidence import SlipEvidence, _evidence
from heftkit.behaviour.slip_push import _carried_push, _compensation_slack, _push_in_ee1
from heftkit.behaviour.slip_turn import stream_turn_change
from heftkit.spatial import skew

__all__ = ["SlipEvidence", "SlipWatch"]

Array = NDArray[np.float64]

#: EE2's offset during a motion is taken from this share of its samples with the smallest
#: force (it moves free for most of a motion).
_QUIET_SHARE = 0.25
#: The prediction check confirms on the samples after this share of the reading, which a
#: kick's pulse (0.2 s) that filled its first samples has left.
_LATE_SHARE = 0.5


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
        self._push: list[Array] = []
        self._contact_m: Array | None = None
        self._steady: tuple[Array, Array] | None = None

    def reset(
        self,
        contact_point_m: Array | None = None,
        steady_load: tuple[Array, Array] | None = None,
    ) -> None:
        """Start a new watch (call after every motion of either hand).

        ``contact_point_m`` (3,) (EE1 frame, m): EE2 now holds a push there (None: EE2 is
        off the object, or its contact is not known). While it does, what EE2 measures is
        taken out of EE1's reading (as in :meth:`during_motion`): a force-controlled push
        wanders by a few N as the contact settles, and at a lever of half a metre that is
        more torque on EE1 than a slip's; the object's own load stays constant.

        ``steady_load``: EE1's force (3,) N and torque (3,) N·m (sensor frame) of the
        newest still reading at the present EE1 pose with EE2 off the object — the
        object's steady load. A change counts as slip only if it is one against that load
        too (while EE2 is off the object, and during motions, whose EE2 push is taken
        out): a kick whose pulse filled a watch's first samples made the return to the
        steady load after it read as a persistent change (seed 2, truss grasp 2: a
        ``motion`` alarm 11 s after a real slip ended the trial). None: no such reading
        (after a slip; after a wrist turn the trial gives the turn's samples after the
        wrist stopped, when the robot streamed them)."""
        self._t, self._f, self._tau, self._push = [], [], [], []
        self._steady = (
            None
            if steady_load is None
            else (
                np.asarray(steady_load[0], dtype=float),
                np.asarray(steady_load[1], dtype=float),
            )
        )

        self._contact_m = (
            None if contact_point_m is None else np.asarray(contact_point_m, dtype=float)
        )

    def feed(self, stream: WrenchStream) -> SlipEvidence | None:
        """Add a still stream to the current watch; the slip it shows, if any."""
        if not self.config.enabled:
            return None
        e1, e2 = stream.ee1, stream.ee2
        ok = (
            np.isfinite(stream.t_s)
            & np.all(np.isfinite(e1.force_n), axis=1)
            & np.all(np.isfinite(e1.torque_nm), axis=1)
        )
        f1, tau1 = e1.force_n[ok], e1.torque_nm[ok]
        push = np.zeros_like(f1)
        if self._contact_m is not None:
            for x in (e2.force_n, e1.quat_world_sensor_wxyz, e2.quat_world_sensor_wxyz):
                ok &= np.all(np.isfinite(x), axis=1)
            f1, tau1 = e1.force_n[ok], e1.torque_nm[ok]
            # EE2's bias stays in the push: constant, it cancels against the reference
            push = _push_in_ee1(stream, ok, e2.force_n[ok])
        self._t.append(stream.t_s[ok])
        self._f.append(f1)
        self._tau.append(tau1)
        self._push.append(push)
        return self._check()

    def _check(self) -> SlipEvidence | None:
        t = np.concatenate(self._t)
        if len(t) < 4:
            return None
        cfg = self.config
        f = np.vstack(self._f)
        tau = np.vstack(self._tau)
        extra_nm = np.zeros(len(t))
        extra_deg: Array | None = None
        if self._contact_m is not None:
            ref = t <= t[0] + cfg.reference_s
            push_ref = np.median(np.vstack(self._push)[ref], axis=0)
            lever = float(np.linalg.norm(self._contact_m))
            push = _carried_push(np.vstack(self._push), push_ref, f, t, ref, lever, cfg)
            f = f - push
            tau = tau - np.cross(self._contact_m, push)
            # the compensation is off by contact_point_tol_m in the lever and by
            # push_force_tol of the push; against the reference only the push's change
            # since then counts
            change = np.linalg.norm(push - push_ref, axis=1)
            extra_nm, extra_deg = _compensation_slack(change, lever, f[ref], cfg)
        steady = self._steady if self._contact_m is None else None
        return _evidence(
            persistent_change(
                t,
                f,
                tau,
                extra_nm,
                cfg,
                extra_deg,
                steady=steady,
                hold_kicks=self._contact_m is None,
            ),
            "stream",
        )

    def during_motion(
        self, stream: WrenchStream, contact_point_m: Array | None
    ) -> SlipEvidence | None:
        """A slip while the second hand moved (a guarded move, a push, a retract) and the
        holding wrist stayed still: ``stream`` is what the robot recorded during the motion.

        EE1 reads the gravity wrench plus EE2's push on the object; EE2 reads that push's
        reaction, so the push in EE1 is ``−R_ee1ᵀ R_ee2 f_ee2`` (EE2's offset taken from its
        quietest quarter of samples: it moves free for most of a motion), its torque about
        EE1
        ``p × f`` with ``p`` the motion's ``contact_point_m`` (3,) (EE1 frame, m; None: no
        contact), where EE2 reads more than ``free_force_n``. What is left is constant
        unless the object moved in the hand, and is judged like a still stream
        (:meth:`feed`) against a reference ``motion_lag_s`` back, the threshold raised by
        ``(contact_point_tol_m + push_force_tol · ‖p‖) · ‖f‖`` for the compensation's
        error. Returns the slip, if any, at
        the sample where it had persisted ``persist_s``."""
        cfg = self.config
        if not cfg.enabled:
            return None
        e1, e2 = stream.ee1, stream.ee2
        ok = np.isfinite(stream.t_s)
        for x in (e1.force_n, e1.torque_nm, e2.force_n, e1.quat_world_sensor_wxyz):
            ok &= np.all(np.isfinite(x), axis=1)
        ok &= np.all(np.isfinite(e2.quat_world_sensor_wxyz), axis=1)
        t = stream.t_s[ok]
        if len(t) < 4:
            return None
        f2 = e2.force_n[ok]
        ref = t <= t[0] + cfg.reference_s
        # EE2's offset (its bias, a few N): the median of its quietest samples — EE2 moves
        # free for most of a motion (a push's approach, a guarded move until the contact)
        size2 = np.linalg.norm(f2, axis=1)
        quiet = size2 <= np.quantile(size2, _QUIET_SHARE)
        offset = np.median(f2[quiet], axis=0)
        push = _push_in_ee1(stream, ok, f2 - offset)
        push_size = np.linalg.norm(push, axis=1)
        # EE2 touches nothing (its reading is its noise): compensating would only add that
        # noise, times the lever, to EE1's torque
        free = push_size <= cfg.free_force_n
        # ... and where taking the push out leaves EE1's force farther from its reference
        # than it was: EE2 reads its own tool (its weight turning in its frame as it
        # moves, its acceleration; 2-5 N on MuJoCo), not a push that EE1 carries too,
        # and that times the lever was a false slip (seed 0, chair g5: 0.9 N·m at 0.7 m)
        # (with a contact point: its lever is what makes that a torque)
        f_raw = e1.force_n[ok]
        if contact_point_m is not None:
            f_ref = np.median(f_raw[ref], axis=0)
            off_with = np.linalg.norm(f_raw - f_ref - push, axis=1)
            free |= off_with >= np.linalg.norm(f_raw - f_ref, axis=1)
        push[free] = 0.0
        push_size[free] = 0.0
        f1 = f_raw - push
        tau1 = e1.torque_nm[ok]
        lever = 0.0
        if contact_point_m is not None:
            p = np.asarray(contact_point_m, dtype=float)
            tau1 = tau1 - np.cross(p, push)
            lever = float(np.linalg.norm(p))
        extra_nm, extra_deg = _compensation_slack(push_size, lever, f1[ref], cfg)
        return _evidence(
            persistent_change(
                t,
                f1,
                tau1,
                extra_nm,
                cfg,
                extra_deg,
                lag_s=cfg.motion_lag_s,
                steady=self._steady,
            ),
            "motion",
        )

    def during_turn(
        self,
        stream: WrenchStream,
        mass_kg: float,
        com_m: Array,
        com_cov_m2: Array,
        gravity_world_mps2: Array,
        still_before: tuple[Array, Array] | None = None,
        force_before_n: Array | None = None,
    ) -> SlipEvidence | None:
        """A slip while the holding wrist turned: ``stream`` is what the robot recorded
        during the turn, with EE1's orientation at each sample.

        The torque change from the turn's start is ``c × m Δg_s`` (``Δg_s`` gravity's
        change in the sensor frame) for a rigid hold. The COM ``c`` is fitted from the
        estimate (``com_m`` (3,), ``com_cov_m2`` (3, 3) as its prior) and the turn's own
        samples up to ``turn_lag_s`` before each sample, and what the reading does beyond
        the fit is judged against the fit's spread (``[m Δg_s]× P [m Δg_s]×ᵀ`` plus a floor
        of ``(torque_change_nm / torque_sigmas)²`` per axis): a slip when its rolling median
        passes ``torque_change_nm`` and ``torque_sigmas`` in Mahalanobis distance for
        ``persist_s``, in one sense and without falling back (a kick or the wobble as the
        wrist stops are none) — :func:`heftkit.behaviour.slip_turn.turn_change`. Before the
        first turn the estimate does not know the COM along gravity; the turn's samples
        pin it (a slip in the first turn read as "another COM" against the estimate alone:
        MuJoCo stanchion g0 found 6.0 s late, truss g0 2.2 s).

        ``still_before``: the torque (3,) (N·m, the median of the still reading just before
        the turn, EE2 off the object) and gravity (3,) (m/s²) in the sensor frame at the
        turn's start pose. When given, the change is taken from it rather than from the
        stream's first ``reference_s``: a kick whose pulse fills those first samples made
        the object's return to its steady load after the pulse look like a persistent
        change (seed 3, chair grasp 5: a false alarm on the first 5° turn, the simulator
        recorded no slip); a whole still reading's median is not moved by a pulse of a
        fraction of its length. ``force_before_n`` (3,), N: that reading's force; samples
        whose force is more than ``max(kick_force_n, torque_sigmas · σ_f)`` off its weight
        turned with gravity are kicks (left out of the fit, holding a run; without it the
        offset is the turn's median).

        The object's inertia: with ``turn_inertia_radius_m`` > 0 the fit also takes
        ``J â`` (θ̈ from the stream's orientations, :func:`~heftkit.behaviour.slip_turn.
        inertial_regressor`), and a force off the weight by up to ``mass · radius · |θ̈|``
        is the COM's acceleration, no kick (MuJoCo's smooth 20° turn of stanchion g0 read
        3.8 N·m and ~19 N of it)."""
        if not self.config.enabled:
            return None
        found = stream_turn_change(
            stream,
            mass_kg,
            np.asarray(com_m, dtype=float),
            np.asarray(com_cov_m2, dtype=float),
            np.asarray(gravity_world_mps2, dtype=float),
            self.config,
            still_before=still_before,
            force_before_n=force_before_n,
        )
        if found is None:
            return None
        return SlipEvidence(found.t_s, found.onset_t_s, found.size_nm, float("nan"), "turn")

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
        floor of ``(torque_change_nm / torque_sigmas)²`` per axis) — and the median of the
        reading's second half disagrees the same way (a kick's pulse in the first samples
        has returned by then; the detection is at the reading's end)."""
        if not self.config.enabled:
            return None
        e1 = stream.ee1
        ok = np.all(np.isfinite(e1.torque_nm), axis=1) & np.all(np.isfinite(e1.force_n), axis=1)
        t = stream.t_s[ok]
        if len(t) < 3:
            return None
        first = t <= t[0] + self.config.prediction_s
        torque = e1.torque_nm[ok]
        w = mass_kg * np.asarray(gravity_sensor_mps2, dtype=float)
        pred = np.cross(com_m, w) + (0.0 if torque_bias_nm is None else torque_bias_nm)
        # τ = −[w]× c, so cov τ = [w]× Σ_c [w]×ᵀ.
        W = skew(w)
        floor = (self.config.torque_change_nm / self.config.torque_sigmas) ** 2
        cov = W @ com_cov_m2 @ W.T + floor * np.eye(3)

        def off(tau: Array) -> float | None:
            resid = tau - pred
            size = float(np.linalg.norm(resid))
            if size <= self.config.torque_change_nm:
                return None
            distance = float(np.sqrt(max(float(resid @ np.linalg.solve(cov, resid)), 0.0)))
            return size if distance > self.config.torque_sigmas else None

        size = off(np.median(torque[first], axis=0))
        if size is None:
            return None
        # ... and the median of the reading's second half too: a kick whose pulse fills the
        # first samples is no slip (seed 7, stanchion grasp 3: a false alarm, both
        # policies); the load after a slip during the motion stays off the prediction.
        late = t >= t[0] + _LATE_SHARE * (t[-1] - t[0])
        if off(np.median(torque[late], axis=0)) is None:
            return None
        return SlipEvidence(float(t[-1]), float(t[0]), size, float("nan"), "prediction")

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
