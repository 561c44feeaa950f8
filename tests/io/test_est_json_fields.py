"""docs/formats-log.md lists every field of EST.json: exactly what ``heftkit estimate`` writes."""

import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest

from heftkit.cli import main
from heftkit.estimation import WrenchSamples
from heftkit.io._wrench_log import write_wrench_log
from heftkit.sim.logs import (
    PayloadSwap,
    PayloadTruth,
    PoseSchedule,
    SensorErrors,
    simulate_log,
)

sys.path.insert(0, str(Path(__file__).parent))
from bag_writer import write_bag

DOC = Path(__file__).resolve().parents[2] / "docs" / "formats-log.md"
TRUTH = PayloadTruth(6.0, np.array([0.05, -0.02, 0.12]))


def documented_fields() -> set[str]:
    text = DOC.read_text(encoding="utf-8")
    block = text.split("<!-- est-json-fields -->")[1].split("<!-- /est-json-fields -->")[0]
    return set(re.findall(r"^\| `([^`]+)` \|", block, flags=re.MULTILINE))


def written_fields(obj: object, prefix: str = "") -> set[str]:
    """Dotted paths of every object field (``[]`` for the elements of a list of objects)."""
    out: set[str] = set()
    if isinstance(obj, dict):
        for key, value in obj.items():
            path = f"{prefix}.{key}" if prefix else key
            out.add(path)
            out |= written_fields(value, path)
    elif isinstance(obj, list):
        for item in obj:
            if isinstance(item, dict):
                out |= written_fields(item, prefix + "[]")
    return out


def _estimate(tmp_path: Path, name: str, argv: list[str]) -> dict:
    out = tmp_path / f"{name}.json"
    assert main(["estimate", *argv, "--out", str(out)]) == 0
    return json.loads(out.read_text())


def _csv(tmp_path: Path, name: str, samples: WrenchSamples) -> str:
    path = tmp_path / f"{name}.csv"
    write_wrench_log(path, samples)
    return str(path)


@pytest.fixture(scope="module")
def all_written(tmp_path_factory: pytest.TempPathFactory) -> set[str]:
    tmp = tmp_path_factory.mktemp("est")
    sch = PoseSchedule(n_poses=6)
    clean = simulate_log(TRUTH, sch, seed=1).samples
    docs = [
        _estimate(tmp, "hand", [_csv(tmp, "clean", clean), "--hand-mass", "0.5", "--frame", "hand"])
    ]
    base = simulate_log(TRUTH, sch, seed=2)
    f_max = float(np.abs(base.samples.force_n[base.truth.static_mask, 2]).max()) - 0.5
    sat = simulate_log(TRUTH, sch, seed=2, errors=SensorErrors(force_range_n=f_max)).samples
    docs.append(_estimate(tmp, "sat", [_csv(tmp, "sat", sat)]))  # the range inferred
    other = PayloadTruth(2.0, np.array([0.0, 0.1, 0.05]))
    swap = simulate_log(TRUTH, sch, seed=3, swap=PayloadSwap(other, after_dwell=2)).samples
    docs.append(_estimate(tmp, "swap", [_csv(tmp, "swap", swap)]))
    off = simulate_log(TRUTH, sch, seed=4, errors=SensorErrors(orientation_error_std_deg=0.3))
    docs.append(_estimate(tmp, "off", [_csv(tmp, "off", off.samples)]))
    wrench, poses = tmp / "wrench.csv", tmp / "poses.csv"
    np.savetxt(wrench, np.hstack([clean.t_s[:, None], clean.force_n, clean.torque_nm]),
               delimiter=",", fmt="%.9g", header="t,fx,fy,fz,tx,ty,tz", comments="")  # fmt: skip
    np.savetxt(poses, np.hstack([clean.t_s[:, None], clean.quat_world_sensor_wxyz]),
               delimiter=",", fmt="%.9g", header="t,qw,qx,qy,qz", comments="")  # fmt: skip
    docs.append(_estimate(tmp, "streams", [str(wrench), "--poses", str(poses)]))
    bag = write_bag(
        tmp / "run", "ros1", clean.t_s, clean.force_n, clean.torque_nm, clean.quat_world_sensor_wxyz
    )
    docs.append(_estimate(tmp, "bag", [str(bag), "--world-frame", "world"]))
    kinds = {e["kind"] for d in docs for e in d["events"]}
    assert kinds == {"saturation", "payload_change", "dwell_disagreement"}
    return set().union(*(written_fields(d) for d in docs))


def test_every_field_written_is_documented(all_written: set[str]) -> None:
    undocumented = all_written - documented_fields()
    assert not undocumented, f"EST.json fields missing from docs/formats-log.md: {undocumented}"


def test_every_documented_field_is_written(all_written: set[str]) -> None:
    stale = documented_fields() - all_written
    assert not stale, f"docs/formats-log.md lists fields EST.json does not have: {stale}"
