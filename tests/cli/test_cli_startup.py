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


def test_mujoco_is_not_imported_to_parse_or_plan_the_mujoco_short_sweep() -> None:
    """Planning ``reproduce --sim mujoco`` (its short sweep) imports no ``mujoco``: only
    its trials do."""
    code = (
        "import sys; import heftkit.cli as c; from heftkit.cli import reproduce as r; "
        "p = c.build_parser(); p.parse_args(['estimate', 'x.csv']); "
        "backend, plan = r.plan_sweep(p.parse_args(['reproduce', '--sim', 'mujoco'])); "
        "print(backend.name, len(plan), 'mujoco' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["mujoco", "10", "False"]
