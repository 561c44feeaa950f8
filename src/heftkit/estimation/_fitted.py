"""The fitted-attribute convention every payload estimator follows (scikit-learn style).

``fit`` (and, where an estimator has one, ``update``) store results that public read-only
properties ending in ``_`` return; reading one before any data raises
:class:`~heftkit.errors.NotFittedError` naming the attribute. Properties rather than a
``__getattr__`` hook, so that a misspelt attribute stays a type error under mypy.
"""

from __future__ import annotations

from typing import TypeVar

from heftkit.errors import NotFittedError

__all__ = ["require_fitted"]

T = TypeVar("T")


def require_fitted(value: T | None, owner: object, name: str, how: str = "fit()") -> T:
    """``value``, or :class:`NotFittedError` naming ``owner``'s attribute ``name`` if None.

    Parameters
    ----------
    value
        What the attribute holds once fitted; None before.
    owner
        The estimator (its class names the error).
    name
        The attribute's name, e.g. ``"estimate_"``.
    how
        What the caller must do first, e.g. ``"fit() or update()"``.
    """
    if value is None:
        raise NotFittedError(f"{type(owner).__name__}.{name} is not available: call {how} first")
    return value
