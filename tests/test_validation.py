"""Shared input checks."""

from __future__ import annotations

import numpy as np
import pytest

from heftkit._validation import as_unit_vectors
from heftkit.errors import InvalidValueError, ShapeError


def test_unit_vectors_are_normalised_within_tolerance() -> None:
    v = as_unit_vectors([[0.0, 0.0, 1.0005], [0.6, 0.8, 0.0]], (None, 3), "n")
    np.testing.assert_allclose(np.linalg.norm(v, axis=1), 1.0, atol=1e-15)
    np.testing.assert_allclose(v[0], [0.0, 0.0, 1.0])


def test_non_unit_vectors_name_the_worst_length() -> None:
    with pytest.raises(InvalidValueError, match=r"n must be unit vectors .* length 2"):
        as_unit_vectors([[0.0, 0.0, 1.0], [0.0, 2.0, 0.0]], (None, 3), "n")
    with pytest.raises(InvalidValueError, match="unit vectors"):
        as_unit_vectors([0.0, 0.0, 1.0005], (3,), "n", tolerance=1e-6)
    with pytest.raises(ShapeError):
        as_unit_vectors([0.0, 1.0], (3,), "n")


def test_positive_fields_reject_non_numbers_and_bools_with_config_error() -> None:
    from dataclasses import dataclass

    from heftkit._validation import check_positive_fields
    from heftkit.errors import ConfigError

    @dataclass
    class _Cfg:
        a: object = 1.0

    check_positive_fields(_Cfg(np.float64(2.0)), "a")
    for bad in ("2", True, None, -1.0, float("nan"), 0.0):
        with pytest.raises(ConfigError, match=r"_Cfg\.a"):
            check_positive_fields(_Cfg(bad), "a")
    check_positive_fields(_Cfg(0.0), "a", allow_zero=True)
