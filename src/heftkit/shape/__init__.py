"""Shape from touch: a Gaussian-process implicit surface (paper Sec. IV)."""

from heftkit.shape.config import GPISConfig
from heftkit.shape.gpis import GPIS, GPISPrediction
from heftkit.shape.kernels import ThinPlateKernel
from heftkit.shape.mesh import MESH_FORMATS, MeshConfig, export_mesh, extract_mesh
from heftkit.shape.metrics import (
    ShapeScores,
    chamfer_distance,
    implicit_inside,
    normal_consistency,
    score_shape,
    volumetric_iou,
)
from heftkit.shape.next_touch import NextTouchConfig, TouchCandidate, next_touches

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
    "normal_consistency",
    "score_shape",
    "volumetric_iou",
]
