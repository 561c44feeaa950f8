"""The training set of the shape GP: row kinds, a block of rows, the rows each kind of evidence
contributes (paper Sec. IV), and the growable store the model appends them to."""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from heftkit.shape import _engine
from heftkit.shape._config import GPISConfig

__all__ = [
    "NO_CONTACT",
    "RowBlock",
    "RowKind",
    "TrainingSet",
    "contact_row_template",
    "contact_rows",
    "uniform_rows",
]

#: The contact id of rows that belong to no contact (boundary, cloud, free-space sites).
NO_CONTACT = -1


class RowKind(enum.IntEnum):
    """What a training row says about φ."""

    BOUNDARY = 0
    """φ = σ on the exterior boundary sphere S."""
    CONTACT = 1
    """φ = 0 at a touched point."""
    NORMAL = 2
    """φ = ±ε at x ± ε n."""
    TANGENT = 3
    """φ = 0 at a tangent point of a contact."""
    CLOUD = 4
    """φ = 0 at a point-cloud surface point."""
    FREE = 5
    """An expectation-propagation site for φ > δ at a free-space point."""


@dataclass(frozen=True)
class RowBlock:
    """k training rows, in the GP's centred frame."""

    X: NDArray[np.float64]
    """Inputs (k, 3), m."""
    y: NDArray[np.float64]
    """Targets (k,), m."""
    noise: NDArray[np.float64]
    """Noise variances (k,), m² (the jitter is added by the model)."""
    kind: NDArray[np.int8]
    """:class:`RowKind` of each row (k,)."""
    contact: NDArray[np.intp]
    """Index of the contact each row belongs to (k,), :data:`NO_CONTACT` for none."""

    @property
    def n(self) -> int:
        """Number of rows."""
        return int(self.X.shape[0])

    @classmethod
    def concat(cls, blocks: list[RowBlock]) -> RowBlock:
        """The rows of ``blocks`` one after the other."""
        return cls(
            X=np.concatenate([b.X for b in blocks]),
            y=np.concatenate([b.y for b in blocks]),
            noise=np.concatenate([b.noise for b in blocks]),
            kind=np.concatenate([b.kind for b in blocks]),
            contact=np.concatenate([b.contact for b in blocks]),
        )


def uniform_rows(X: NDArray[np.float64], y: ArrayLike, noise: float, kind: RowKind) -> RowBlock:
    """Rows of one kind and one noise level that belong to no contact."""
    k = X.shape[0]
    return RowBlock(
        X=X,
        y=np.asarray(y, dtype=np.float64),
        noise=np.full(k, noise),
        kind=np.full(k, kind, dtype=np.int8),
        contact=np.full(k, NO_CONTACT, dtype=np.intp),
    )


def contact_rows(
    x: NDArray[np.float64], nrm: NDArray[np.float64], first_index: int, cfg: GPISConfig
) -> RowBlock:
    """Rows of contacts x (m, 3) with outward unit normals (m, 3), contact-major order.

    Each contact gives φ(x) = 0 and φ(x ± εn) = ±ε (the paper), plus, with
    ``cfg.tangent_points``, φ = 0 at three points ``x + ε_t t`` on tangents 120° apart, which
    pin the tangential slope of φ so that ∇φ ∥ n at the contact. The inputs come from one
    compiled loop (:func:`heftkit.shape._engine.contacts.contact_points`).
    """
    eps = cfg.epsilon_m
    m = x.shape[0]
    X = _engine.contact_points(
        np.ascontiguousarray(x, dtype=np.float64),
        np.ascontiguousarray(nrm, dtype=np.float64),
        eps,
        eps * cfg.tangent_scale,
        cfg.tangent_points,
    )
    y, noise, kind = contact_row_template(cfg)
    r = y.shape[0]
    shape = (m, r)
    return RowBlock(
        X=X,
        y=np.broadcast_to(y, shape).ravel(),
        noise=np.broadcast_to(noise, shape).ravel(),
        kind=np.broadcast_to(kind, shape).ravel(),
        contact=np.repeat(np.arange(first_index, first_index + m, dtype=np.intp), r),
    )


def contact_row_template(
    cfg: GPISConfig,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int8]]:
    """The r rows every contact contributes (:func:`contact_rows`), in order: targets (r,),
    m; noise variances (r,), m²; :class:`RowKind` (r,). r = 6 with ``cfg.tangent_points``,
    else 3."""
    eps = cfg.epsilon_m
    y = [0.0, eps, -eps]
    noise = [cfg.noise_contact, cfg.noise_normal, cfg.noise_normal]
    kind = [RowKind.CONTACT, RowKind.NORMAL, RowKind.NORMAL]
    if cfg.tangent_points:
        y += [0.0] * 3
        noise += [cfg.noise_tangent] * 3
        kind += [RowKind.TANGENT] * 3
    return np.array(y), np.array(noise), np.array(kind, dtype=np.int8)


_Scalar = TypeVar("_Scalar", bound=np.generic)

#: Initial row capacity of a :class:`TrainingSet`.
_INITIAL_CAPACITY = 64


class TrainingSet:
    """The rows in the factor, in factor order, in buffers whose capacity doubles.

    Every accessor returns the first :attr:`n` rows (views).
    """

    def __init__(self) -> None:
        self.n = 0
        self._X: NDArray[np.float64] = np.zeros((0, 3))
        self._y: NDArray[np.float64] = np.zeros(0)
        self._noise: NDArray[np.float64] = np.zeros(0)
        self._kind: NDArray[np.int8] = np.zeros(0, dtype=np.int8)
        self._contact: NDArray[np.intp] = np.zeros(0, dtype=np.intp)

    @property
    def X(self) -> NDArray[np.float64]:
        """Inputs (n, 3), m, centred frame."""
        return self._X[: self.n]

    @property
    def y(self) -> NDArray[np.float64]:
        """Targets (n,), m."""
        return self._y[: self.n]

    @property
    def noise(self) -> NDArray[np.float64]:
        """Noise variances (n,), m² (writable view: :meth:`GPIS.downweight_contact`)."""
        return self._noise[: self.n]

    @property
    def kind(self) -> NDArray[np.int8]:
        """:class:`RowKind` per row (n,)."""
        return self._kind[: self.n]

    @property
    def contact(self) -> NDArray[np.intp]:
        """Contact index per row (n,), :data:`NO_CONTACT` for none."""
        return self._contact[: self.n]

    def rows(self, mask: NDArray[np.bool_] | NDArray[np.intp] | None = None) -> RowBlock:
        """A copy of the rows (all, or those selected by ``mask``)."""
        sel = slice(None) if mask is None else mask
        return RowBlock(
            X=self.X[sel].copy(),
            y=self.y[sel].copy(),
            noise=self.noise[sel].copy(),
            kind=self.kind[sel].copy(),
            contact=self.contact[sel].copy(),
        )

    def append(self, block: RowBlock) -> None:
        """Append ``block`` after the current rows."""
        n, k = self.n, block.n
        if n + k > self._X.shape[0]:
            cap = max(2 * self._X.shape[0], n + k, _INITIAL_CAPACITY)
            self._X = _grown(self._X, n, cap)
            self._y = _grown(self._y, n, cap)
            self._noise = _grown(self._noise, n, cap)
            self._kind = _grown(self._kind, n, cap)
            self._contact = _grown(self._contact, n, cap)
        self._X[n : n + k] = block.X
        self._y[n : n + k] = block.y
        self._noise[n : n + k] = block.noise
        self._kind[n : n + k] = block.kind
        self._contact[n : n + k] = block.contact
        self.n = n + k

    def room(
        self, k: int
    ) -> (
        tuple[
            NDArray[np.float64],
            NDArray[np.float64],
            NDArray[np.float64],
            NDArray[np.int8],
            NDArray[np.intp],
        ]
        | None
    ):
        """The buffers ``(X (cap, 3), y, noise, kind, contact)`` if they hold k more rows as
        they are, else None (then :meth:`append` grows them); :meth:`commit` counts rows
        written past :attr:`n` in."""
        if self.n + k > self._X.shape[0]:
            return None
        return self._X, self._y, self._noise, self._kind, self._contact

    def commit(self, k: int) -> None:
        """Count the k rows written past :attr:`n` into :meth:`room`'s buffers as rows."""
        self.n += k

    def replace(self, block: RowBlock) -> None:
        """Make ``block`` the whole training set."""
        self.n = 0
        self.append(block)

    def count(self, kind: RowKind) -> int:
        """Rows of one kind."""
        return int(np.count_nonzero(self.kind == kind))


def _grown(a: NDArray[_Scalar], n: int, cap: int) -> NDArray[_Scalar]:
    """``a`` in a zeroed buffer of ``cap`` rows, its first ``n`` rows copied."""
    new: NDArray[_Scalar] = np.zeros((cap, *a.shape[1:]), dtype=a.dtype)
    new[:n] = a[:n]
    return new
