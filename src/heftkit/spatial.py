"""Rigid-body basics: wrenches, SE(3) transforms and the adjoint that moves wrenches.

All rotation algebra is delegated to :class:`scipy.spatial.transform.Rotation`.
Quaternions are always **(w, x, y, z)**, scalar first.

Conventions
-----------
* ``T_a_b`` is the pose of frame *b* in frame *a*: a point ``p_b`` maps to
  ``p_a = R_a_b @ p_b + t_a_b``.
* Twists are ordered (v, ω) and wrenches (f, τ), both 6-vectors.
* The adjoint of ``T_a_b`` maps twists in *b* to twists in *a*::

      Ad(T_a_b) = [[R, [t]× R],
                   [0,     R ]]

  and its transpose maps a wrench expressed in *a* (at *a*'s origin) to the same wrench
  expressed in *b* (at *b*'s origin): ``w_b = Ad(T_a_b)ᵀ w_a`` (Murray, Li & Sastry,
  *A Mathematical Introduction to Robotic Manipulation*, 1994, §2.5). This is the paper's
  ``w_r² = Ad_{g12}ᵀ w_r¹`` with ``g12 = T_ee1_ee2``.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from heftkit._validation import as_array
from heftkit.errors import InvalidValueError

__all__ = [
    "QUATERNION_NORM_TOLERANCE",
    "Transform",
    "Wrench",
    "adjoint",
    "rotation_from_orthonormal",
    "rotation_from_quat_wxyz",
    "skew",
    "transform_wrench",
]

#: Largest accepted deviation of a quaternion's norm from 1 before it is called invalid.
QUATERNION_NORM_TOLERANCE = 1e-2


def skew(v: ArrayLike) -> NDArray[np.float64]:
    """The cross-product matrix ``[v]×`` (3, 3) of ``v`` (3,), so ``[v]× u = v × u``."""
    x, y, z = as_array(v, (3,), "v")
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def _takes_assume_valid() -> bool:
    try:
        return "assume_valid" in inspect.signature(Rotation.from_matrix).parameters
    except (TypeError, ValueError):  # a compiled signature inspect cannot read
        return False


#: Whether this SciPy's ``Rotation.from_matrix`` takes ``assume_valid`` (SciPy 1.17).
_ASSUME_VALID = _takes_assume_valid()


def rotation_from_orthonormal(matrix: NDArray[np.float64]) -> Rotation:
    """The rotation of a matrix (3, 3) that is orthonormal with det +1 to rounding, as a
    simulator computes it from quaternions (MuJoCo's ``site_xmat``: a product of
    quaternion matrices). SciPy's validity check and orthogonalisation are skipped where
    SciPy can (``assume_valid``, 1.17+): 30 against 230 µs a call, the same quaternion to
    the bit on such matrices (20,000 MuJoCo products checked; tested). A matrix built from
    axes that were made orthogonal numerically is not one (a cancellation leaves ~1e-12:
    SciPy's orthogonalisation then moves the bits), nor is one from elsewhere: those go
    through ``Rotation.from_matrix`` or :meth:`Transform.from_matrix`, which check it."""
    if _ASSUME_VALID:
        return Rotation.from_matrix(matrix, assume_valid=True)
    return Rotation.from_matrix(matrix)


def rotation_from_quat_wxyz(
    quat_wxyz: ArrayLike, *, tolerance: float = QUATERNION_NORM_TOLERANCE
) -> Rotation:
    """Rotation(s) from unit quaternion(s) ``(w, x, y, z)``, shape (4,) or (n, 4).

    Raises
    ------
    InvalidValueError
        If a quaternion's norm differs from 1 by more than ``tolerance`` (it is then
        most likely not a quaternion at all) or holds NaN.
    """
    q = np.asarray(quat_wxyz, dtype=np.float64)
    if q.shape[-1:] != (4,) or q.ndim > 2:
        raise InvalidValueError(
            f"quaternion (w, x, y, z) must have shape (4,) or (n, 4), got {q.shape}"
        )
    norms = np.linalg.norm(q, axis=-1)
    bad = ~np.isfinite(norms) | (np.abs(norms - 1.0) > tolerance)
    if np.any(bad):
        first = int(np.flatnonzero(np.atleast_1d(bad))[0])
        raise InvalidValueError(
            f"quaternion (w, x, y, z) at index {first} has norm {np.atleast_1d(norms)[first]:.6g}, "
            f"expected 1 ± {tolerance}"
        )
    return Rotation.from_quat(q, scalar_first=True)


@dataclass(frozen=True)
class Wrench:
    """A force/torque pair expressed in one frame, about that frame's origin."""

    force_n: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    """Force (3,), N."""
    torque_nm: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    """Torque (3,) about the frame origin, N·m."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "force_n", as_array(self.force_n, (3,), "force_n"))
        object.__setattr__(self, "torque_nm", as_array(self.torque_nm, (3,), "torque_nm"))

    @classmethod
    def from_vector(cls, w: ArrayLike) -> Wrench:
        """Build from a 6-vector ordered (f, τ)."""
        arr = as_array(w, (6,), "wrench")
        return cls(arr[:3].copy(), arr[3:].copy())

    def as_vector(self) -> NDArray[np.float64]:
        """The 6-vector (f, τ)."""
        return np.concatenate([self.force_n, self.torque_nm])

    def norm(self) -> float:
        """The paper's wrench norm ``‖f‖ + ‖τ‖`` (Section V-B); mixes N and N·m on purpose."""
        return float(np.linalg.norm(self.force_n) + np.linalg.norm(self.torque_nm))

    def __add__(self, other: Wrench) -> Wrench:
        return Wrench(self.force_n + other.force_n, self.torque_nm + other.torque_nm)

    def __neg__(self) -> Wrench:
        return Wrench(-self.force_n, -self.torque_nm)

    @classmethod
    def point_force(cls, force_n: ArrayLike, point_m: ArrayLike) -> Wrench:
        """The wrench about the origin of a force ``force_n`` (3,) applied at ``point_m`` (3,)."""
        f = as_array(force_n, (3,), "force_n")
        p = as_array(point_m, (3,), "point_m")
        return cls(f, np.cross(p, f))


#: The last row of a homogeneous matrix, and how far each entry may be from it
#: (``np.allclose``'s defaults: 1e-8 + 1e-5 · |entry|).
_LAST_ROW = np.array([0.0, 0.0, 0.0, 1.0])
_LAST_ROW_TOL = 1e-8 + 1e-5 * np.abs(_LAST_ROW)


@dataclass(frozen=True)
class Transform:
    """A rigid transform ``T_a_b`` in SE(3): the pose of frame *b* in frame *a*."""

    rotation: Rotation = field(default_factory=Rotation.identity)
    """Orientation of *b* in *a* (a single scipy Rotation)."""
    translation_m: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    """Origin of *b* in *a* (3,), m."""

    def __post_init__(self) -> None:
        if not isinstance(self.rotation, Rotation) or not self.rotation.single:
            raise InvalidValueError("Transform.rotation must be a single scipy Rotation")
        object.__setattr__(
            self, "translation_m", as_array(self.translation_m, (3,), "translation_m")
        )

    @classmethod
    def identity(cls) -> Transform:
        """The identity transform."""
        return cls()

    @classmethod
    def from_quat_wxyz(
        cls, quat_wxyz: ArrayLike, translation_m: ArrayLike = (0, 0, 0)
    ) -> Transform:
        """From a unit quaternion (w, x, y, z) and a translation (3,) in metres."""
        return cls(
            rotation_from_quat_wxyz(as_array(quat_wxyz, (4,), "quat_wxyz")),
            np.asarray(translation_m, dtype=float),
        )

    @classmethod
    def from_matrix(cls, matrix: ArrayLike) -> Transform:
        """From a homogeneous matrix (4, 4)."""
        m = as_array(matrix, (4, 4), "matrix")
        # np.allclose's test (rtol 1e-5, atol 1e-8) without its overhead: site poses are
        # built from matrices at every control tick of the MuJoCo robot
        if not bool(np.all(np.abs(m[3] - _LAST_ROW) <= _LAST_ROW_TOL)):
            raise InvalidValueError(
                f"last row of a homogeneous matrix must be (0, 0, 0, 1), got {m[3]}"
            )
        return cls(Rotation.from_matrix(m[:3, :3]), m[:3, 3].copy())

    @property
    def rotation_matrix(self) -> NDArray[np.float64]:
        """Rotation matrix (3, 3)."""
        return np.asarray(self.rotation.as_matrix(), dtype=np.float64)

    def as_matrix(self) -> NDArray[np.float64]:
        """Homogeneous matrix (4, 4)."""
        m = np.eye(4)
        m[:3, :3] = self.rotation_matrix
        m[:3, 3] = self.translation_m
        return m

    def quat_wxyz(self) -> NDArray[np.float64]:
        """Orientation as a unit quaternion (w, x, y, z)."""
        return np.asarray(self.rotation.as_quat(scalar_first=True), dtype=np.float64)

    def inverse(self) -> Transform:
        """``T_b_a`` from ``T_a_b``."""
        inv = self.rotation.inv()
        return Transform(inv, -inv.apply(self.translation_m))

    def __matmul__(self, other: Transform) -> Transform:
        """Composition: ``T_a_b @ T_b_c = T_a_c``."""
        return Transform(
            self.rotation * other.rotation,
            self.rotation.apply(other.translation_m) + self.translation_m,
        )

    def apply(self, points_m: ArrayLike) -> NDArray[np.float64]:
        """Map points (3,) or (n, 3) from frame *b* to frame *a*."""
        p = np.asarray(points_m, dtype=np.float64)
        return np.asarray(self.rotation.apply(p), dtype=np.float64) + self.translation_m

    def adjoint(self) -> NDArray[np.float64]:
        """The 6×6 adjoint (twists ordered (v, ω)); see the module docstring."""
        return adjoint(self)


def adjoint(T_a_b: Transform) -> NDArray[np.float64]:
    """The adjoint ``Ad(T_a_b)`` (6, 6) mapping twists (v, ω) in *b* to twists in *a*."""
    R = T_a_b.rotation_matrix
    ad = np.zeros((6, 6))
    ad[:3, :3] = R
    ad[3:, 3:] = R
    ad[:3, 3:] = skew(T_a_b.translation_m) @ R
    return ad


def transform_wrench(T_a_b: Transform, wrench_a: Wrench) -> Wrench:
    """Express a wrench given in frame *a* in frame *b*: ``w_b = Ad(T_a_b)ᵀ w_a``.

    Parameters
    ----------
    T_a_b
        Pose of frame *b* in frame *a*.
    wrench_a
        Wrench expressed in *a*, about *a*'s origin.

    Returns
    -------
    Wrench
        The same physical wrench expressed in *b*, about *b*'s origin.
    """
    return Wrench.from_vector(adjoint(T_a_b).T @ wrench_a.as_vector())
