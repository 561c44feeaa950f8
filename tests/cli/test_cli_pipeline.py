"""The whole data flow through the CLI: touch, log, estimate, shape, plan."""

import json

import numpy as np
import pytest
import trimesh

from heftkit.cli import main


def run(argv) -> None:
    assert main(argv) == 0


def test_probe_log_estimate_shape_plan(tmp_path, capsys) -> None:
    d = tmp_path
    run(
        [
            "simulate-probe",
            "pallet",
            "--contacts",
            "30",
            "--seed",
            "2",
            "--out",
            str(d / "c.csv"),
            "--truth",
            str(d / "t.json"),
            "--mesh",
            str(d / "true.ply"),
        ]
    )
    truth = json.loads((d / "t.json").read_text())
    com = ",".join(f"{x:.6f}" for x in truth["com_m"])
    run(
        [
            "simulate-log",
            "--mass",
            str(truth["mass_kg"]),
            f"--com={com}",  # '=' so that a negative first component parses
            "--kicks",
            "1",
            "--seed",
            "5",
            "--out",
            str(d / "log.csv"),
        ]
    )
    run(["estimate", str(d / "log.csv"), "--out", str(d / "est.json")])
    est = json.loads((d / "est.json").read_text())
    assert est["mass_kg"] == pytest.approx(truth["mass_kg"], rel=0.005)
    assert np.linalg.norm(np.subtract(est["com_m"], truth["com_m"])) < 0.005
    run(["shape", str(d / "c.csv"), "--out", str(d / "est.glb"), "--json", str(d / "s.json")])
    assert (d / "est.glb").stat().st_size > 0
    run(
        [
            "plan",
            str(d / "est.json"),
            str(d / "c.csv"),
            "--gravity=0,0,-9.80665",
            "--out",
            str(d / "plan.json"),
        ]
    )
    plan = json.loads((d / "plan.json").read_text())
    assert plan["decision"] == "grasp"
    assert plan["predicted_wrench_norm_ee1"] < 0.7 * plan["initial_wrench_norm_ee1"]
    true_mesh = trimesh.load(d / "true.ply", force="mesh")
    _, dist, _ = trimesh.proximity.closest_point(true_mesh, [plan["support_point_m"]])
    assert dist[0] < 0.02
    # The support pushes into the object: against the outward normal.
    assert np.dot(plan["support_force_n"], plan["support_normal"]) < 0
    capsys.readouterr()


def test_unknown_object_lists_valid_names(tmp_path, capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["simulate-probe", "piano", "--out", str(tmp_path / "c.csv")])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and err.count("\n") == 1
    assert "piano" in err and "chair" in err
