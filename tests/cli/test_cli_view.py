"""``heftkit view``: serves a reproduce folder or one plan on 127.0.0.1 and prints the URL;
lists trials; bad input is one line with exit status 2."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "view"))

from view_trial import TRIAL

from heftkit.cli import main
from heftkit.sweep.runner import run_sweep
from heftkit.sweep.statics import STATICS

pytest.importorskip("viser", reason="the view is the optional [view] extra")


@pytest.fixture(scope="module")
def trial_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A reproduce folder with the view tests' trial."""
    out = tmp_path_factory.mktemp("reproduce")
    run_sweep([TRIAL], out, STATICS.run_trial)
    return out


def _err(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    return err


def test_list_and_serve_a_trial(trial_dir: Path, capsys) -> None:
    assert main(["view", str(trial_dir), "--list"]) == 0
    assert capsys.readouterr().out.split() == [TRIAL.name]
    assert main(["view", str(trial_dir), "--port", "0", "--for-s", "0"]) == 0
    out = capsys.readouterr().out
    assert f"heftkit view: trial {TRIAL.name} (" in out and "at http://127.0.0.1:" in out


def _plan_files(tmp_path: Path) -> tuple[Path, Path, Path]:
    from heftkit.io._contacts import write_contacts
    from surfaces import sample_surface

    pts = sample_surface("box", 30, seed=5)
    shift = pts.points_m[0]
    contacts = tmp_path / "contacts.csv"
    write_contacts(contacts, pts.points_m - shift, pts.normals)
    est = tmp_path / "est.json"
    est.write_text(json.dumps({
        "mass_kg": 10.0, "mass_std_kg": 0.1, "com_m": (-shift).tolist(),
        "com_cov_m2": (np.eye(3) * 1e-5).tolist(), "force_bias_n": [0, 0, 0],
        "torque_bias_nm": [0, 0, 0], "n_samples": 10, "n_used": 10, "n_rejected": 0,
        "warnings": [],
    }))  # fmt: skip
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps({"support_point_m": [0, 0, 0], "support_force_n": [0, 0, 20],
                                "decision": "grasp", "confidence": 0.9}))  # fmt: skip
    return contacts, est, plan


def test_serve_one_plan(tmp_path: Path, capsys) -> None:
    contacts, est, plan = _plan_files(tmp_path)
    argv = ["view", "--contacts", str(contacts), "--estimate", str(est), "--plan", str(plan),
            "--gravity=0,0,-9.81", "--port", "0", "--for-s", "0"]  # fmt: skip
    assert main(argv) == 0
    assert f"the plan of {contacts} at http://127.0.0.1:" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        ([], "nothing to show"),
        (["DIR", "--contacts", "c.csv"], "not both"),
        (["--contacts", "c.csv"], "--contacts needs --estimate"),
        (["DIR", "--plan", "p.json"], "are for --contacts"),
        (["DIR", "--port", "70000"], "--port must be in 0..65535, got 70000"),
        (["DIR", "--trial", "sofa"], "--trial 'sofa': no such trial"),
        (["DIR", "--for-s", "-1"], "--for-s must be >= 0"),
    ],
)
def test_bad_input_is_one_line(
    tmp_path: Path,
    trial_dir: Path,
    capsys,
    args: list[str],
    needle: str,
) -> None:
    argv = [str(trial_dir) if a == "DIR" else a for a in args]
    assert needle in _err(capsys, ["view", *argv])


def test_a_plan_that_is_not_json_is_one_line(tmp_path: Path, capsys) -> None:
    contacts, est, plan = _plan_files(tmp_path)
    plan.write_text("{not json")
    err = _err(capsys, ["view", "--contacts", str(contacts), "--estimate", str(est),
                        "--plan", str(plan), "--port", "0", "--for-s", "0"])  # fmt: skip
    assert f"{plan}: not JSON" in err
