"""``heftkit plan``: round trip through EST.json and CONTACTS.csv, physics of PLAN.json, bad input."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from heftkit.cli import main
from heftkit.estimation import PayloadEstimate
from heftkit.io._atomic import atomic_write_json
from heftkit.io._contacts import ContactSet, write_contacts
from heftkit.planning._statics import (
    gravity_wrench,
    remainder_wrench_ee1,
    support_wrench,
    wrench_norms,
)
from heftkit.sim.objects import BoxPart
from surfaces import box_face_contacts

#: A 0.6 x 0.4 x 0.3 m box held at the centre of its +x face; EE1 frame = object frame shifted.
HALF = np.array([0.3, 0.2, 0.15])
GRASP = np.array([0.3, 0.0, 0.0])


def _box_contacts(n_per_face: int = 6, seed: int = 0) -> ContactSet:
    box = box_face_contacts(BoxPart((0.0, 0.0, 0.0), tuple(2 * HALF)), n_per_face, seed)
    free = np.array([[0.0, 0.0, 0.5], [0.0, 0.0, -0.5], [-0.6, 0.0, 0.0]])
    return ContactSet(box.points_m - GRASP, box.normals, free - GRASP)


def _write_inputs(tmp_path: Path, mass: float = 10.0, com_std: float = 0.005) -> tuple[str, str]:
    est = PayloadEstimate(
        mass_kg=mass, mass_std_kg=0.1, com_m=-GRASP, com_cov_m2=np.eye(3) * com_std**2
    )
    est_path, csv_path = tmp_path / "est.json", tmp_path / "contacts.csv"
    atomic_write_json(est_path, est.to_json_dict())
    write_contacts(csv_path, _box_contacts())
    return str(est_path), str(csv_path)


def test_round_trip_and_physics(tmp_path: Path) -> None:
    est, csv = _write_inputs(tmp_path)
    out = tmp_path / "plan.json"
    g = np.array([0.0, 0.0, -9.81])
    rc = main(["plan", est, csv, "--gravity=0,0,-9.81", "--out", str(out)])
    assert rc == 0
    plan = json.loads(out.read_text())
    for key in (
        "support_point_m",
        "support_normal",
        "support_force_n",
        "initial_wrench_norm_ee1",
        "predicted_wrench_norm_ee1",
        "predicted_wrench_norm_ee2",
        "confidence",
        "decision",
        "next_probe",
    ):
        assert key in plan
    x, n_out, f = (
        np.array(plan[k]) for k in ("support_point_m", "support_normal", "support_force_n")
    )
    com = -GRASP
    w_g = gravity_wrench(10.0, com, g)
    # The default norm ‖f‖ + ‖τ‖/L, L = EE1's torque limit over its force limit.
    length = plan["norm_length_m"]
    assert plan["wrench_norm"] == "limits" and 0 < length < 1
    assert plan["initial_wrench_norm_ee1"] == pytest.approx(98.1 + 0.3 * 98.1 / length)
    # A frictionless push along the inward normal, reported norms = statics of that push.
    assert np.linalg.norm(n_out) == pytest.approx(1.0)
    assert np.dot(f, -n_out) == pytest.approx(np.linalg.norm(f), rel=1e-9)
    n1 = wrench_norms(remainder_wrench_ee1(w_g, support_wrench(x[None], f[None])), length)[0]
    # Predicted norms are expectations over the posterior: close to the point estimate.
    assert plan["predicted_wrench_norm_ee1"] == pytest.approx(n1, rel=0.02)
    assert plan["predicted_wrench_norm_ee2"] == pytest.approx(np.linalg.norm(f))
    # The support lies on the box's underside beyond the COM and takes a large share.
    assert x[2] == pytest.approx(-0.15, abs=0.01)
    assert x[0] < -0.3
    assert n_out[2] < -0.95
    assert plan["predicted_wrench_norm_ee1"] < 0.6 * plan["initial_wrench_norm_ee1"]
    assert plan["decision"] == "grasp" and plan["next_probe"] is None
    assert 0.0 <= plan["confidence"] <= 1.0
    touch = plan["confirm_touch"]  # a better off-contact support to confirm, or null
    if touch is not None:
        assert set(touch) >= {"point_m", "direction", "force_n", "predicted_larger_norm"}
        assert touch["predicted_larger_norm"] < touch["best_contact_larger_norm"]
        assert np.linalg.norm(touch["direction"]) == pytest.approx(1.0)


def test_gravity_direction_and_workspace(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    est, csv = _write_inputs(tmp_path)
    # Gravity along −x of EE1 (the hand turned): the support must push along +x.
    rc = main(
        [
            "plan",
            est,
            csv,
            "--gravity=-9.81,0,0",
            "--workspace=-1,-0.5,-0.5,0.2,0.5,0.5",
        ]
    )
    assert rc == 0
    plan = json.loads(capsys.readouterr().out)
    f = np.array(plan["support_force_n"])
    assert f[0] > 0.9 * np.linalg.norm(f)
    assert np.all(np.array(plan["support_point_m"]) <= [0.2, 0.5, 0.5])


def test_uncertain_com_asks_for_a_probe(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    est, csv = _write_inputs(tmp_path, com_std=0.3)
    assert main(["plan", est, csv, "--gravity=0,0,-9.81"]) == 0
    plan = json.loads(capsys.readouterr().out)
    assert plan["decision"] == "probe_com"
    assert plan["next_probe"]["kind"] == "com"
    assert len(plan["next_probe"]["direction"]) == 3


@pytest.mark.parametrize(
    "extra, needle",
    [
        (["--gravity=0,0"], "--gravity"),
        (["--gravity=0,0,0"], "--gravity"),
        (["--gravity=0,0,-9.81", "--workspace=1,1,1,0,0,0"], "workspace"),
        (["--gravity=a,b,c"], "--gravity"),
        (["--gravity=0,0,-9.81", "--workspace=5,5,5,6,6,6"], "domain"),
    ],
)
def test_bad_arguments_exit_2_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], extra: list[str], needle: str
) -> None:
    est, csv = _write_inputs(tmp_path)
    with pytest.raises(SystemExit) as exc:
        main(["plan", est, csv, *extra])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err


def test_bad_files_exit_2_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    est, csv = _write_inputs(tmp_path)
    bad_est = tmp_path / "bad.json"
    bad_est.write_text("{not json")
    bad_csv = tmp_path / "bad.csv"
    bad_csv.write_text("x,y,z\n1,2,3\n")
    for args in (
        [str(bad_est), csv],
        [est, str(bad_csv)],
        [est, str(tmp_path / "missing.csv")],
    ):
        with pytest.raises(SystemExit) as exc:
            main(["plan", *args, "--gravity=0,0,-9.81"])
        assert exc.value.code == 2
        assert capsys.readouterr().err.count("\n") == 1


def test_old_input_flags_still_work_and_say_they_are_deprecated(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    est, csv = _write_inputs(tmp_path)
    assert main(["plan", "--estimate", est, "--contacts", csv, "--gravity=0,0,-9.81"]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["decision"] in ("grasp", "probe_com", "probe_shape")
    warnings = captured.err.splitlines()
    assert len(warnings) == 2
    assert all(w.startswith("heftkit: warning: --") and "deprecated" in w for w in warnings)
    assert "positional EST.json" in warnings[0]


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--gravity=0,0,-9.81"], "missing input EST.json"),
        (["{est}", "--gravity=0,0,-9.81"], "missing input CONTACTS.csv"),
        (["{est}", "{csv}", "--estimate", "{est}", "--gravity=0,0,-9.81"], "once"),
    ],
)
def test_inputs_missing_or_twice_exit_2_one_prefix(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], needle: str
) -> None:
    est, csv = _write_inputs(tmp_path)
    with pytest.raises(SystemExit) as exc:
        main(["plan", *(a.format(est=est, csv=csv) for a in args)])
    assert exc.value.code == 2
    err = capsys.readouterr().err.splitlines()[-1]
    assert needle in err
    assert err.startswith("heftkit: error: plan: ")
    assert "error: heftkit" not in err and err.count("error:") == 1


def test_usage_error_has_one_prefix(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    est, csv = _write_inputs(tmp_path)
    with pytest.raises(SystemExit):
        main(["plan", est, csv])
    assert capsys.readouterr().err == (
        "heftkit: error: plan: the following arguments are required: --gravity\n"
    )
