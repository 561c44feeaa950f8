import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from heftkit import InvalidValueError, ShapeError
from heftkit.estimation import WrenchSamples
from heftkit.estimation._samples import gravity_in_sensor

quat = (
    st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4)
    .map(np.array)
    .filter(lambda q: np.linalg.norm(q) > 0.1)
    .map(lambda q: q / np.linalg.norm(q))
)


@settings(max_examples=100, deadline=None)
@given(quat, st.floats(1.0, 20.0))
def test_gravity_in_sensor_matches_scipy(q, g) -> None:
    expected = Rotation.from_quat(q, scalar_first=True).inv().apply([0.0, 0.0, -g])
    np.testing.assert_allclose(gravity_in_sensor(q, g), expected, atol=1e-12)
    s = WrenchSamples.from_arrays([0.0], np.zeros((1, 3)), np.zeros((1, 3)), q[None, :])
    np.testing.assert_allclose(g * s.gravity_unit_sensor()[0], expected, atol=1e-12)


def test_validation() -> None:
    with pytest.raises(ShapeError, match=r"\(2, 3\)"):
        WrenchSamples.from_arrays(
            [0.0, 1.0], np.zeros((2, 2)), np.zeros((2, 3)), np.tile([1.0, 0, 0, 0], (2, 1))
        )
    with pytest.raises(InvalidValueError, match="sample 1 has norm 3"):
        WrenchSamples.from_arrays(
            [0.0, 1.0], np.zeros((2, 3)), np.zeros((2, 3)), [[1.0, 0, 0, 0], [3.0, 0, 0, 0]]
        )
    # NaN rows are allowed (rejected later) and reported by valid_mask.
    s = WrenchSamples.from_arrays(
        [0.0, np.nan], np.zeros((2, 3)), np.zeros((2, 3)), np.tile([1.0, 0, 0, 0], (2, 1))
    )
    assert s.valid_mask.tolist() == [True, False]
