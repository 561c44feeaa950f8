import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from heftkit.errors import InvalidValueError
from heftkit.estimation import GravityFrame, JointPayloadEstimator, PayloadConfig
from heftkit.sim.logs import PayloadTruth, PoseSchedule, simulate_log

VEC = st.lists(st.floats(-20, 20), min_size=3, max_size=3).filter(lambda v: np.linalg.norm(v) > 0.1)


@settings(max_examples=100, deadline=None)
@given(g=VEC, rotvec=st.lists(st.floats(-3, 3), min_size=3, max_size=3))
def test_gravity_in_the_sensor_frame_is_preserved(g, rotvec) -> None:
    frame = GravityFrame(g)
    q_ws = Rotation.from_rotvec(rotvec).as_quat(scalar_first=True)
    q_gs = frame.to_gravity_frame(q_ws[None])[0]
    g_s_world = Rotation.from_quat(q_ws, scalar_first=True).inv().apply(g)
    g_s_model = (
        Rotation.from_quat(q_gs, scalar_first=True).inv().apply([0, 0, -frame.magnitude_mps2])
    )
    np.testing.assert_allclose(g_s_model, g_s_world, atol=1e-9)
    back = frame.to_world(q_gs[None])[0]
    assert abs(abs(back @ q_ws) - 1) < 1e-9


def test_antiparallel_and_default_gravity() -> None:
    assert GravityFrame().is_identity
    up = GravityFrame([0, 0, 9.81])
    np.testing.assert_allclose(up.R_G_world.apply([0, 0, 1]), [0, 0, -1], atol=1e-12)
    with pytest.raises(InvalidValueError, match="non-zero"):
        GravityFrame([0, 0, 0])


def test_fit_on_aligned_samples_recovers_the_payload_and_world_dwells() -> None:
    g_world = np.array([3.0, -9.0, 1.5])
    frame = GravityFrame(g_world)
    log = simulate_log(
        PayloadTruth(6.0, np.array([0.1, 0.0, -0.15])),
        PoseSchedule(n_poses=5),
        gravity_mps2=frame.magnitude_mps2,
        seed=3,
    )
    world = frame.unalign(log.samples)  # the recording as a tilted world would hold it
    est = frame.estimate_to_world(
        JointPayloadEstimator(PayloadConfig(gravity_mps2=frame.magnitude_mps2))
        .fit(frame.align(world))
        .estimate_
    )
    assert est.mass_kg == pytest.approx(6.0, rel=1e-3)
    np.testing.assert_allclose(est.com_m, [0.1, 0.0, -0.15], atol=2e-3)
    # dwell orientations are in the world frame: they see g_world in the sensor frame
    R = Rotation.from_quat(est.diagnostics.dwell_quats_wxyz, scalar_first=True)
    g_s = R.inv().apply(g_world)
    assert np.all(np.abs(np.linalg.norm(g_s, axis=1) - frame.magnitude_mps2) < 1e-9)
