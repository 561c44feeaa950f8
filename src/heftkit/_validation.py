"""Small argument checks shared by every stage; each raises a named heftkit error."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from heftkit.errors import ConfigError, InvalidValueError, ShapeError

__all__ = [
    "as_array",
    "as_unit_vectors",
    "check_finite",
    "check_positive",
    "check_positive_fields",
]


def as_array(
    value: ArrayLike, shape: tuple[int | None, ...], name: str, *, finite: bool = True
) -> NDArray[np.float64]:
    """Convert ``value`` to a float64 array and check its shape (``None`` = any length).

    Raises
    ------
    ShapeError
        If the number of dimensions or a fixed dimension does not match.
    InvalidValueError
        If ``finite`` and the array holds NaN or infinity.
    """
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidValueError(f"{name} must be numeric: {exc}") from None
    if arr.ndim != len(shape) or any(
        s is not None and a != s for a, s in zip(arr.shape, shape, strict=True)
    ):
        dims = ", ".join("n" if s is None else str(s) for s in shape)
        expected = f"({dims},)" if len(shape) == 1 else f"({dims})"
        raise ShapeError(f"{name} must have shape {expected}, got {arr.shape}")
    if finite:
        check_finite(arr, name)
    return arr


def check_finite(arr: NDArray[Any], name: str) -> None:
    """Raise :class:`InvalidValueError` naming the first non-finite entry of ``arr``."""
    finite = np.isfinite(arr)
    if not finite.all():
        bad = ~finite
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        raise InvalidValueError(
            f"{name} holds {int(bad.sum())} non-finite value(s), first at index {idx}: {arr[idx]!r}"
        )


def check_positive(value: float, name: str, *, allow_zero: bool = False) -> None:
    """Raise :class:`ConfigError` unless ``value`` is a finite number > 0 (>= 0 if allowed)."""
    ok = np.isfinite(value) and (value >= 0 if allow_zero else value > 0)
    if not ok:
        bound = ">= 0" if allow_zero else "> 0"
        raise ConfigError(f"{name} must be finite and {bound}, got {value!r}")


def check_positive_fields(obj: object, *names: str, allow_zero: bool = False) -> None:
    """:func:`check_positive` on each named attribute of a configuration object.

    The message names the field as ``ClassName.field`` (for a frozen dataclass's
    ``__post_init__``).
    """
    for name in names:
        value = getattr(obj, name)
        label = f"{type(obj).__name__}.{name}"
        if isinstance(value, bool) or not isinstance(value, int | float | np.number):
            raise ConfigError(f"{label} must be a number, got {value!r}")
        check_positive(float(value), label, allow_zero=allow_zero)


#: Default tolerance on the length of a unit vector (|‖v‖ − 1| at most this).
UNIT_TOLERANCE = 1e-3


def as_unit_vectors(
    value: ArrayLike,
    shape: tuple[int | None, ...],
    name: str,
    tolerance: float = UNIT_TOLERANCE,
) -> NDArray[np.float64]:
    """:func:`as_array` of vectors along the last axis, each of length 1 ± ``tolerance``,
    returned normalised; otherwise :class:`InvalidValueError` naming the worst length."""
    arr = as_array(value, shape, name)
    length = np.linalg.norm(arr, axis=-1, keepdims=True)
    dev = np.abs(length - 1.0)
    if dev.size and not np.all(dev <= tolerance):
        worst = float(length.reshape(-1)[int(np.argmax(np.nan_to_num(dev, nan=np.inf)))])
        raise InvalidValueError(
            f"{name} must be unit vectors (length 1 ± {tolerance:g}), got length {worst:.6g}"
        )
    out: NDArray[np.float64] = arr / length
    return out
