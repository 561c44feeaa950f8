"""The CLI must not pay for heavy imports it does not need (every call would)."""

import subprocess
import sys


def test_parser_and_estimation_do_not_import_trimesh_or_matplotlib() -> None:
    code = (
        "import sys; import heftkit.cli as c; c.build_parser(); import heftkit.sim.logs; "
        "import heftkit.estimation; "
        "print(','.join(m for m in ('trimesh', 'matplotlib', 'skimage', 'sklearn') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""
