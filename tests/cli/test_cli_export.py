"""``heftkit export``: EST.json → URDF / YAML through the CLI."""

import json
from pathlib import Path

import numpy as np
import pytest

from heftkit.cli import main

EXAMPLE = Path(__file__).parents[2] / "examples/data/example_log.csv"


def bad(argv, capsys) -> str:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    err = capsys.readouterr().err
    assert exc.value.code == 2 and err.count("\n") == 1 and "Traceback" not in err
    return err


@pytest.fixture(scope="module")
def est_path(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("est") / "est.json"
    assert main(["estimate", str(EXAMPLE), "--out", str(out)]) == 0
    return out


def test_urdf_and_yaml_from_the_cli(tmp_path, capsys, est_path) -> None:
    yourdfpy = pytest.importorskip("yourdfpy")
    urdf, yaml = tmp_path / "p.urdf", tmp_path / "p.yaml"
    assert (
        main(
            [
                "export",
                str(est_path),
                "--urdf",
                str(urdf),
                "--yaml",
                str(yaml),
                "--box",
                "0.5,0.4,0.3",
            ]
        )
        == 0
    )
    assert "solid box" in capsys.readouterr().err
    est = json.loads(est_path.read_text())
    link = yourdfpy.URDF.load(str(urdf), load_meshes=False, build_scene_graph=False).robot.links[0]
    assert link.inertial.mass == pytest.approx(est["mass_kg"], rel=1e-8)
    np.testing.assert_allclose(link.inertial.origin[:3, 3], est["com_m"], rtol=1e-8)
    assert 'sensor_frame: "ft_sensor"' in yaml.read_text()


def test_hand_frame_estimate_exports_the_sensor_frame_cog(tmp_path, capsys) -> None:
    out = tmp_path / "est.json"
    pose = "--hand-pose=0,0,0.1,1,0,0,0"
    assert main(["estimate", str(EXAMPLE), pose, "--frame", "hand", "--out", str(out)]) == 0
    sensor = tmp_path / "s.json"
    assert main(["estimate", str(EXAMPLE), "--out", str(sensor)]) == 0
    yaml = tmp_path / "p.yaml"
    assert main(["export", str(out), "--yaml", str(yaml)]) == 0
    from ruamel.yaml import YAML

    pos = YAML(typ="safe").load(yaml.read_text())["gravity_compensation"]["ros__parameters"]["CoG"][
        "pos"
    ]
    np.testing.assert_allclose(pos, json.loads(sensor.read_text())["com_m"], rtol=1e-9)


def test_bad_exports_exit_2(tmp_path, capsys, est_path) -> None:
    assert "nothing to write" in bad(["export", str(est_path)], capsys)
    assert "not both" in bad(
        ["export", str(est_path), "--urdf", "x.urdf", "--mesh", "m.ply", "--box", "1,1,1"], capsys
    )
    zero = tmp_path / "zero.json"
    zero.write_text(json.dumps({**json.loads(est_path.read_text()), "mass_kg": 0.0}))
    assert "needs a payload" in bad(
        ["export", str(zero), "--urdf", str(tmp_path / "z.urdf")], capsys
    )
    assert "--box must be 3" in bad(
        ["export", str(est_path), "--urdf", str(tmp_path / "b.urdf"), "--box", "1,2"], capsys
    )
