import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from heftkit import InvalidValueError, ShapeError, Transform, Wrench, adjoint, transform_wrench
from heftkit.spatial import rotation_from_orthonormal, rotation_from_quat_wxyz, skew

vec3 = st.lists(st.floats(-2.0, 2.0), min_size=3, max_size=3).map(np.array)
quat = (
    st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4)
    .map(np.array)
    .filter(lambda q: np.linalg.norm(q) > 0.1)
    .map(lambda q: q / np.linalg.norm(q))
)


def make(q: np.ndarray, t: np.ndarray) -> Transform:
    return Transform.from_quat_wxyz(q, t)


def test_skew_is_cross_product() -> None:
    a, b = np.array([1.0, -2.0, 0.5]), np.array([0.3, 0.1, -4.0])
    np.testing.assert_allclose(skew(a) @ b, np.cross(a, b))


def test_quaternion_is_scalar_first() -> None:
    # 90 deg about z: (w, x, y, z) = (cos 45, 0, 0, sin 45) maps x to y.
    T = Transform.from_quat_wxyz([np.sqrt(0.5), 0, 0, np.sqrt(0.5)])
    np.testing.assert_allclose(T.apply([1.0, 0, 0]), [0, 1.0, 0], atol=1e-12)
    np.testing.assert_allclose(T.quat_wxyz(), [np.sqrt(0.5), 0, 0, np.sqrt(0.5)])


@settings(max_examples=50, deadline=None)
@given(quat, vec3, quat, vec3)
def test_composition_and_inverse(q1, t1, q2, t2) -> None:
    A, B = make(q1, t1), make(q2, t2)
    np.testing.assert_allclose((A @ B).as_matrix(), A.as_matrix() @ B.as_matrix(), atol=1e-12)
    np.testing.assert_allclose((A @ A.inverse()).as_matrix(), np.eye(4), atol=1e-12)
    np.testing.assert_allclose(adjoint(A @ B), adjoint(A) @ adjoint(B), atol=1e-10)


@settings(max_examples=50, deadline=None)
@given(quat, vec3, vec3, vec3)
def test_wrench_transform_matches_physics(q, t, f_point, p_point) -> None:
    """A point force moved by the adjoint equals the same force about the other origin."""
    T_a_b = make(q, t)
    w_a = Wrench.point_force(f_point, p_point)  # force at p_point, all in frame a
    w_b = transform_wrench(T_a_b, w_a)
    T_b_a = T_a_b.inverse()
    f_b = T_b_a.rotation.apply(f_point)
    p_b = T_b_a.apply(p_point)
    np.testing.assert_allclose(w_b.force_n, f_b, atol=1e-10)
    np.testing.assert_allclose(w_b.torque_nm, np.cross(p_b, f_b), atol=1e-10)
    # Round trip back to a.
    back = transform_wrench(T_b_a, w_b)
    np.testing.assert_allclose(back.as_vector(), w_a.as_vector(), atol=1e-10)


@settings(max_examples=30, deadline=None)
@given(quat, vec3, vec3, vec3, vec3, vec3)
def test_power_is_frame_invariant(q, t, v, om, f, tau) -> None:
    """twistᵀ wrench is the same in both frames: Ad maps twists, Adᵀ maps wrenches."""
    T_a_b = make(q, t)
    twist_b = np.concatenate([v, om])
    twist_a = adjoint(T_a_b) @ twist_b
    w_a = Wrench(f, tau)
    w_b = transform_wrench(T_a_b, w_a)
    assert np.isclose(twist_a @ w_a.as_vector(), twist_b @ w_b.as_vector(), atol=1e-9)


def test_wrench_norm_is_papers() -> None:
    assert Wrench([3.0, 4.0, 0.0], [0.0, 0.0, 2.0]).norm() == pytest.approx(7.0)


def test_bad_inputs_raise_named_errors() -> None:
    with pytest.raises(ShapeError, match=r"\(3,\)"):
        Wrench([1.0, 2.0], [0.0, 0.0, 0.0])
    with pytest.raises(InvalidValueError, match="non-finite"):
        Wrench([np.nan, 0, 0])
    with pytest.raises(InvalidValueError, match="norm 2"):
        rotation_from_quat_wxyz([2.0, 0, 0, 0])
    with pytest.raises(InvalidValueError):
        Transform(Rotation.random(2, random_state=0))


@given(quat, vec3, st.floats(-1e-3, 1e-3), st.integers(0, 3))
@settings(max_examples=60)
def test_from_matrix_checks_the_last_row_as_allclose_does(
    q: np.ndarray, t: np.ndarray, off: float, k: int
) -> None:
    m = make(q, t).as_matrix()
    m[3, k] += off
    if np.allclose(m[3], [0.0, 0.0, 0.0, 1.0]):
        T = Transform.from_matrix(m)
        np.testing.assert_allclose(T.as_matrix()[:3], m[:3], atol=1e-12)
    else:
        with pytest.raises(InvalidValueError, match="last row"):
            Transform.from_matrix(m)


_UNIT = st.floats(-1.0, 1.0, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(st.tuples(_UNIT, _UNIT, _UNIT, _UNIT), st.tuples(_UNIT, _UNIT, _UNIT, _UNIT))
def test_rotation_from_orthonormal_is_from_matrix_to_the_bit_on_mujoco_matrices(
    qa: tuple[float, float, float, float], qb: tuple[float, float, float, float]
) -> None:
    # The MuJoCo robot's site poses skip SciPy's check (7x faster; EE2's line frames keep
    # it, see cartesian.frame); on the matrices MuJoCo builds (from quaternions, and their
    # products) the quaternion must be the same to the bit, or every MuJoCo trial's row
    # would move.
    import mujoco

    mats = []
    for q in (qa, qb):
        q_arr = np.asarray(q, dtype=float)
        if np.linalg.norm(q_arr) < 0.1:
            q_arr = np.array([1.0, 0.0, 0.0, 0.0])
        m = np.zeros(9)
        mujoco.mju_quat2Mat(m, q_arr / np.linalg.norm(q_arr))
        mats.append(m.reshape(3, 3))
    for m in (mats[0], mats[0] @ mats[1]):
        np.testing.assert_array_equal(
            rotation_from_orthonormal(m).as_quat(), Rotation.from_matrix(m).as_quat()
        )
