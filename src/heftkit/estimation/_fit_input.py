"""The batch fit's input and per-sample helpers: a log as time-ordered chunks (with its
rows), the usual log errors undone chunk by chunk, gravity and the static model's prediction
computed in place, and the dwells' mean orientations. Used by
:class:`~heftkit.estimation.JointPayloadEstimator` (``fit`` and ``fit_chunks``)."""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterable, Iterator

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from heftkit.estimation._samples import WORLD_GRAVITY_DIRECTION, WrenchSamples

__all__ = [
    "FIT_CHUNK_ROWS",
    "Undo",
    "dwell_quaternions",
    "gravity_sensor",
    "sorted_chunks",
    "subtract_prediction",
    "undo_chunks",
    "undone",
]


def dwell_quaternions(
    quat_wxyz: NDArray[np.float64], used: NDArray[np.int64], labels: NDArray[np.int64]
) -> NDArray[np.float64]:
    """Mean orientation (w, x, y, z) of each dwell (k, 4): of the rows ``quat_wxyz[used]``
    (n, 4) grouped by ``labels`` (n,), non-decreasing."""
    out = []
    if used.shape[0]:
        bounds = np.flatnonzero(np.diff(np.concatenate([[-1], labels, [labels[-1] + 1]])))
        for a, b in itertools.pairwise(bounds):
            out.append(
                Rotation.from_quat(quat_wxyz[used[a:b]], scalar_first=True)
                .mean()
                .as_quat(scalar_first=True)
            )
    return np.asarray(out).reshape(-1, 4)


#: An undo of a usual log error (:func:`~heftkit.estimation._checks.log_variants`).
Undo = Callable[
    [NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]],
    tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]],
]
#: Rows fed to the selector per chunk by :meth:`JointPayloadEstimator.fit`.
FIT_CHUNK_ROWS = 1 << 16


def undone(chunk: WrenchSamples, undo: Undo | None) -> WrenchSamples:
    if undo is None:
        return chunk
    f, tau, q = undo(chunk.force_n, chunk.torque_nm, chunk.quat_world_sensor_wxyz)
    return WrenchSamples(chunk.t_s, f, tau, q)


def undo_chunks(
    chunks: Iterable[WrenchSamples], undo: Undo | None
) -> Iterator[tuple[WrenchSamples, NDArray[np.int64] | None]]:
    for chunk in chunks:
        yield undone(chunk, undo), None


def sorted_chunks(
    samples: WrenchSamples, undo: Undo | None
) -> Iterator[tuple[WrenchSamples, NDArray[np.int64] | None]]:
    """The valid rows of ``samples`` in time order (stable), in chunks, with their rows."""
    valid = samples.valid_mask
    order = np.flatnonzero(valid)[np.argsort(samples.t_s[valid], kind="stable")]
    n_invalid = int(samples.t_s.shape[0] - order.shape[0])
    if n_invalid:  # counted as rows of the input; the selector drops them
        nan = np.full((n_invalid, 3), np.nan)
        yield (
            WrenchSamples(np.full(n_invalid, np.nan), nan, nan, np.full((n_invalid, 4), np.nan)),
            np.flatnonzero(~valid),
        )
    s = undone(samples, undo)
    for i in range(0, order.shape[0], FIT_CHUNK_ROWS):
        idx = order[i : i + FIT_CHUNK_ROWS]
        yield (
            WrenchSamples(
                s.t_s[idx], s.force_n[idx], s.torque_nm[idx], s.quat_world_sensor_wxyz[idx]
            ),
            idx,
        )


def gravity_sensor(quat_wxyz: NDArray[np.float64], gravity_mps2: float) -> NDArray[np.float64]:
    """Gravity in the sensor frame (n, 3), m/s², of unit quaternions (w, x, y, z) (n, 4)."""
    out = np.empty((3, quat_wxyz.shape[0]))  # channel-major: each component contiguous
    for i in range(0, quat_wxyz.shape[0], FIT_CHUNK_ROWS):
        rot = Rotation.from_quat(quat_wxyz[i : i + FIT_CHUNK_ROWS], scalar_first=True)
        out[:, i : i + FIT_CHUNK_ROWS] = (gravity_mps2 * rot.inv().apply(WORLD_GRAVITY_DIRECTION)).T
    return out.T


def subtract_prediction(
    y: NDArray[np.float64], g_s: NDArray[np.float64], theta: NDArray[np.float64], with_bias: bool
) -> None:
    """``y −= A(g) θ`` in place, channel by channel: f = m g + b_f, τ = h × g + b_τ."""
    m, h = theta[0], theta[1:4]
    torque = np.cross(h, np.eye(3))  # row c: h × e_c, so (h × g)_j = Σ_c g_c (h × e_c)_j
    for j in range(3):
        y[:, j] -= m * g_s[:, j]
        y[:, 3 + j] -= g_s @ torque[:, j]
        if with_bias:
            y[:, j] -= theta[4 + j]
            y[:, 3 + j] -= theta[7 + j]
