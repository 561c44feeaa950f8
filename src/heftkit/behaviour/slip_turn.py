"""The slip watch during a wrist turn: a change of the COM in the hand, tested against the
COM the turn's own readings pin down.

While the wrist turns, a rigid hold reads ``τ(t) = c × m g_s(t) + b_τ`` (``g_s`` gravity in
the sensor frame, from EE1's orientation; ``b_τ`` the sensor's torque bias). Taken from the
still reading just before the turn (``τ₀`` at ``g₀``), the bias drops out:

    y(t) = τ(t) − τ₀ = c × m (g_s(t) − g₀) = A(t) c,   A(t) = −[m (g_s(t) − g₀)]×.

The estimate before the first turn knows ``c`` across gravity but not along it (the lift is
one orientation): a prediction from it alone has a spread that grows with the turn along
the one direction a slip driven by the turn's own moment also takes, and a slip in the
first turn read as "another COM" until the second turn (MuJoCo, issue 10: stanchion g0 found
6.0 s late, truss g0 2.2 s). But once gravity has turned in the sensor frame the readings
are over-determined: each sample adds three equations in the same three unknowns. So
:func:`turn_change` fits ``c`` from the estimate (its mean and covariance as a Gaussian
prior) and the turn's samples up to ``turn_lag_s`` before each sample (weighted least squares,
information form, one 3 × 3 solve per sample), and tests the sample's rolling median
residual ``y − A c`` against the fit's own prediction spread ``[w]× P [w]×ᵀ`` plus the noise
floor — ``P`` scaled up by the fit's own misfit (mean squared residual of the fitted
samples over the floor², when above 1: a model error at the turn's start, e.g. a wobble
left from the motion before, would otherwise make the fit too sure of the height). A
rigid hold keeps the residual at the noise; a slip steps it away and keeps it there.
While a run of evidence goes the fit takes no new samples, so a slip's own samples never
enter the COM they are judged against; the lag (≥ the smoothing window) keeps the
judged window's samples out of the fit, and is short so the height is pinned soon after
the turn starts. A slip in the first ~20 % of a small turn's time (gravity turned by under
~2°: nothing has shown the height yet) is found later, ~0.55 s (tests/behaviour/
test_slip_turn.py). It needs the robot to stream the turn (the statics simulator and,
since session 8, the MuJoCo robot do).

A real turn also loads the sensor with the torque that accelerates the object,
``−J θ̈ â`` (θ̈ the turn's angular acceleration about its axis â): with ``inertia`` the
fit takes ``j = J â`` as three more unknowns (:func:`inertial_regressor`; prior zero,
spread ``mass · SlipConfig.turn_inertia_radius_m²``), and ``turn_inertia_tol`` of the
fitted ``B j`` joins the spread (the rigid body is a model: a soft hand and a servo lag
the acceleration). On a quasi-static robot θ̈ is zero mid-turn and the term is idle.

Kicks (the statics simulator's pulses) push the force off the weight: samples whose force
is more than ``max(kick_force_n, …)`` off ``m g_s(t)`` plus the offset before the turn are
left out of the fit and hold a run going instead of ending or restarting it
(:class:`heftkit.behaviour.slip_change.ChangeRun`), like a still reading's kicks. The wobble as the
wrist stops swings the residual back and forth and falls back: no run survives it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from heftkit.behaviour.config import SlipConfig
from heftkit.behaviour.robot import WrenchStream
from heftkit.behaviour.slip_change import MIN_WINDOW_FILL, ChangeRun, step_spread
from heftkit.spatial import skew

__all__ = ["TurnChange", "inertial_regressor", "stream_turn_change", "turn_change"]

Array = NDArray[np.float64]

#: Smallest sample spacing the window fill is counted with, s (guards a zero spacing).
_MIN_DT_S = 1e-9
#: Eigenvalues of the prior COM covariance are clipped to at least this, m² (a COM axis
#: the estimate claims to know exactly is still only known to a tenth of a millimetre).
_MIN_PRIOR_VAR_M2 = 1e-8


@dataclass(frozen=True)
class TurnChange:
    """The first persistent change a turn shows."""

    t_s: float
    """Time of the detection (the sample where the change had persisted), s."""
    onset_t_s: float
    """Time the run of evidence began, s."""
    size_nm: float
    """Size of the smoothed residual at the detection, N·m."""


def inertial_regressor(t: Array, rotvec_m: Array) -> Array | None:
    """The torque a turn's angular acceleration needs, as a linear map of ``j = J â``.

    ``rotvec_m`` (n, 3) is EE1's rotation from a fixed orientation at each sample (sensor
    frame, rad; a turn about a fixed axis â of EE1, ``θ(t) â``), ``t`` (n,) the times, s.
    Euler's equation about the sensor origin (which the turn holds still) in the sensor
    frame, where the held object is fixed: the object needs ``J θ̈ â + θ̇² â × J â``, which
    the sensor reads with the opposite sign. Only the first term is taken, ``B(t) j`` with
    ``B = −θ̈ I`` (n, 3, 3): all three components of ``j``, since an inertia's cross terms
    put part of it across the axis (MuJoCo chair g0, a 20° turn about x: 9.2 kg·m² along
    it and ±4 N·m across it, which a fit along the axis alone read as a slip). The
    centripetal term is small at a probe turn's rates (``θ̇² ≤ 0.4`` against ``θ̈`` up to
    1.5 s⁻² on MuJoCo) and constant while the wrist turns steadily, where it let the fit
    explain away a constant model error (statics seed 9, hand_truck grasp 1: the false
    alarm the misfit scaling removed came back). θ̈ is a second finite difference of θ.
    None when the stream does not turn (its last rotation vector is zero) or holds fewer
    than three samples."""
    n = len(t)
    if n < 3:
        return None
    turned = float(np.linalg.norm(rotvec_m[-1]))
    if not turned > 0:
        return None
    theta = rotvec_m @ (rotvec_m[-1] / turned)
    accel = np.gradient(np.gradient(theta, t), t)
    out: Array = -accel[:, None, None] * np.eye(3)
    return out


def turn_change(
    t: Array,
    tau: Array,
    w: Array,
    kicked: NDArray[np.bool_],
    com_m: Array,
    com_cov_m2: Array,
    cfg: SlipConfig,
    run: ChangeRun,
    *,
    start: int = 0,
    inertia: tuple[Array, float] | None = None,
    force: tuple[Array, Array, float] | None = None,
) -> TurnChange | None:
    """The first slip a turn's readings show against a COM fitted from them (module doc).

    Parameters
    ----------
    t
        Sample times (n,), s.
    tau
        Torque change from the still reading before the turn, ``y = τ − τ₀`` (n, 3), N·m.
    w
        Load change ``m (g_s − g₀)`` (n, 3), N, sensor frame.
    kicked
        Samples pushed from outside (n,): left out of the fit, holding a run.
    com_m, com_cov_m2
        The estimate's COM (3,), m, and its covariance (3, 3), m², EE1 frame: the prior.
    cfg
        Thresholds: ``torque_change_nm``, ``torque_sigmas`` (the floor of
        ``torque_change_nm / torque_sigmas`` per axis is the noise the fit weighs samples
        with), ``window_s``, ``persist_s``, ``turn_lag_s``.
    run
        The run tracker (its ``max_hold_s`` bounds how long kicks hold a run).
    start
        First sample judged (those before it only feed the fit).
    inertia
        ``(B, var)``: the turn's inertial regressor (n, 3, 3), the torque of the object's
        inertia being ``B j`` with ``j = J â`` (:func:`inertial_regressor`), and the prior
        variance of each component of ``j``, (kg·m²)²: ``j`` is fitted with ``c``
        (a prior of zero), and ``cfg.turn_inertia_tol`` of the fitted ``B j`` is added to
        the spread. None: the quasi-static model alone.

    Returns
    -------
    TurnChange or None
        The detection, at the sample where the change had persisted ``persist_s``.
    """
    n = len(t)
    floor_nm = cfg.torque_change_nm / cfg.torque_sigmas
    var, axes = np.linalg.eigh(0.5 * (com_cov_m2 + com_cov_m2.T))
    prior_info = (axes / np.clip(var, _MIN_PRIOR_VAR_M2, None)) @ axes.T
    mean = np.asarray(com_m, dtype=float)
    # A_jᵀ A_j and A_jᵀ y_j of every sample, summed as the fit's lag passes them
    A = np.stack([-skew(wj) for wj in w]) if n else np.zeros((0, 3, 3))
    if inertia is not None:
        # the unknowns are (c, j): the regressor of each sample is [A_j, B_j]
        B, j_var = inertia
        B = np.asarray(B, dtype=float).reshape(n, 3, -1)
        k = B.shape[2]
        A = np.concatenate([A, B], axis=2)
        prior_info = np.block(
            [
                [prior_info, np.zeros((3, k))],
                [np.zeros((k, 3)), np.diag(np.broadcast_to(1.0 / np.asarray(j_var), (k,)))],
            ]
        )
        mean = np.concatenate([mean, np.zeros(k)])
    info = prior_info.copy()
    eta = prior_info @ mean
    AtA = np.einsum("nji,njk->nik", A, A) / floor_nm**2
    Aty = np.einsum("nji,nj->ni", A, tau) / floor_nm**2
    dt = float(np.median(np.diff(t))) if n > 1 else cfg.window_s
    need = max(1, int(MIN_WINDOW_FILL * cfg.window_s / max(dt, _MIN_DT_S)))

    lo = np.searchsorted(t, t - cfg.window_s, side="right")
    tau_size = np.linalg.norm(tau, axis=1)
    carried_nm = 0.0  # the largest torque change of the fit's samples (the grip's re-seat)
    left_out = kicked.copy()
    theta = mean

    def moving(j: int) -> bool:
        """Whether sample j's force (smoothed) is off the rigid body's, the COM's own
        acceleration ``−m α × c`` with the fit's ``c``, by more than the moving level."""
        if force is None or cfg.turn_moving_force_n <= 0:
            return False
        f_off, alpha, mass = force
        w = slice(lo[j], j + 1)
        rigid = np.median(f_off[w] + mass * np.cross(alpha[w], theta[:3]), axis=0)
        # ... and off the weight alone (a robot whose force does not show the COM's
        # acceleration, a servo that lags it: off one model is no motion in the hand)
        still = np.median(f_off[w], axis=0)
        off = min(float(np.linalg.norm(rigid)), float(np.linalg.norm(still)))
        return off > cfg.turn_moving_force_n

    fed = 0  # samples [0, fed) are in the fit
    for i in range(start, n):
        horizon = t[i] - cfg.turn_lag_s
        # while a run goes, the fit stays where it was when the run began: a slip's own
        # samples never enter the COM they are judged against
        while fed < n and t[fed] <= horizon and not np.isfinite(run.start_s):
            left_out[fed] |= moving(fed)
            if not left_out[fed]:
                info += AtA[fed]
                eta += Aty[fed]
                carried_nm = max(carried_nm, float(tau_size[fed]))
            fed += 1
        if i + 1 - lo[i] < need:
            continue
        P = np.linalg.inv(info)
        theta = P @ eta
        if fed:
            # the fit's own misfit scales its spread when above the floor: errors of the
            # model at the turn's start (a wobble left from the motion before, a drift:
            # 0.2 N·m on statics seed 9, hand_truck grasp 1) made a fit weighted with the
            # floor alone too sure of the height, and its extrapolation a false alarm
            done = ~left_out[:fed]
            r_fit = tau[:fed][done] - A[:fed][done] @ theta
            misfit = float(np.mean(np.sum(r_fit**2, axis=1))) / 3.0 if done.any() else 0.0
            P = P * max(1.0, misfit / floor_nm**2)
        window = slice(lo[i], i + 1)
        resid = tau[window] - A[window] @ theta
        change = np.median(resid, axis=0)
        size = float(np.linalg.norm(change))
        cov = A[i] @ P @ A[i].T + floor_nm**2 * np.eye(3)
        if inertia is not None:
            # the rigid body's inertial torque is a model: off by a share of itself
            model_nm = float(np.linalg.norm(A[i, :, 3:] @ theta[3:]))
            cov += (cfg.turn_inertia_tol * model_nm) ** 2 * np.eye(3)
        white = np.linalg.solve(np.linalg.cholesky(cov), change)
        distance = float(np.linalg.norm(white))
        least_nm = cfg.torque_change_nm + cfg.turn_seat_tol * carried_nm
        flagged = size > least_nm and distance > cfg.torque_sigmas
        held = bool(np.any(kicked[window]))
        if run.update(float(t[i]), white, distance, flagged, held, moving(i)) >= cfg.persist_s:
            return TurnChange(float(t[i]), run.start_s, size)
    return None


def stream_turn_change(
    stream: WrenchStream,
    mass_kg: float,
    com_m: Array,
    com_cov_m2: Array,
    gravity_world_mps2: Array,
    cfg: SlipConfig,
    *,
    still_before: tuple[Array, Array] | None = None,
    force_before_n: Array | None = None,
) -> TurnChange | None:
    """The first persistent change a wrist turn's recorded ``stream`` shows against the
    estimate (mass ``mass_kg``, COM ``com_m`` (3,) with covariance ``com_cov_m2`` (3, 3),
    sensor frame) under gravity ``gravity_world_mps2`` (3,), m/s² (world):
    :meth:`heftkit.behaviour.slip.SlipWatch.during_turn` describes the test,
    ``still_before`` and ``force_before_n``. Samples with a non-finite force, torque or
    orientation (w, x, y, z) are left out; None with fewer than four left."""
    e1 = stream.ee1
    ok = np.isfinite(stream.t_s)
    for x in (e1.force_n, e1.torque_nm, e1.quat_world_sensor_wxyz):
        ok &= np.all(np.isfinite(x), axis=1)
    t = stream.t_s[ok]
    if len(t) < 4:
        return None
    R1 = Rotation.from_quat(e1.quat_world_sensor_wxyz[ok], scalar_first=True)
    g_s = R1.inv().apply(gravity_world_mps2)
    tau, f = e1.torque_nm[ok], e1.force_n[ok]
    start = 0
    if still_before is not None:
        tau0 = np.asarray(still_before[0], dtype=float)
        g0 = np.asarray(still_before[1], dtype=float)
    else:
        ref = t <= t[0] + cfg.reference_s
        if ref.sum() < 3 or t[-1] - t[0] <= cfg.reference_s:
            return None
        tau0 = np.median(tau[ref], axis=0)
        g0 = np.median(g_s[ref], axis=0)
        start = int(ref.sum())
    weight = mass_kg * g_s
    if force_before_n is not None:
        offset = np.asarray(force_before_n, dtype=float) - mass_kg * g0
    else:
        offset = np.median(f - weight, axis=0)
    push = np.linalg.norm(f - weight - offset, axis=1)
    sigma_f = float(np.linalg.norm(step_spread(f))) / np.sqrt(2.0)
    kick_n = np.full(len(t), max(cfg.kick_force_n, cfg.torque_sigmas * sigma_f))
    inertia = None
    if cfg.turn_inertia_radius_m > 0:
        B = inertial_regressor(t, (R1[0].inv() * R1).as_rotvec())
        if B is not None:
            inertia = (B, (mass_kg * cfg.turn_inertia_radius_m**2) ** 2)
            # the COM's own acceleration, |α| |c| ≤ |α| · radius, moves the force off
            # the weight too: no kick (MuJoCo stanchion g0, 20° at 0.25 rad/s: ~19 N)
            accel = np.abs(B[:, 0, 0])
            kick_n = kick_n + mass_kg * cfg.turn_inertia_radius_m * accel
    kicked = push > kick_n
    # the force off the weight beyond the rigid COM's own acceleration is the object
    # accelerating in a compliant grip (a fast turn's start and stop, its ringing)
    force = None
    rotvec = (R1[0].inv() * R1).as_rotvec()
    turned = float(np.linalg.norm(rotvec[-1]))
    if inertia is not None and turned > 0:
        alpha = -inertia[0][:, 0, 0, None] * (rotvec[-1] / turned)[None]
        force = (f - weight - offset, alpha, mass_kg)
    return turn_change(
        t,
        tau - tau0,
        weight - mass_kg * g0,
        kicked,
        com_m,
        com_cov_m2,
        cfg,
        ChangeRun(cfg.persist_s),
        start=start,
        inertia=inertia,
        force=force,
    )
