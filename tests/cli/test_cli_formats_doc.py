"""Every file ``shape``, ``next-touch`` and ``simulate-probe`` write is documented field by
field in docs/formats-contacts.md, and the documented lists are what the code writes."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from heftkit.cli import main

DOC = Path(__file__).resolve().parents[2] / "docs" / "formats-contacts.md"
ROWS = [
    "0.1,0,0,1,0,0,contact",
    "-0.1,0,0,-1,0,0,contact",
    "0,0.1,0,0,1,0,contact",
    "0,-0.1,0,0,-1,0,contact",
    "0,0,0.1,0,0,1,contact",
    "0,0,-0.1,0,0,-1,contact",
    "0.3,0.3,0.3,,,,free",
]


def documented(marker: str) -> list[str]:
    """The first-column field names of the table between ``<!-- marker -->`` and its end."""
    text = DOC.read_text(encoding="utf-8")
    block = re.search(rf"<!-- {marker} -->(.*?)<!-- /{marker} -->", text, re.S)
    assert block is not None, f"no <!-- {marker} --> table in {DOC.name}"
    return re.findall(r"^\| `([A-Za-z_0-9]+)` \|", block.group(1), re.M)


@pytest.fixture(scope="module")
def contacts_csv(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("doc") / "CONTACTS.csv"
    path.write_text("\n".join(["x,y,z,nx,ny,nz,kind", *ROWS]) + "\n")
    return path


@pytest.mark.parametrize("suffix", [".ply", ".glb"])
def test_summary_json_is_documented_field_by_field(
    tmp_path: Path, contacts_csv: Path, suffix: str
) -> None:
    out = tmp_path / "s.json"
    args = ["shape", str(contacts_csv), "--out", str(tmp_path / f"m{suffix}")]
    assert main([*args, "--resolution", "16", "--json", str(out)]) == 0
    assert list(json.loads(out.read_text())) == documented("summary-fields")


def test_next_json_is_documented_field_by_field(tmp_path: Path, contacts_csv: Path) -> None:
    out = tmp_path / "NEXT.json"
    args = ["next-touch", str(contacts_csv), "--count", "2", "--resolution", "16"]
    assert main([*args, "--out", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert list(doc) == documented("next-fields")
    assert [t["rank"] for t in doc["touches"]] == [0, 1]  # zero-based, as documented
    for touch in doc["touches"]:
        assert list(touch) == documented("next-touch-fields")


def test_simulate_probe_truth_is_documented_field_by_field(tmp_path: Path) -> None:
    truth = tmp_path / "TRUTH.json"
    args = ["simulate-probe", "box", "--out", str(tmp_path / "c.csv"), "--truth", str(truth)]
    assert main([*args, "--mesh", str(tmp_path / "t.ply")]) == 0
    assert list(json.loads(truth.read_text())) == documented("probe-truth-fields")
