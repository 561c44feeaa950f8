"""The persistent change of a still load: the test inside every slip watch.

A slip moves the object's load on the holding wrist one way and leaves it there; a kick's
pulse returns and its wobble swings the torque back and forth; sensor drift is slow.
:func:`persistent_change` compares a rolling per-axis median of a still reading with its
first ``reference_s`` and reports the first change that persists (``persist_s``) in one
sense without falling back (:class:`ChangeRun`). :mod:`heftkit.behaviour.slip` wraps it in
the watches of still readings and motions, :mod:`heftkit.behaviour.slip_turn` uses
:class:`ChangeRun` for the residual of a wrist turn.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from heftkit.behaviour.config import SlipConfig

__all__ = ["ChangeRun", "PersistentChange", "angle_deg", "persistent_change", "step_spread"]

Array = NDArray[np.float64]

#: A rolling window is judged only when it holds at least this share of its samples.
MIN_WINDOW_FILL = 0.5
#: MAD → σ for normal noise.
_MAD_TO_SIGMA = 1.4826
#: A flagged torque change keeps its run going only while it points within this cosine of
#: the run's first change (a slip moves the load one way, a wobble swings it back).
_SAME_SENSE_COS = 0.5
#: ... and while it stays above this share of the run's largest change (a slip's load
#: stays where the object settled; a kick's falls back to its wobble, ~5 % of the pulse in
#: the simulator's model, while a slip under a kick keeps a sizeable share).
_RETURN_SHARE = 0.15


@dataclass(frozen=True)
class PersistentChange:
    """The first persistent change a still reading shows."""

    t_s: float
    """Time of the detection (the sample where the change had persisted), s."""
    onset_t_s: float
    """Time the persistent change began (first flagged sample), s."""
    torque_change_nm: float
    """Change of the smoothed torque from the reference at the detection, N·m."""
    gravity_turn_deg: float
    """Turn of the smoothed force direction from the reference at the detection, deg."""


class ChangeRun:
    """A run of flagged samples that keeps one sense and does not fall back."""

    def __init__(self, max_hold_s: float = 0.0) -> None:
        self.start_s: float = float("nan")
        self.sense = np.zeros(3)
        self.peak = 0.0
        self.max_hold_s = max_hold_s
        self.held_since_s: float = float("nan")

    def update(
        self,
        t_s: float,
        change: Array,
        size: float,
        flagged: bool,
        held: bool = False,
        moving: bool = False,
    ) -> float:
        """Add a sample; how long the run has lasted (s; −1 when there is none, or while
        ``held``: a sample pushed from outside holds a run that began before it, unable to
        end in a detection, instead of restarting or ending it — for at most
        ``max_hold_s`` in a row, a kick's pulse; a push that lasts is judged as before).
        A held sample's size still counts toward the run's largest change: after the
        pulse the change must keep ``_RETURN_SHARE`` of it — a slip's does, a kick's
        wobble (a run that began in the kick's own rise) does not (hand_truck 3, seed 0:
        a false alarm while the largest change was the rise's alone). A ``moving`` sample
        (the object accelerating in the hand, :mod:`.slip_turn`) holds a run going for as
        long as it lasts, its size counting toward the run's largest change, and starts
        none."""
        running = np.isfinite(self.start_s)
        if moving:
            if running:
                self.peak = max(self.peak, size)
            return -1.0
        if not held:
            self.held_since_s = float("nan")
        elif running:
            if not np.isfinite(self.held_since_s):
                self.held_since_s = t_s
            if t_s - self.held_since_s <= self.max_hold_s:
                self.peak = max(self.peak, size)
                return -1.0
        if flagged and running:
            swung = float(change @ self.sense) < _SAME_SENSE_COS * size
            if swung or size < _RETURN_SHARE * self.peak:
                running = False  # it swung round or fell back: a kick and its wobble
        if not flagged:
            self.start_s = float("nan")
            return -1.0
        if not running:
            self.start_s = t_s
            self.sense = change / size if size > 0 else np.zeros(3)
            self.peak = 0.0
        self.peak = max(self.peak, size)
        return t_s - self.start_s


def step_spread(x: Array) -> Array:
    """Robust σ (3,) of the successive differences of samples x (n, 3): 1.4826 × their MAD
    per axis (a difference of two samples has √2 × a sample's σ)."""
    steps = np.diff(x, axis=0)
    out: Array = _MAD_TO_SIGMA * np.median(np.abs(steps - np.median(steps, axis=0)), axis=0)
    return out


def persistent_change(
    t: Array,
    f: Array,
    tau: Array,
    extra_nm: Array,
    cfg: SlipConfig,
    extra_deg: Array | None = None,
    lag_s: float | None = None,
    steady: tuple[Array, Array] | None = None,
    hold_kicks: bool = False,
) -> PersistentChange | None:
    """The first persistent change of a still load (t (n,), f and τ (n, 3)): a rolling
    per-axis median's torque change above ``max(torque_change_nm, torque_sigmas · σ) +
    extra_nm`` (extra (n,), N·m) or force-direction turn above ``gravity_turn_deg +
    extra_deg`` (extra (n,), deg), held for ``persist_s`` *in one sense* and without
    falling back to under ``_RETURN_SHARE`` (15 %) of its largest size (a kick's pulse
    returns and its wobble swings the torque back and forth; a slip moves it one way and
    leaves it there).

    The change is taken from the stream's first ``reference_s``, or with ``lag_s`` from the
    ``reference_s`` ending ``lag_s`` before each sample (a long motion: slow drifts and
    settling stay out, a slip still shows for ``lag_s``). With ``steady`` (force (3,), torque
    (3,): the object's load before the stream), a sample is flagged only if its change
    against that load passes the same thresholds too: the stream's first samples may lie in
    a kick, the load before it does not. With ``hold_kicks`` (EE2 off the object), samples
    whose force differs from the reference's by more than ``max(kick_force_n,
    torque_sigmas · σ_f)`` (pushed from outside) hold a run already going (:class:`ChangeRun`)."""
    ref = t <= t[0] + cfg.reference_s
    if ref.sum() < 3 or t[-1] - t[0] <= cfg.reference_s:
        return None
    ref_tau = np.median(tau[ref], axis=0)
    ref_f = np.median(f[ref], axis=0)
    # the noise from successive differences: a slip's ramp or a settling wobble inside the
    # reference would inflate a spread about the median (and the threshold with it)
    sigma = step_spread(tau[ref]) / np.sqrt(2.0)
    threshold = max(cfg.torque_change_nm, cfg.torque_sigmas * float(np.linalg.norm(sigma)))
    sigma_f = step_spread(f[ref])
    kick_n = max(cfg.kick_force_n, cfg.torque_sigmas * float(np.linalg.norm(sigma_f)) / np.sqrt(2))
    dt = float(np.median(np.diff(t))) if len(t) > 1 else cfg.window_s
    need = max(1, int(MIN_WINDOW_FILL * cfg.window_s / max(dt, 1e-9)))
    lo = np.searchsorted(t, t - cfg.window_s, side="right")
    run = ChangeRun(cfg.persist_s)  # persist_s is longer than a kick's pulse
    for i in np.flatnonzero(~ref):
        if i + 1 - lo[i] < need:
            continue
        r_tau, r_f = ref_tau, ref_f
        if lag_s is not None and t[i] - lag_s > t[0] + cfg.reference_s:
            j0, j1 = np.searchsorted(t, [t[i] - lag_s - cfg.reference_s, t[i] - lag_s])
            if j1 - j0 >= need:
                r_tau = np.median(tau[j0:j1], axis=0)
                r_f = np.median(f[j0:j1], axis=0)
        change = np.median(tau[lo[i] : i + 1], axis=0) - r_tau
        d_tau = float(np.linalg.norm(change))
        turn = angle_deg(np.median(f[lo[i] : i + 1], axis=0), r_f)
        turn_limit = cfg.gravity_turn_deg + (
            0.0 if extra_deg is None else float(np.max(extra_deg[lo[i] : i + 1]))
        )
        tau_limit = threshold + float(np.max(extra_nm[lo[i] : i + 1]))
        flagged = d_tau > tau_limit or turn > turn_limit
        if flagged and steady is not None:
            off_tau = float(np.linalg.norm(np.median(tau[lo[i] : i + 1], axis=0) - steady[1]))
            off_turn = angle_deg(np.median(f[lo[i] : i + 1], axis=0), steady[0])
            flagged = off_tau > tau_limit or off_turn > turn_limit
        held = False
        if hold_kicks:
            pushed = float(np.linalg.norm(np.median(f[lo[i] : i + 1], axis=0) - r_f))
            held = pushed > kick_n
        if run.update(float(t[i]), change, d_tau, flagged, held) >= cfg.persist_s:
            return PersistentChange(float(t[i]), run.start_s, d_tau, turn)
    return None


def angle_deg(a: Array, b: Array) -> float:
    """The angle between vectors a and b (3,), degrees (0 if either is zero)."""
    na, nb = float(np.linalg.norm(a)), float(np.linalg.norm(b))
    if na == 0 or nb == 0:
        return 0.0
    c = float(np.clip(a @ b / (na * nb), -1.0, 1.0))
    return float(np.degrees(np.arccos(c)))
