"""Slip watch: a persistent change is a slip within 0.5 s; noise, drift and a kick are not."""

from __future__ import annotations

import numpy as np
import pytest
from doubles import Kick, Slip, box_robot

from heftkit.behaviour import SlipConfig
from heftkit.behaviour.robot import SensorStream, WrenchStream
from heftkit.behaviour.slip import SlipWatch
from heftkit.sim.logs import KickConfig
from heftkit.sim.statics.sensor import kick_profile


def _watch_dwells(robot: object, watch: SlipWatch, n: int, dwell_s: float = 1.0) -> list[float]:
    hits = []
    for _ in range(n):
        ev = watch.feed(robot.read_wrenches(dwell_s))  # type: ignore[attr-defined]
        if ev is not None:
            hits.append(ev.t_s)
            watch.reset()
    return hits


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_no_alarm_on_clean_stream_with_drift_and_kick(seed: int) -> None:
    kick = Kick(2.3, 0.2, np.array([0.0, 9.0, 0.0]), np.array([40.0, 0.0, 0.0]))
    robot = box_robot(seed=seed, drift_f_n_per_s=0.05, drift_t_nm_per_s=0.01, kicks=[kick])
    watch = SlipWatch(SlipConfig())
    assert _watch_dwells(robot, watch, 6) == []


@pytest.mark.parametrize("start", [1.4, 2.55, 3.9])
def test_slip_detected_within_half_a_second(start: float) -> None:
    robot = box_robot(slip=Slip(start, 0.3, np.array([np.deg2rad(6.0), 0.0, 0.0])))
    watch = SlipWatch(SlipConfig())
    hits = _watch_dwells(robot, watch, 5)
    assert hits, "slip not detected"
    assert start < hits[0] <= start + 0.5


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
@pytest.mark.parametrize("kick_torque_nm", [(0.0, 9.0, 0.0), (9.0, 0.0, 0.0)])
def test_a_slip_with_a_kick_just_after_its_start_is_detected_within_half_a_second(
    seed: int, kick_torque_nm: tuple[float, float, float]
) -> None:
    # Stanchion grasp 0, seed 5: a kick 63 ms into the injected slip swung the torque
    # change round; the run of evidence restarted after the kick's pulse and the slip was
    # detected 0.55 s after it began. The kick's force marks its samples (a slip does not
    # change the weight in the sensor frame): the run is held through them.
    kick = Kick(2.06, 0.2, np.array(kick_torque_nm), np.array([40.0, 0.0, 0.0]))
    slip = Slip(2.0, 0.33, np.array([np.deg2rad(6.0), 0.0, 0.0]))
    robot = box_robot(seed=seed, slip=slip, kicks=[kick])
    hits = _watch_dwells(robot, SlipWatch(SlipConfig()), 4)
    assert hits, "slip not detected"
    assert 2.0 < hits[0] <= 2.5


def test_disabled_watch_never_fires() -> None:
    robot = box_robot(slip=Slip(0.5, 0.2, np.array([0.2, 0.0, 0.0])))
    watch = SlipWatch(SlipConfig(enabled=False))
    assert _watch_dwells(robot, watch, 3) == []


def test_com_jump() -> None:
    watch = SlipWatch(SlipConfig())
    cov = np.eye(3) * 1e-6
    assert watch.com_jump(np.zeros(3), cov, np.array([0.05, 0.0, 0.0]), 1.0) is not None
    # small in metres
    assert watch.com_jump(np.zeros(3), cov, np.array([0.01, 0.0, 0.0]), 1.0) is None
    # large but within the earlier estimate's own uncertainty
    assert watch.com_jump(np.zeros(3), np.eye(3) * 0.01, np.array([0.05, 0.0, 0.0]), 1.0) is None
    # a later estimate that lost an axis (std 1 m along the jump) is consistent, not a slip
    lost = np.diag([1.0, 1e-6, 1e-6])
    com = np.array([0.5, 0.0, 0.0])
    assert watch.com_jump(np.zeros(3), cov, com, 1.0) is not None
    assert watch.com_jump(np.zeros(3), cov, com, 1.0, cov_after_m2=lost) is None


def _motion_stream(
    slip_t_s: float | None = None, kick_t_s: float | None = None, seed: int = 0
) -> tuple[WrenchStream, np.ndarray]:
    """3 s of a push during a motion (EE1 still): EE2 presses 40 N at p from t = 1 s."""
    rng = np.random.default_rng(seed)
    rate = 100.0
    t = np.arange(1, 301) / rate
    n = len(t)
    w = np.array([-98.1, 0.0, 0.0])
    com = np.array([0.0, 0.05, 0.3])
    p = np.array([-0.1, 0.02, 0.45])
    push = np.where((t >= 1.0)[:, None], np.array([40.0, 0.0, 5.0]), 0.0)
    f1 = w + push
    tau1 = np.cross(com, w) + np.cross(p, push)
    if slip_t_s is not None:  # the object turns 0.1 rad in the hand over 0.2 s
        share = np.clip((t - slip_t_s) / 0.2, 0.0, 1.0)
        tau1 = tau1 + share[:, None] * np.array([0.0, 1.5, -2.0])
    if kick_t_s is not None:  # a kick: the simulator's pulse and wobble
        share = kick_profile(t, kick_t_s, KickConfig(wobble_share=0.1))
        tau1 = tau1 + share[:, None] * np.array([-3.0, 9.0, 15.0])
    quat = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
    f2 = -push + np.array([0.8, -0.5, 1.2])  # the reaction, plus EE2's bias
    noise = rng.normal(size=(n, 9))
    stream = WrenchStream(
        t,
        SensorStream(f1 + 0.3 * noise[:, :3], tau1 + 0.02 * noise[:, 3:6], quat),
        SensorStream(f2 + 0.05 * noise[:, 6:], np.zeros((n, 3)), quat),
    )
    return stream, p


def test_a_push_during_a_motion_is_no_slip() -> None:
    stream, p = _motion_stream()
    watch = SlipWatch(SlipConfig())
    assert watch.during_motion(stream, p) is None
    # without compensating the push (the old still-stream test) it would be one
    assert SlipWatch(SlipConfig()).feed(stream) is not None


def test_a_slip_during_a_motion_is_detected_within_half_a_second() -> None:
    stream, p = _motion_stream(slip_t_s=2.0)
    ev = SlipWatch(SlipConfig()).during_motion(stream, p)
    assert ev is not None and ev.source == "motion"
    assert 2.0 < ev.t_s <= 2.5


@pytest.mark.parametrize("kick_t_s", [0.3, 2.0])  # EE2 free, and pushing
def test_a_kick_during_a_motion_is_no_slip(kick_t_s: float) -> None:
    stream, p = _motion_stream(kick_t_s=kick_t_s)
    assert SlipWatch(SlipConfig()).during_motion(stream, p) is None


def _held_push_stream(
    slip_t_s: float | None = None, seed: int = 0, ring_n: float = 0.0
) -> tuple[WrenchStream, np.ndarray]:
    """2 s of a still reading while EE2 holds a 75 N push at p (0.57 m from EE1) whose force
    wanders: it steps by 4 N at t = 0.8 s and creeps 2 N more (a force-held contact
    settling, as on the MuJoCo robot); the object stays put in the hand. ``ring_n``: EE2
    also reads its own tool ringing on the contact from t = 0.4 s, two samples in three off
    by up to that along the push, growing over a second (EE1 does not carry it)."""
    rng = np.random.default_rng(seed)
    t = np.arange(1, 201) / 100.0
    n = len(t)
    w = np.array([-141.0, 0.0, 0.0])
    com = np.array([0.01, 0.0, 0.38])
    p = np.array([-0.07, -0.03, 0.56])
    wander = 4.0 * (t >= 0.8) + 2.0 * np.clip(t - 0.8, 0.0, 1.0)
    push = np.array([75.0, 0.0, 0.0]) + wander[:, None] * np.array([1.0, -0.3, 0.1])
    f1 = w + push
    tau1 = np.cross(com, w) + np.cross(p, push)
    if slip_t_s is not None:  # the object turns in the hand over 0.2 s
        share = np.clip((t - slip_t_s) / 0.2, 0.0, 1.0)
        tau1 = tau1 + share[:, None] * np.array([0.0, 1.5, -2.0])
    quat = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
    f2 = -push + np.array([0.8, -0.5, 1.2])  # the reaction, plus EE2's bias
    ring = ring_n * (np.arange(n) % 3 != 0) * np.clip((t - 0.4) / 1.0, 0.0, 1.0)
    f2 = f2 - ring[:, None] * np.array([1.0, -0.3, 0.1])
    noise = rng.normal(size=(n, 9))
    stream = WrenchStream(
        t,
        SensorStream(f1 + 0.3 * noise[:, :3], tau1 + 0.02 * noise[:, 3:6], quat),
        SensorStream(f2 + 0.05 * noise[:, 6:], np.zeros((n, 3)), quat),
    )
    return stream, p


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_held_push_wandering_is_no_slip(seed: int) -> None:
    stream, p = _held_push_stream(seed=seed)
    watch = SlipWatch(SlipConfig())
    watch.reset(p)
    assert watch.feed(stream) is None
    # uncompensated (the watch not told of the push) the wander reads as a slip
    assert SlipWatch(SlipConfig()).feed(stream) is not None


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_ee2_ringing_on_its_contact_is_no_slip(seed: int) -> None:
    stream, p = _held_push_stream(seed=seed, ring_n=12.0)
    watch = SlipWatch(SlipConfig())
    watch.reset(p)
    assert watch.feed(stream) is None


def test_a_slip_under_a_ringing_push_is_still_detected() -> None:
    stream, p = _held_push_stream(slip_t_s=1.2, ring_n=12.0)
    watch = SlipWatch(SlipConfig())
    watch.reset(p)
    ev = watch.feed(stream)
    assert ev is not None and ev.source == "stream"
    assert 1.2 < ev.t_s <= 1.7


def test_a_slip_under_a_held_push_is_detected_within_half_a_second() -> None:
    stream, p = _held_push_stream(slip_t_s=1.2)
    watch = SlipWatch(SlipConfig())
    watch.reset(p)
    ev = watch.feed(stream)
    assert ev is not None and ev.source == "stream"
    assert 1.2 < ev.t_s <= 1.7
    # a reset without a contact (EE2 retracted) compensates nothing again
    watch.reset()
    assert watch.feed(_held_push_stream(seed=1)[0]) is not None


def _turn_stream(
    kick_t_s: float | None = None, slip_t_s: float | None = None, seed: int = 0
) -> tuple[WrenchStream, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A 5° wrist turn from t = 1.5 s (0.17 s) and 0.3 s of settling, 25 kg held with its
    COM 0.33 m along gravity (unobserved before the turn); the truth and an estimate that
    knows the COM only across gravity. Returns the stream, the estimate's COM (3,) and
    covariance (3, 3), the torque (3,) and gravity (3,) of the still reading before."""
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(seed)
    rate, t0, angle = 100.0, 1.5, np.deg2rad(5.0)
    duration = angle / 0.5
    t = t0 + np.arange(1, int((duration + 0.3) * rate) + 1) / rate
    n = len(t)
    axis = np.array([0.7, -0.7, 0.1]) / np.linalg.norm([0.7, -0.7, 0.1])
    share = np.clip((t - t0) / duration, 0.0, 1.0)
    R = Rotation.from_rotvec(share[:, None] * angle * axis[None])
    g_world = np.array([0.0, 0.0, -9.81])
    m, com = 25.0, np.array([0.16, 0.14, -0.33])
    g_s = R.inv().apply(g_world)
    f1 = m * g_s
    tau1 = np.cross(com, f1)
    if slip_t_s is not None:  # the object turns in the hand during the turn
        s = np.clip((t - slip_t_s) / 0.2, 0.0, 1.0)
        tau1 = tau1 + s[:, None] * np.array([0.0, 2.5, -2.0])
    if kick_t_s is not None:  # 50 N at 0.3 m from the COM: the simulator's pulse and wobble
        k = kick_profile(t, kick_t_s, KickConfig())
        force = k[:, None] * np.array([30.0, -40.0, 0.0])
        f1 = f1 + force
        tau1 = tau1 + np.cross(com + np.array([0.0, 0.3, 0.0]), force)
    noise = rng.normal(size=(n, 6))
    quat = R.as_quat(scalar_first=True)
    stream = WrenchStream(
        t,
        SensorStream(f1 + 0.15 * noise[:, :3], tau1 + 0.01 * noise[:, 3:], quat),
        SensorStream(np.zeros((n, 3)), np.zeros((n, 3)), np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))),
    )
    est_com = np.array([0.161, 0.139, 0.0])
    cov = np.diag([1e-5, 1e-5, 1.0])
    before = (np.cross(com, m * g_world), g_world)
    return stream, est_com, cov, before[0], before[1]


def test_a_kick_at_a_turns_start_is_no_slip_against_the_reading_before() -> None:
    """A kick's pulse filling the turn's first samples (seed 3, chair grasp 5: a false
    alarm): against the stream's own start the object's return to its steady load reads as
    a persistent change; against the still reading before the turn it is none."""
    stream, com, cov, tau_before, g_before = _turn_stream(kick_t_s=1.415)
    g = np.array([0.0, 0.0, -9.81])
    assert SlipWatch(SlipConfig()).during_turn(stream, 25.0, com, cov, g) is not None
    watch = SlipWatch(SlipConfig())
    assert watch.during_turn(stream, 25.0, com, cov, g, (tau_before, g_before)) is None
    clean, *_ = _turn_stream()
    assert watch.during_turn(clean, 25.0, com, cov, g, (tau_before, g_before)) is None


def test_a_slip_during_a_turn_is_detected_against_the_reading_before() -> None:
    stream, com, cov, tau_before, g_before = _turn_stream(slip_t_s=1.55)
    g = np.array([0.0, 0.0, -9.81])
    ev = SlipWatch(SlipConfig()).during_turn(stream, 25.0, com, cov, g, (tau_before, g_before))
    assert ev is not None and ev.source == "turn"
    assert 1.55 < ev.t_s <= 2.05


def _steady() -> tuple[np.ndarray, np.ndarray]:
    """The load of :func:`_motion_stream`'s object before the motion (EE2 off it)."""
    w = np.array([-98.1, 0.0, 0.0])
    return w, np.cross(np.array([0.0, 0.05, 0.3]), w)


def test_a_kick_in_a_motions_first_samples_is_no_slip_against_the_steady_load() -> None:
    """A kick whose pulse fills the motion's reference (seed 2, truss grasp 2: a second,
    false, detection ended the trial): against the reference, the load's return after the
    pulse reads as a persistent change; against the load before the motion it is none."""
    stream, p = _motion_stream(kick_t_s=-0.07)
    assert SlipWatch(SlipConfig()).during_motion(stream, p) is not None
    watch = SlipWatch(SlipConfig())
    watch.reset(None, _steady())
    assert watch.during_motion(stream, p) is None


def test_a_slip_during_a_motion_is_detected_against_the_steady_load_too() -> None:
    stream, p = _motion_stream(slip_t_s=2.0)
    watch = SlipWatch(SlipConfig())
    watch.reset(None, _steady())
    ev = watch.during_motion(stream, p)
    assert ev is not None and ev.source == "motion"
    assert 2.0 < ev.t_s <= 2.5


def test_a_kick_at_a_still_readings_start_is_no_slip_against_the_steady_load() -> None:
    stream, _ = _motion_stream(kick_t_s=-0.07)
    still = WrenchStream(  # the first 0.9 s: EE2 not yet pushing
        stream.t_s[:90],
        SensorStream(
            stream.ee1.force_n[:90],
            stream.ee1.torque_nm[:90],
            stream.ee1.quat_world_sensor_wxyz[:90],
        ),
        SensorStream(
            stream.ee2.force_n[:90],
            stream.ee2.torque_nm[:90],
            stream.ee2.quat_world_sensor_wxyz[:90],
        ),
    )
    assert SlipWatch(SlipConfig()).feed(still) is not None
    watch = SlipWatch(SlipConfig())
    watch.reset(None, _steady())
    assert watch.feed(still) is None


def _still_after_turn(kick_t_s: float | None, slip: bool = False) -> WrenchStream:
    """0.5 s still at the end pose of :func:`_turn_stream` (t = 1.68 … 2.18 s)."""
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(4)
    t = 1.68 + np.arange(1, 51) / 100.0
    n = len(t)
    axis = np.array([0.7, -0.7, 0.1]) / np.linalg.norm([0.7, -0.7, 0.1])
    R = Rotation.from_rotvec(np.deg2rad(5.0) * axis)
    m, com = 25.0, np.array([0.16, 0.14, -0.33])
    f1 = np.tile(m * R.inv().apply([0.0, 0.0, -9.81]), (n, 1))
    tau1 = np.cross(com, f1)
    if slip:  # the object turned in the hand before the reading
        tau1 = tau1 + np.array([0.0, 2.5, -2.0])
    if kick_t_s is not None:
        k = kick_profile(t, kick_t_s, KickConfig())
        force = k[:, None] * np.array([30.0, -40.0, 0.0])
        f1 = f1 + force
        tau1 = tau1 + np.cross(com + np.array([0.0, 0.3, 0.0]), force)
    noise = rng.normal(size=(n, 6))
    quat = np.tile(R.as_quat(scalar_first=True), (n, 1))
    return WrenchStream(
        t,
        SensorStream(f1 + 0.15 * noise[:, :3], tau1 + 0.01 * noise[:, 3:], quat),
        SensorStream(np.zeros((n, 3)), np.zeros((n, 3)), np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))),
    )


def test_a_kick_in_the_first_samples_after_a_turn_is_no_slip_against_the_prediction() -> None:
    """Seed 7, stanchion grasp 3: a kick filled the reading after a turn (its first
    samples, and the still watch's reference): ``prediction`` and ``stream`` alarms, both
    policies, no slip in the simulator. The prediction check confirms on the reading's
    second half; the still watch judges against the load once the wrist stopped too."""
    from scipy.spatial.transform import Rotation

    m, com = 25.0, np.array([0.16, 0.14, -0.33])
    cov = np.diag([1e-5, 1e-5, 1.0])
    est_com = np.array([0.161, 0.139, 0.0])
    axis = np.array([0.7, -0.7, 0.1]) / np.linalg.norm([0.7, -0.7, 0.1])
    g_s = Rotation.from_rotvec(np.deg2rad(5.0) * axis).inv().apply([0.0, 0.0, -9.81])
    stream = _still_after_turn(kick_t_s=1.62)
    # the estimate predicts the torque at the new pose up to the unobserved COM height
    bias = np.cross(com - est_com, m * np.array([0.0, 0.0, -9.81]))
    watch = SlipWatch(SlipConfig())
    assert watch.against_estimate(stream, m, est_com, cov, bias, g_s) is None
    # the still watch: against its own first samples the kick's end is a change ...
    assert SlipWatch(SlipConfig()).feed(stream) is not None
    # ... against the load measured once the wrist stopped (the turn stream's tail), none
    f_new = m * g_s
    watch.reset(None, (f_new, np.cross(com, f_new)))
    assert watch.feed(stream) is None
    # a slip during the turn still shows against the prediction
    moved = _still_after_turn(kick_t_s=None, slip=True)
    ev = SlipWatch(SlipConfig()).against_estimate(moved, m, est_com, cov, bias, g_s)
    assert ev is not None and ev.source == "prediction"


@pytest.mark.parametrize("kick_t_s", [1.52, 1.56, 1.6])
def test_a_kick_during_a_turn_is_no_slip_though_the_com_height_is_unknown(
    kick_t_s: float,
) -> None:
    """Seed 9, stanchion grasp 3: a kick during the first turn, whose torque the
    prediction's unobserved COM height could not explain; the run went on through the
    kick's wobble because its size included the (explained) growth with the turn."""
    stream, com, cov, tau_before, g_before = _turn_stream(kick_t_s=kick_t_s)
    g = np.array([0.0, 0.0, -9.81])
    watch = SlipWatch(SlipConfig())
    assert watch.during_turn(stream, 25.0, com, cov, g, (tau_before, g_before)) is None


def test_ee2s_own_tool_load_during_a_free_motion_is_no_push() -> None:
    """MuJoCo seed 0, chair g5: EE2 read 2-5 N of its own tool (its weight turning in its
    frame, its acceleration) on the way to a contact while EE1 stayed constant; taken out
    as a push at the contact's 0.7 m lever it read as a 0.9 N·m slip. Where taking the
    push out leaves EE1's force farther from its reference, EE2 is not on the object."""
    rng = np.random.default_rng(3)
    t = np.arange(1, 401) / 100.0
    n = len(t)
    w = np.array([0.0, -246.0, 0.0])
    com = np.array([-0.25, 0.0, 0.35])
    p = np.array([-0.4, -0.26, 0.53])
    quat = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
    swing = np.clip(np.sin(np.pi * (t - 1.5) / 1.5), 0.0, None)  # 1.5-3 s
    f2 = np.array([0.2, 2.0, 1.7]) + swing[:, None] * np.array([0.0, 3.0, 2.0])
    noise = rng.normal(size=(n, 9))
    stream = WrenchStream(
        t,
        SensorStream(w + 0.3 * noise[:, :3], np.cross(com, w) + 0.02 * noise[:, 3:6], quat),
        SensorStream(f2 + 0.05 * noise[:, 6:], np.zeros((n, 3)), quat),
    )
    assert SlipWatch(SlipConfig()).during_motion(stream, p) is None
    # ... while a slip in the same stream is still one
    tau1 = stream.ee1.torque_nm + np.clip((t - 3.0) / 0.2, 0, 1)[:, None] * np.array([0, 1.5, -2])
    slipped = WrenchStream(t, SensorStream(stream.ee1.force_n, tau1, quat), stream.ee2)
    ev = SlipWatch(SlipConfig()).during_motion(slipped, p)
    assert ev is not None and 3.0 < ev.t_s <= 3.5
