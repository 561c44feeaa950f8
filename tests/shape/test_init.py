"""The public face of heftkit.shape: the documented names, one import path each, no numba."""

from __future__ import annotations

import subprocess
import sys

import heftkit.shape as shape

DOCUMENTED = {
    "GPIS",
    "GPISConfig",
    "GPIS_PRESETS",
    "THIN_MEMBERS_R_FACTOR",
    "GPISPrediction",
    "ThinPlateKernel",
    "MESH_FORMATS",
    "MeshConfig",
    "export_mesh",
    "extract_mesh",
    "read_mesh",
    "sigma_colours",
    "SIGMA_COLOUR_MAX_M",
    "R_GLTF_FRAME",
    "ShapeScores",
    "chamfer_distance",
    "implicit_inside",
    "score_shape",
    "NextTouchConfig",
    "TouchCandidate",
    "next_touches",
}


def test_all_is_the_documented_set_and_each_name_resolves() -> None:
    assert set(shape.__all__) == DOCUMENTED
    assert len(shape.__all__) == len(DOCUMENTED)
    for name in shape.__all__:
        assert getattr(shape, name) is not None
        assert name in (shape.__doc__ or ""), f"{name} is not in the package docstring"


def test_every_submodule_is_private() -> None:
    """One import path per name: the modules behind the public names are all private."""
    import pkgutil

    public = [m.name for m in pkgutil.iter_modules(shape.__path__) if not m.name.startswith("_")]
    assert public == []


def test_import_does_not_load_numba_and_the_engine_loads_on_first_use() -> None:
    code = (
        "import sys; import heftkit.shape; from heftkit.shape import _engine; "
        "a = 'numba' in sys.modules; _engine.run_blocks; b = 'numba' in sys.modules; "
        "_engine.kernel_fill; print(a, b, 'numba' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    # threads alone need no numba; the first compiled loop brings it in
    assert out.stdout.split() == ["False", "False", "True"]


def test_engine_rejects_unknown_names() -> None:
    import pytest

    from heftkit.shape import _engine

    with pytest.raises(AttributeError, match="no_such_loop"):
        _engine.no_such_loop  # noqa: B018
