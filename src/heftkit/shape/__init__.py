"""Shape from touch: a Gaussian-process implicit surface (paper Sec. IV) and its tools.

The public names, each importable from here only:

* the model: :class:`GPIS` (fit, update, predict), :class:`GPISConfig`,
  :class:`GPISPrediction`, :class:`ThinPlateKernel`;
* meshing: :func:`extract_mesh`, :func:`export_mesh`, :class:`MeshConfig`,
  :data:`MESH_FORMATS`;
* scoring against a ground truth: :func:`score_shape`, :class:`ShapeScores`,
  :func:`chamfer_distance`, :func:`implicit_inside`;
* where to touch next: :func:`next_touches`, :class:`NextTouchConfig`,
  :class:`TouchCandidate`.

Everything else is private: the facade :mod:`._gpis`, the numpy model :mod:`._model` and the
engine room :mod:`._engine` (numba loops, BLAS without the GIL, threads; loaded on first use,
so this import does not load numba).
"""

from heftkit.shape._config import GPISConfig
from heftkit.shape._gpis import GPIS, GPISPrediction
from heftkit.shape._mesh import MESH_FORMATS, MeshConfig, export_mesh, extract_mesh
from heftkit.shape._metrics import ShapeScores, chamfer_distance, implicit_inside, score_shape
from heftkit.shape._model.kernel import ThinPlateKernel
from heftkit.shape._next_touch import NextTouchConfig, TouchCandidate, next_touches

__all__ = [
    "GPIS",
    "MESH_FORMATS",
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
    "score_shape",
]
