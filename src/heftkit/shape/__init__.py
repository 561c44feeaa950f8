"""Shape from touch: a Gaussian-process implicit surface (paper Sec. IV) and its tools.

The public names, each importable from here only:

* the model: :class:`GPIS` (fit, update, predict), :class:`GPISConfig` (and its named
  models :meth:`GPISConfig.preset`, :data:`GPIS_PRESETS`, :data:`THIN_MEMBERS_R_FACTOR`),
  :class:`GPISPrediction`, :class:`ThinPlateKernel`;
* meshing: :func:`extract_mesh`, :func:`export_mesh`, :func:`read_mesh`, :class:`MeshConfig`,
  :data:`MESH_FORMATS`, :data:`R_GLTF_FRAME` (GLB files are y-up), and the one σ colouring
  :func:`sigma_colours` on the fixed scale 0 → :data:`SIGMA_COLOUR_MAX_M`;
* scoring against a ground truth: :func:`score_shape`, :class:`ShapeScores`,
  :func:`chamfer_distance`, :func:`implicit_inside`;
* where to touch next: :func:`next_touches`, :class:`NextTouchConfig`,
  :class:`TouchCandidate`.

Everything else is private: the facade :mod:`._gpis`, the numpy model :mod:`._model` and the
engine room :mod:`._engine` (numba loops, BLAS without the GIL, threads; loaded on first use,
so this import does not load numba).
"""

from heftkit.shape._config import GPIS_PRESETS, THIN_MEMBERS_R_FACTOR, GPISConfig
from heftkit.shape._gpis import GPIS, GPISPrediction
from heftkit.shape._mesh import (
    MESH_FORMATS,
    R_GLTF_FRAME,
    SIGMA_COLOUR_MAX_M,
    MeshConfig,
    export_mesh,
    extract_mesh,
    read_mesh,
    sigma_colours,
)
from heftkit.shape._metrics import ShapeScores, chamfer_distance, implicit_inside, score_shape
from heftkit.shape._model.kernel import ThinPlateKernel
from heftkit.shape._next_touch import NextTouchConfig, TouchCandidate, next_touches

__all__ = [
    "GPIS",
    "GPIS_PRESETS",
    "MESH_FORMATS",
    "R_GLTF_FRAME",
    "SIGMA_COLOUR_MAX_M",
    "THIN_MEMBERS_R_FACTOR",
    "GPISConfig",
    "GPISPrediction",
    "MeshConfig",
    "NextTouchConfig",
    "ShapeScores",
    "ThinPlateKernel",
    "TouchCandidate",
    "chamfer_distance",
    "export_mesh",
    "extract_mesh",
    "implicit_inside",
    "next_touches",
    "read_mesh",
    "score_shape",
    "sigma_colours",
]
