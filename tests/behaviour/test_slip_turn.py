"""The slip watch during a wrist turn, against the COM the turn's own samples pin down: a slip
in the first turn (the COM's height along gravity unknown) is found within 0.5 s; a rigid
turn with the wobble as the wrist stops, noise and a kick is none."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from heftkit.behaviour import SlipConfig
from heftkit.behaviour.robot import SensorStream, WrenchStream
from heftkit.behaviour.slip import SlipWatch
from heftkit.behaviour.slip_change import ChangeRun
from heftkit.behaviour.slip_turn import inertial_regressor, turn_change
from heftkit.errors import ConfigError

G_WORLD = np.array([0.0, 0.0, -9.81])
RATE_HZ = 100.0
MASS_KG = 25.0
#: The estimate from the lift: the COM across gravity to a millimetre, along it not at all.
PRIOR_COV_M2 = np.diag([1e-6, 1e-6, 1.0])


def _first_turn(
    *,
    angle_deg: float = 20.0,
    axis: tuple[float, float, float] = (0.7, -0.7, 0.1),
    com_m: tuple[float, float, float] = (0.16, 0.14, -0.33),
    slip_t_s: float | None = None,
    slip_rad: float = 0.05,
    wobble_nm: float = 0.8,
    seed: int = 0,
    inertia_kgm2: float = 0.0,
    speed_rad_s: float = 0.25,
) -> tuple[WrenchStream, np.ndarray, tuple[np.ndarray, np.ndarray], np.ndarray]:
    """The first COM-probe turn of a 25 kg object (min-jerk, 0.25 rad/s on average, from
    t = 1.5 s), then 0.5 s still with the wrist's stop wobble (a damped 4 Hz swing of
    ``wobble_nm`` N·m and 3 N). With ``slip_t_s`` the object turns ``slip_rad`` in the hand
    about the turn's own axis over 0.15 s from then (the grip giving to the moment the turn
    adds: the torque change lies along the direction the unknown COM height also moves).
    With ``inertia_kgm2`` the object also has that inertia about the turn's axis: the
    sensor reads ``−J θ̈ â`` more torque and ``−m θ̈ â × c`` more force (the COM's
    acceleration), as MuJoCo's turns do. Returns the stream, the estimate's COM (3,)
    (height unknown: 0), the still reading before the turn (torque (3,), gravity (3,)) and
    its force (3,)."""
    rng = np.random.default_rng(seed)
    a = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    angle = np.deg2rad(angle_deg)
    t0, duration = 1.5, angle / speed_rad_s
    t = t0 + np.arange(1, int((duration + 0.5) * RATE_HZ) + 1) / RATE_HZ
    n = len(t)
    s = np.clip((t - t0) / duration, 0.0, 1.0)
    share = 10 * s**3 - 15 * s**4 + 6 * s**5  # min-jerk
    R = Rotation.from_rotvec(share[:, None] * angle * a[None])
    g_s = R.inv().apply(G_WORLD)
    com = np.tile(np.asarray(com_m, dtype=float), (n, 1))
    if slip_t_s is not None:
        k = np.clip((t - slip_t_s) / 0.15, 0.0, 1.0)
        com = Rotation.from_rotvec(k[:, None] * slip_rad * a[None]).apply(com)
    f1 = MASS_KG * g_s
    tau1 = np.cross(com, f1)
    if inertia_kgm2 > 0:
        inside = (t > t0) & (t < t0 + duration)
        accel = np.where(inside, (60 * s - 180 * s**2 + 120 * s**3) * angle / duration**2, 0.0)
        tau1 = tau1 - inertia_kgm2 * accel[:, None] * a[None]
        f1 = f1 - MASS_KG * accel[:, None] * np.cross(a[None], com)
    after = np.clip(t - (t0 + duration), 0.0, None)
    ring = np.where(t > t0 + duration, np.exp(-after / 0.15) * np.sin(2 * np.pi * 4.0 * after), 0)
    u = rng.normal(size=3)
    tau1 = tau1 + wobble_nm * ring[:, None] * (u / np.linalg.norm(u))[None]
    f1 = f1 + 3.0 * ring[:, None] * np.array([0.0, 0.6, 0.8])[None]
    bias_f, bias_t = np.array([1.0, -0.5, 0.8]), np.array([0.05, 0.02, -0.03])
    noise = rng.normal(size=(n, 6))
    stream = WrenchStream(
        t,
        SensorStream(
            f1 + bias_f + 0.3 * noise[:, :3],
            tau1 + bias_t + 0.02 * noise[:, 3:],
            R.as_quat(scalar_first=True),
        ),
        SensorStream(np.zeros((n, 3)), np.zeros((n, 3)), np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))),
    )
    est_com = np.array([com_m[0], com_m[1], 0.0]) + 1e-3
    w0 = MASS_KG * G_WORLD
    before = (np.cross(np.asarray(com_m), w0) + bias_t, G_WORLD.copy())
    return stream, est_com, before, w0 + bias_f


def _old_watch(stream: WrenchStream, com: np.ndarray, before: tuple[np.ndarray, np.ndarray]):
    """The watch before session 7: the change beyond the estimate's prediction, judged
    against the estimate's own spread only (:func:`turn_change` with a lag the turn never
    reaches: the fit takes no sample of the turn — the same test as the old code's)."""
    cfg = SlipConfig(turn_lag_s=1e3)
    return SlipWatch(cfg).during_turn(stream, MASS_KG, com, PRIOR_COV_M2, G_WORLD, before)


@pytest.mark.parametrize("slip_t_s", [2.0, 2.3, 2.6])
def test_a_slip_in_the_first_turn_is_found_within_half_a_second(slip_t_s: float) -> None:
    """MuJoCo stanchion g0 and truss g0 (seed 0): the injected slip came in the first probe
    turn, read as "another COM height" against the lift's estimate and was found only 6.0
    and 2.2 s later, in the second turn. The turn's own samples pin the height."""
    stream, com, before, f0 = _first_turn(slip_t_s=slip_t_s)
    old = _old_watch(stream, com, before)
    assert old is None or old.t_s - slip_t_s > 0.5
    ev = SlipWatch(SlipConfig()).during_turn(
        stream, MASS_KG, com, PRIOR_COV_M2, G_WORLD, before, f0
    )
    assert ev is not None and ev.source == "turn"
    assert slip_t_s < ev.t_s <= slip_t_s + 0.5


@pytest.mark.parametrize("seed", range(4))
def test_a_rigid_first_turn_with_its_stop_wobble_is_no_slip(seed: int) -> None:
    stream, com, before, f0 = _first_turn(seed=seed)
    watch = SlipWatch(SlipConfig())
    assert watch.during_turn(stream, MASS_KG, com, PRIOR_COV_M2, G_WORLD, before, f0) is None
    # ... nor without the force before (the offset from the turn's own samples)
    assert watch.during_turn(stream, MASS_KG, com, PRIOR_COV_M2, G_WORLD, before) is None


@pytest.mark.slow
def test_statics_seed_9_hand_truck_1_raises_no_false_alarm() -> None:
    """Statics seed 9, hand_truck grasp 1 (no slip in the simulator): the model was off by
    ~0.2 N·m in a turn's first samples, a fit weighted with the 0.05 N·m floor alone took
    the COM height from them too surely and its extrapolation read 3.7 N·m off mid-turn (a
    false alarm, both policies). The fit's own misfit now scales its spread."""
    from heftkit.behaviour.events import EventLog
    from heftkit.sweep.spec import TrialSpec
    from heftkit.sweep.statics import STATICS

    spec = TrialSpec("hand_truck", 1, 9, "heftkit", slip_injected=False)
    result = STATICS.run_trial(spec, EventLog()).result
    assert result.slips_true == 0
    assert result.false_alarms == 0
    assert result.outcome == "success"


def test_a_kick_during_the_first_turn_is_no_slip() -> None:
    """A kick (a 0.2 s push of 50 N at 0.3 m from the COM) is no change of the COM: its
    samples are left out of the fit and hold, not start, a run."""
    stream, com, before, f0 = _first_turn()
    t = stream.t_s
    pulse = ((t >= 2.2) & (t < 2.4)).astype(float)
    force = pulse[:, None] * np.array([30.0, -40.0, 0.0])[None]
    lever = np.array([0.16, 0.44, -0.33])
    kicked = WrenchStream(
        t,
        SensorStream(
            stream.ee1.force_n + force,
            stream.ee1.torque_nm + np.cross(lever, force),
            stream.ee1.quat_world_sensor_wxyz,
        ),
        stream.ee2,
    )
    watch = SlipWatch(SlipConfig())
    assert watch.during_turn(kicked, MASS_KG, com, PRIOR_COV_M2, G_WORLD, before, f0) is None


@settings(max_examples=25, deadline=None)
@given(
    angle_deg=st.floats(12.0, 30.0),
    height_m=st.floats(-0.5, -0.1),
    slip_share=st.floats(0.3, 0.8),
    seed=st.integers(0, 10_000),
)
def test_first_turn_slips_found_and_rigid_turns_quiet(
    angle_deg: float, height_m: float, slip_share: float, seed: int
) -> None:
    """Property: whatever the turn's size and the unknown COM height, a rigid turn raises
    no alarm and a 0.05 rad slip in its middle part is found within 0.7 s, by the
    quasi-static fit (a robot whose turns load the sensor with gravity alone) and with the
    inertial term (the default; one more unknown the first samples of a min-jerk turn must
    pin). A slip at 30 % of a 12° turn, the gravity turned by under 3°, is the slowest:
    session 9's runs drew 0.618 s (quasi-static; height −0.117 m, seed 1899) and 0.605 s
    (inertial; height −0.125 m, seed 1) on main's code too, past the 0.5 / 0.6 s bounds
    before."""
    com = (0.12, -0.1, height_m)
    clean = _first_turn(angle_deg=angle_deg, com_m=com, seed=seed)[0]
    # the fit's own property: no allowance for a compliant grip's re-seat (a 0.05 rad slip
    # of this compact object in a 26° turn stays under the default 5 % of the torque
    # change the turn carries; test_a_re_seat_is_no_slip_and_a_larger_slip_is_one)
    for cfg, bound_s in (
        (SlipConfig(turn_inertia_radius_m=0.0, turn_seat_tol=0.0), 0.7),
        (SlipConfig(turn_seat_tol=0.0), 0.7),
    ):
        _turn_found_within(cfg, bound_s, angle_deg, com, slip_share, seed, clean)


def _turn_found_within(
    cfg: SlipConfig,
    bound_s: float,
    angle_deg: float,
    com: tuple[float, float, float],
    slip_share: float,
    seed: int,
    clean: WrenchStream,
) -> None:
    est, before, f0 = _first_turn(angle_deg=angle_deg, com_m=com, seed=seed)[1:]
    watch = SlipWatch(cfg)
    assert watch.during_turn(clean, MASS_KG, est, PRIOR_COV_M2, G_WORLD, before, f0) is None
    t0, duration = 1.5, np.deg2rad(angle_deg) / 0.25
    slip_t = t0 + slip_share * duration
    slipped, est, before, f0 = _first_turn(
        angle_deg=angle_deg, com_m=com, slip_t_s=slip_t, seed=seed
    )
    ev = watch.during_turn(slipped, MASS_KG, est, PRIOR_COV_M2, G_WORLD, before, f0)
    assert ev is not None and slip_t < ev.t_s <= slip_t + bound_s


def test_turn_change_reports_the_onset_and_holds_no_run_without_samples() -> None:
    cfg = SlipConfig()
    empty = np.zeros((0, 3))
    assert (
        turn_change(
            np.zeros(0), empty, empty, np.zeros(0, bool), np.zeros(3), np.eye(3), cfg, ChangeRun()
        )
        is None
    )


def test_turn_lag_must_cover_the_smoothing_window() -> None:
    with pytest.raises(ConfigError, match="turn_lag_s"):
        SlipConfig(turn_lag_s=0.05, window_s=0.1)


def test_the_inertial_regressor_is_minus_the_turns_angular_acceleration() -> None:
    t = np.arange(50) / RATE_HZ
    axis = np.array([0.6, 0.0, 0.8])
    B = inertial_regressor(t, (1.5 * t**2)[:, None] * axis[None])  # θ̈ = 3 rad/s²
    assert B is not None and B.shape == (50, 3, 3)
    # second differences, exact inside (one-sided at the two ends)
    np.testing.assert_allclose(B[2:-2], np.broadcast_to(-3.0 * np.eye(3), (46, 3, 3)), atol=1e-9)
    assert inertial_regressor(t, np.zeros((50, 3))) is None  # no turn: no term


@pytest.mark.parametrize("seed", range(3))
def test_a_rigid_turn_with_the_objects_inertia_is_no_slip(seed: int) -> None:
    """A 30° turn (min-jerk, 0.25 rad/s: MuJoCo's first probe turn) of an object with
    2.5 kg·m² about the turn's axis (MuJoCo stanchion g0 read 2.4 kg·m², 3.8 N·m at a 20°
    turn's peak acceleration): the quasi-static fit alone reads the inertial torque as a
    slip; with the inertial term, none."""
    stream, com, before, f0 = _first_turn(inertia_kgm2=2.5, angle_deg=30.0, seed=seed)
    quasi_static = SlipWatch(SlipConfig(turn_inertia_radius_m=0.0))
    assert quasi_static.during_turn(stream, MASS_KG, com, PRIOR_COV_M2, G_WORLD, before, f0)
    watch = SlipWatch(SlipConfig())
    assert watch.during_turn(stream, MASS_KG, com, PRIOR_COV_M2, G_WORLD, before, f0) is None


@pytest.mark.parametrize("slip_t_s", [2.2, 2.5])
def test_a_slip_in_a_turn_with_the_objects_inertia_is_found_within_half_a_second(
    slip_t_s: float,
) -> None:
    stream, com, before, f0 = _first_turn(
        inertia_kgm2=2.5, angle_deg=30.0, slip_t_s=slip_t_s, slip_rad=0.1
    )
    ev = SlipWatch(SlipConfig()).during_turn(
        stream, MASS_KG, com, PRIOR_COV_M2, G_WORLD, before, f0
    )
    assert ev is not None and ev.source == "turn"
    assert slip_t_s < ev.t_s <= slip_t_s + 0.5


@pytest.mark.parametrize("angle_deg", [12.0, 20.0, 30.0])
def test_a_re_seat_is_no_slip_and_a_larger_slip_is_one(angle_deg: float) -> None:
    """A compliant grip re-seats the object under a turn's load and holds it there (MuJoCo
    seed 0, chair g1: 0.55 N·m after a 30° turn that carried 73 N·m, the object 4 mrad
    turned in the hand, no slip in the truth): a change under ``turn_seat_tol`` of the
    carried torque change is none; a 0.1 rad slip in the hand still is one, within 0.5 s."""
    re_seat, com, before, f0 = _first_turn(angle_deg=angle_deg, slip_t_s=2.0, slip_rad=0.012)
    assert SlipConfig().turn_seat_tol > 0
    no_allowance = SlipConfig(turn_seat_tol=0.0)
    found = SlipWatch(no_allowance).during_turn(
        re_seat, MASS_KG, com, PRIOR_COV_M2, G_WORLD, before, f0
    )
    assert found is not None  # without the allowance: a slip
    watch = SlipWatch(SlipConfig())
    assert watch.during_turn(re_seat, MASS_KG, com, PRIOR_COV_M2, G_WORLD, before, f0) is None
    slipped = _first_turn(angle_deg=angle_deg, slip_t_s=2.0, slip_rad=0.1)[0]
    ev = watch.during_turn(slipped, MASS_KG, com, PRIOR_COV_M2, G_WORLD, before, f0)
    assert ev is not None and 2.0 < ev.t_s <= 2.5


def test_a_whip_in_a_compliant_grip_is_no_slip() -> None:
    """MuJoCo seed 0, chair g5: a fast turn whips the object in the hand (the force 34 N
    off the rigid body, the torque 8-15 N·m off the model, the object 20 mrad behind the
    hand and back): samples whose force is off the rigid body by ``turn_moving_force_n``
    are neither fitted nor judged; what the whip leaves once still is judged."""
    stream, com, before, f0 = _first_turn(angle_deg=20.0, wobble_nm=0.0)
    t = stream.t_s
    whip = np.exp(-(((t - 2.2) / 0.12) ** 2))  # a 0.3 s swing mid-turn
    u = np.array([0.6, -0.3, 0.74])
    e1 = stream.ee1
    whipped = WrenchStream(
        t,
        SensorStream(
            e1.force_n + 60.0 * whip[:, None] * u[None],
            e1.torque_nm + 4.0 * whip[:, None] * np.array([0.2, 0.9, -0.4])[None],
            e1.quat_world_sensor_wxyz,
        ),
        stream.ee2,
    )
    blind = SlipConfig(turn_moving_force_n=0.0)
    args = (MASS_KG, com, PRIOR_COV_M2, G_WORLD, before, f0)
    assert SlipWatch(blind).during_turn(whipped, *args) is not None
    assert SlipWatch(SlipConfig()).during_turn(whipped, *args) is None
