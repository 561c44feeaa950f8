"""``heftkit next-pose``: bad estimates exit 2 with one line; output is always valid JSON."""

import json

import pytest

from heftkit.cli import main


def bad(argv, capsys) -> str:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    err = capsys.readouterr().err
    assert exc.value.code == 2
    assert err.count("\n") == 1 and "Traceback" not in err
    return err


@pytest.fixture(scope="module")
def estimate_json(tmp_path_factory) -> dict:
    from pathlib import Path

    from heftkit.estimation import JointPayloadEstimator
    from heftkit.io._wrench_log import read_wrench_log

    log = Path(__file__).parents[2] / "examples/data/example_log.csv"
    return JointPayloadEstimator().fit(read_wrench_log(log)).estimate_.to_json_dict()


CONTRACT = [
    "mass_kg",
    "mass_std_kg",
    "com_m",
    "com_cov_m2",
    "force_bias_n",
    "torque_bias_nm",
    "n_samples",
    "n_used",
    "n_rejected",
    "warnings",
]


def _edit(est: dict, **changes) -> dict:
    out = json.loads(json.dumps(est))
    for key, value in changes.items():
        if key == "contract_only":
            out = {k: out[k] for k in CONTRACT}
        elif key == "posterior_cov":
            out["posterior"]["cov"] = value
        elif key == "posterior_mean":
            out["posterior"]["mean"] = value
        else:
            out[key] = value
    return out


@pytest.mark.parametrize(
    ("changes", "needle"),
    [
        ({"mass_kg": 0.0}, "mass_kg is 0"),
        ({"mass_kg": 0.0, "contract_only": True}, "mass_kg is 0"),
        ({"mass_kg": 0.0, "mass_std_kg": 0.0, "contract_only": True}, "mass_kg is 0"),
        ({"mass_kg": -3.0}, "mass > 0"),
        (
            {"posterior_cov": [[0.0] * 10 for _ in range(10)]},
            "posterior.cov is not positive definite",
        ),
        (
            {"com_cov_m2": [[0.0] * 3 for _ in range(3)], "contract_only": True},
            "com_cov_m2 is not positive definite",
        ),
        ({"mass_kg": "heavy"}, "field mass_kg: expected a number"),
        ({"com_m": ["a", "b", "c"]}, "field com_m"),
        ({"posterior_mean": ["x"] * 10}, "field posterior"),
        ({"warnings": "oops"}, "field warnings"),
        ({"n_used": "12"}, "field n_used"),
        ({"com_m": [0.1, 0.2]}, "com_m must have shape"),
        ({"mass_kg": 1e300, "posterior_mean": [1e300] * 10}, "numerically unusable"),
    ],
)
def test_unusable_estimates_exit_2(tmp_path, capsys, estimate_json, changes, needle) -> None:
    path = tmp_path / "est.json"
    path.write_text(json.dumps(_edit(estimate_json, **changes)))
    assert needle in bad(["next-pose", str(path)], capsys)


def test_valid_estimate_gives_strict_json(tmp_path, capsys, estimate_json) -> None:
    path = tmp_path / "est.json"
    path.write_text(json.dumps(estimate_json))
    assert main(["next-pose", str(path), "--top", "3"]) == 0
    out = capsys.readouterr().out
    pose = json.loads(out, parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}"))
    assert len(pose["candidates"]) == 3 and pose["expected_info_gain_nats"] > 0
