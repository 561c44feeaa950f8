"""The robot interface's helpers for drivers (heftkit.behaviour.robot)."""

import numpy as np

from heftkit.behaviour.robot import SensorStream, WrenchStream, concat_streams


def _stream(t: list[float], offset: float) -> WrenchStream:
    n = len(t)
    f = np.full((n, 3), offset)
    q = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
    side = SensorStream(f, 2.0 * f, q)
    return WrenchStream(np.asarray(t, dtype=float), side, SensorStream(-f, -2.0 * f, q))


def test_segments_join_in_order_skipping_none_and_empty() -> None:
    a, b = _stream([0.01, 0.02], 1.0), _stream([0.03], 5.0)
    out = concat_streams([None, a, _stream([], 9.0), b])
    assert out is not None
    np.testing.assert_array_equal(out.t_s, [0.01, 0.02, 0.03])
    np.testing.assert_array_equal(out.ee1.force_n[:, 0], [1.0, 1.0, 5.0])
    np.testing.assert_array_equal(out.ee2.torque_nm[:, 0], [-2.0, -2.0, -10.0])
    assert out.ee1.quat_world_sensor_wxyz.shape == (3, 4)


def test_one_segment_is_returned_as_is_and_none_when_empty() -> None:
    a = _stream([0.5], 1.0)
    assert concat_streams([None, a]) is a
    assert concat_streams([None, _stream([], 1.0)]) is None
    assert concat_streams([]) is None
