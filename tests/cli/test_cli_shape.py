"""``heftkit shape`` and ``heftkit next-touch``: the CLI contract end to end."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
import trimesh

from heftkit.cli import main
from heftkit.io._contacts import read_contacts
from heftkit.shape import R_GLTF_FRAME, chamfer_distance, read_mesh
from heftkit.sim.objects import get_object
from heftkit.sim.probe import ProbeConfig, probe_object, write_probe_set

GOOD_ROWS = [
    "0.1,0,0,1,0,0,contact",
    "-0.1,0,0,-1,0,0,contact",
    "0,0.1,0,0,1,0,contact",
    "0,-0.1,0,0,-1,0,contact",
    "0,0,0.1,0,0,1,contact",
    "0,0,-0.1,0,0,-1,contact",
]


def _csv(tmp_path: Path, *rows: str, header: str = "x,y,z,nx,ny,nz,kind") -> Path:
    path = tmp_path / "CONTACTS.csv"
    path.write_text("\n".join([header, *rows]) + "\n")
    return path


@pytest.fixture(scope="module")
def probed_box(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, trimesh.Trimesh]:
    """A simulated probe set of the box (40 contacts, 10 free rays) with its true mesh."""
    tmp = tmp_path_factory.mktemp("probe")
    obj = get_object("box")
    cfg = ProbeConfig(n_contacts=40, n_free_rays=10)
    result = probe_object(obj, cfg, seed=0)
    csv_path = tmp / "CONTACTS.csv"
    write_probe_set(result, csv_path, tmp / "TRUTH.json", obj=obj, seed=0, config=cfg)
    return csv_path, obj.mesh


@pytest.mark.parametrize("suffix", [".ply", ".obj", ".glb"])
def test_shape_round_trips_a_simulated_probe_set(
    tmp_path: Path, probed_box: tuple[Path, trimesh.Trimesh], suffix: str
) -> None:
    csv_path, truth = probed_box
    out, summary_path = tmp_path / f"MESH{suffix}", tmp_path / "SUMMARY.json"
    code = main(
        [
            "shape",
            str(csv_path),
            "--out",
            str(out),
            "--resolution",
            "48",
            "--json",
            str(summary_path),
        ]
    )
    assert code == 0
    mesh = read_mesh(out)  # a GLB is y-up: read_mesh turns it back into the CSV's frame
    diag = float(np.linalg.norm(truth.extents))
    assert chamfer_distance(truth, mesh, n_samples=4000) < 0.02 * diag  # the 40-contact target
    summary = json.loads(summary_path.read_text())
    data = read_contacts(csv_path)
    assert summary["n_contacts"] == data.n_contacts == 40
    assert summary["n_free"] == data.n_free == 40
    assert 0 <= summary["n_free_sites"] <= summary["n_free"]
    assert summary["n_train"] >= 3 * 40 + summary["n_free_sites"]
    assert summary["R_m"] > 0 and summary["resolution"] == 48
    assert np.shape(summary["bounds_m"]) == (2, 3)
    assert 0 < summary["mean_surface_sigma_m"] <= summary["max_surface_sigma_m"]
    assert summary["n_faces"] == len(mesh.faces)
    assert summary["n_components"] == 1 and summary["warnings"] == []
    assert summary["largest_component_volume_fraction"] == 1.0
    assert summary["sigma_colour_scale_m"] == [0.0, 0.03]
    assert np.allclose(summary["mesh_bounds_m"], mesh.bounds)  # in the CSV's frame
    raw = trimesh.load(out, force="mesh")  # the file's own axes
    R = np.asarray(summary["R_file_frame"])
    assert np.allclose(np.asarray(raw.vertices), np.asarray(mesh.vertices) @ R.T, atol=1e-6)
    if suffix == ".glb":  # y-up: the object's height (its z in the CSV) is the file's y
        assert np.allclose(R, R_GLTF_FRAME) and summary["glb_axes"].startswith("y-up")
        assert np.allclose(raw.bounds[:, 1], mesh.bounds[:, 2], atol=1e-6)
        assert np.allclose(raw.bounds[:, 2], -mesh.bounds[::-1, 1], atol=1e-6)
    else:
        assert np.allclose(R, np.eye(3)) and summary["glb_axes"] is None


#: Two separate octahedra of touches 0.6 m apart, free space between them.
TWO_PIECES = [
    *GOOD_ROWS,
    *[
        ",".join([repr(round(float(v) + (0.6 if i == 0 else 0.0), 6)) for i, v in
                  enumerate(r.split(",")[:3])] + r.split(",")[3:])
        for r in GOOD_ROWS
    ],
    "0.3,0,0,,,,free",
    "0.3,0.1,0,,,,free",
    "0.3,0,0.1,,,,free",
]  # fmt: skip


def test_shape_reports_and_warns_about_separate_pieces(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A chair came out with a spurious second blob and nothing said so (issue 15)."""
    path = _csv(tmp_path, *TWO_PIECES)
    out, summary_path = tmp_path / "m.ply", tmp_path / "s.json"
    args = ["shape", str(path), "--out", str(out), "--resolution", "24"]
    assert main([*args, "--json", str(summary_path)]) == 0
    doc = json.loads(summary_path.read_text())
    assert doc["n_components"] == 2 and len(doc["component_volumes_m3"]) == 2
    assert doc["component_volumes_m3"][0] >= doc["component_volumes_m3"][1] > 0
    assert sum(doc["component_volumes_m3"]) == pytest.approx(doc["volume_m3"], rel=1e-6)
    assert 0.5 <= doc["largest_component_volume_fraction"] < 0.6  # two equal pieces
    assert len(doc["warnings"]) == 1 and "2 separate pieces" in doc["warnings"][0]
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("heftkit: warning: the mesh has 2 separate")


def test_shape_prints_a_summary_on_a_terminal(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import heftkit.cli.shape as shape_cli

    path = _csv(tmp_path, *TWO_PIECES)
    args = ["shape", str(path), "--out", str(tmp_path / "m.glb"), "--resolution", "16"]
    assert main(args) == 0
    assert capsys.readouterr().out == ""  # into a pipe: nothing on stdout
    monkeypatch.setattr(shape_cli, "stdout_is_terminal", lambda: True)
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "2 (the largest: 5" in text and "0 → 30 mm" in text and "y-up" in text
    assert len(text.splitlines()) < 20


def test_shape_draws_a_figure(tmp_path: Path, probed_box: tuple[Path, trimesh.Trimesh]) -> None:
    csv_path, _ = probed_box
    fig = tmp_path / "shape.png"
    args = ["shape", str(csv_path), "--out", str(tmp_path / "m.ply"), "--resolution", "24"]
    assert main([*args, "--figure", str(fig)]) == 0
    data = fig.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.ply", "shape.png"]  # atomic


def test_shape_without_json_writes_only_the_mesh(
    tmp_path: Path, probed_box: tuple[Path, trimesh.Trimesh]
) -> None:
    csv_path, _ = probed_box
    out = tmp_path / "m.ply"
    assert main(["shape", str(csv_path), "--out", str(out), "--resolution", "24"]) == 0
    assert [p.name for p in tmp_path.iterdir()] == ["m.ply"]


def test_next_touch_writes_ranked_touches(
    tmp_path: Path, probed_box: tuple[Path, trimesh.Trimesh]
) -> None:
    csv_path, _ = probed_box
    out = tmp_path / "NEXT.json"
    assert main(["next-touch", str(csv_path), "--count", "3", "--out", str(out)]) == 0
    doc = json.loads(out.read_text())
    touches = doc["touches"]
    assert [t["rank"] for t in touches] == [0, 1, 2]
    for t in touches:
        # Default rule "path_information": the approach is the scored ray, into the surface.
        assert np.dot(t["approach"], t["normal"]) <= 1e-9
        assert np.linalg.norm(t["approach"]) == pytest.approx(1.0)
        assert np.allclose(
            t["start_m"], np.asarray(t["point_m"]) - 0.05 * np.asarray(t["approach"])
        )
        assert np.linalg.norm(t["normal"]) == pytest.approx(1.0)
        assert t["score"] > 0 and len(t["path_start_m"]) == 3


def test_next_touch_entries_have_the_one_touch_target_shape(
    tmp_path: Path, probed_box: tuple[Path, trimesh.Trimesh]
) -> None:
    """NEXT.json's touches and PLAN.json's touch action are one format (issue 15 §4)."""
    from heftkit.planning._result import touch_target_json

    csv_path, _ = probed_box
    out = tmp_path / "NEXT.json"
    args = ["next-touch", str(csv_path), "--count", "2", "--resolution", "24"]
    assert main([*args, "--standoff", "0.04", "--out", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["frame_id"] == "EE1" and doc["rule"] == "path_information"
    for t in doc["touches"]:
        ref = touch_target_json("shape", np.array(t["point_m"]), np.array(t["approach"]), 0.04)
        keys = list(t)
        assert keys[0] == "rank" and keys[1 : 1 + len(ref)] == list(ref)
        for key in ("point_m", "approach", "start_m"):
            assert np.allclose(t[key], ref[key]), key
        for key in ("type", "kind", "frame_id"):
            assert t[key] == ref[key], key
        assert t["type"] == "touch" and t["kind"] == "shape" and t["standoff_m"] == 0.04
        assert t["search_distance_m"] == pytest.approx(0.08) and t["reason"]


def test_next_touch_keep_out(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], probed_box: tuple[Path, trimesh.Trimesh]
) -> None:
    csv_path, _ = probed_box
    grasp = get_object("box").grasp_point_m
    where = ",".join(repr(float(v)) for v in grasp)
    args = ["next-touch", str(csv_path), "--count", "3", "--resolution", "24"]
    assert main([*args, "--keep-out", where, "--keep-out-radius", "0.2"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["keep_out_m"] == [grasp.tolist()]
    for t in doc["touches"]:
        assert np.linalg.norm(np.asarray(t["point_m"]) - grasp) >= 0.2
    with pytest.raises(SystemExit) as exc:
        main([*args, "--keep-out", "1,2"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--keep-out must be 3 comma-separated numbers" in err


def test_next_touch_prints_json_to_stdout(
    capsys: pytest.CaptureFixture[str], probed_box: tuple[Path, trimesh.Trimesh]
) -> None:
    csv_path, _ = probed_box
    assert main(["next-touch", str(csv_path), "--count", "2", "--resolution", "24"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert len(doc["touches"]) == 2 and doc["n_contacts"] == 40


#: GOOD_ROWS with every normal flipped (pointing into the object).
INWARD_ROWS = [
    "0.1,0,0,-1,0,0,contact",
    "-0.1,0,0,1,0,0,contact",
    "0,0.1,0,0,-1,0,contact",
    "0,-0.1,0,0,1,0,contact",
    "0,0,0.1,0,0,-1,contact",
    "0,0,-0.1,0,0,1,contact",
]

BAD_INPUTS = [
    ("missing column", ["1,0,0,1,0,contact"] * 4, "x,y,z,nx,ny,kind", "missing column"),
    ("unknown kind", [*GOOD_ROWS, "1,1,1,,,,air"], None, "unknown kind 'air'"),
    ("non-unit normal", [*GOOD_ROWS[:5], "0,0,-0.1,0,0,-2,contact"], None, "line 7.*unit"),
    ("missing normal", [*GOOD_ROWS[:5], "0,0,-0.1,,,,contact"], None, "line 7.*normal"),
    ("too few contacts", [*GOOD_ROWS[:3], "1,1,1,,,,free"], None, "3 contact row"),
    ("NaN", [*GOOD_ROWS[:5], "nan,0,-0.1,0,0,-1,contact"], None, r"CONTACTS\.csv line 7.*'x'"),
    # issue 13 §3: these exited 0 with a 5-200 m blob, six blobs, or "R must be ... inf"
    ("row in mm", [*GOOD_ROWS[:5], "0,0,-100,0,0,-1,contact"], None, r"reach.*row\(s\) 5 \("),
    (
        "100 m apart",
        [r.replace("0.1", "100") for r in GOOD_ROWS],
        None,
        "span 346 m.*rows from another frame",
    ),
    ("1e200", [*GOOD_ROWS[:5], "0,0,-1e200,0,0,-1,contact"], None, r"reach.*row\(s\) 5 \("),
    (
        "inward normals",
        INWARD_ROWS,
        None,
        r"6 of 6 contact normals point toward.*rows 0, 1, 2, 3, 4, 5",
    ),
]


@pytest.mark.parametrize(
    ("label", "rows", "header", "match"), BAD_INPUTS, ids=[b[0] for b in BAD_INPUTS]
)
@pytest.mark.parametrize("command", ["shape", "next-touch"])
def test_bad_input_exits_2_with_one_line(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    command: str,
    label: str,
    rows: list[str],
    header: str | None,
    match: str,
) -> None:
    path = _csv(tmp_path, *rows, **({"header": header} if header else {}))
    args = [command, str(path)] + (["--out", str(tmp_path / "m.ply")] if command == "shape" else [])
    with pytest.raises(SystemExit) as exc:
        main(args)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("heftkit: error:")
    assert re.search(match, err), err
    assert not (tmp_path / "m.ply").exists()


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["--out", "{tmp}/m.stl"], "unknown mesh format '.stl'"),
        (["--out", "{tmp}/m.ply", "--resolution", "2"], "--resolution must be between"),
        (["--out", "{tmp}/m.ply", "--resolution", "abc"], "invalid int value"),
        ([], "--out"),
        (["--out", "{tmp}/m.ply", "--figure", "{tmp}/f.jpg"], "--figure must name a .png"),
    ],
)
def test_bad_arguments_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], match: str
) -> None:
    path = _csv(tmp_path, *GOOD_ROWS)
    with pytest.raises(SystemExit) as exc:
        main(["shape", str(path), *[a.format(tmp=tmp_path) for a in args]])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and match in err


def test_missing_file_and_bad_count_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["shape", str(tmp_path / "nope.csv"), "--out", str(tmp_path / "m.ply")])
    assert exc.value.code == 2
    assert "nope.csv" in capsys.readouterr().err
    path = _csv(tmp_path, *GOOD_ROWS)
    with pytest.raises(SystemExit) as exc:
        main(["next-touch", str(path), "--count", "0"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--count must be >= 1" in err


def test_cli_accepts_exactly_the_exportable_formats() -> None:
    from heftkit.cli.shape import MESH_SUFFIXES
    from heftkit.shape import MESH_FORMATS

    assert MESH_SUFFIXES == MESH_FORMATS


def test_shape_reads_a_byte_order_mark_and_reports_thinned_contacts(tmp_path: Path) -> None:
    """A UTF-8 BOM gave "missing column(s) x"; the summary says how many contacts were used."""
    path = tmp_path / "CONTACTS.csv"
    path.write_bytes(b"\xef\xbb\xbf" + ("x,y,z,nx,ny,nz,kind\n" + "\n".join(GOOD_ROWS)).encode())
    out, summary_path = tmp_path / "m.ply", tmp_path / "s.json"
    code = main(
        ["shape", str(path), "--out", str(out), "--resolution", "16", "--json", str(summary_path)]
    )
    assert code == 0 and out.exists()
    doc = json.loads(summary_path.read_text())
    assert doc["n_contacts"] == 6 and doc["n_contacts_used"] == 6


def test_binary_file_exits_2_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "CONTACTS.csv"
    path.write_bytes(b"\xff\xd8\xff\xe0 JFIF")
    with pytest.raises(SystemExit) as exc:
        main(["shape", str(path), "--out", str(tmp_path / "m.ply")])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not UTF-8 text (byte 0xff at offset 0)" in err


def test_a_glb_from_shape_exports_the_same_inertia_as_its_ply(
    tmp_path: Path, probed_box: tuple[Path, trimesh.Trimesh]
) -> None:
    """``heftkit export --mesh MESH.glb`` reads the y-up GLB back into the CSV's frame."""
    from heftkit.io._export import mesh_inertia

    csv_path, _ = probed_box
    tensors = []
    for suffix in (".ply", ".glb"):
        out = tmp_path / f"m{suffix}"
        assert main(["shape", str(csv_path), "--out", str(out), "--resolution", "24"]) == 0
        tensors.append(mesh_inertia(10.0, out, np.zeros(3)).inertia_kg_m2)
    assert np.allclose(tensors[0], tensors[1], rtol=1e-6, atol=1e-9)
    # the box is 0.6 × 0.4 × 0.3 m: a GLB read as stored would swap the y and z moments
    assert not np.isclose(tensors[0][1, 1], tensors[0][2, 2], rtol=0.05)


def test_simulate_probe_writes_its_true_glb_y_up_like_shape(tmp_path: Path) -> None:
    """The true mesh and the estimate open the same way up in a glTF viewer."""
    csv_path, true_glb = tmp_path / "c.csv", tmp_path / "true.glb"
    assert main(["simulate-probe", "box", "--out", str(csv_path), "--mesh", str(true_glb)]) == 0
    true_ply = tmp_path / "true.ply"
    assert main(["simulate-probe", "box", "--out", str(csv_path), "--mesh", str(true_ply)]) == 0
    in_frame = trimesh.load(true_ply, force="mesh")
    raw = trimesh.load(true_glb, force="mesh")
    assert np.allclose(raw.bounds[:, 1], in_frame.bounds[:, 2], atol=1e-6)  # z up → y up
    assert np.allclose(read_mesh(true_glb).bounds, in_frame.bounds, atol=1e-6)


def test_the_default_model_detects_mirror_planes_and_paper_does_not(tmp_path: Path) -> None:
    """The default ``--model thin-members`` fits the mirrored model: a table's two vertical
    planes land in SUMMARY.json; ``--model paper`` and ``--symmetry none`` fit none;
    ``--symmetry detect`` adds them to the paper's model; next-touch takes both options."""
    from heftkit.sim.shapes import generated_object

    obj = generated_object(24)  # a table: mirror-symmetric about x = 0 and y = 0
    cfg = ProbeConfig(n_contacts=40, approach_free_points=12)
    result = probe_object(obj, cfg, seed=0)
    csv_path = tmp_path / "CONTACTS.csv"
    write_probe_set(result, csv_path, tmp_path / "TRUTH.json", obj=obj, seed=0, config=cfg)
    runs = {
        "default": [],
        "paper": ["--model", "paper"],
        "no-symmetry": ["--symmetry", "none"],
        "paper+detect": ["--model", "paper", "--symmetry", "detect"],
    }
    planes, models = {}, {}
    for name, extra in runs.items():
        out = tmp_path / f"{name}.json"
        argv = ["shape", str(csv_path), "--out", str(tmp_path / f"{name}.ply")]
        assert main([*argv, "--resolution", "24", "--json", str(out), *extra]) == 0
        info = json.loads(out.read_text())
        planes[name] = np.asarray(info["symmetry_planes"])
        models[name] = info["model"]
    assert models == {
        "default": "thin-members",
        "paper": "paper",
        "no-symmetry": "thin-members",
        "paper+detect": "paper",
    }
    assert planes["paper"].size == 0 and planes["no-symmetry"].size == 0
    for name in ("default", "paper+detect"):
        axes = sorted(int(np.argmax(np.abs(row[:3]))) for row in planes[name])
        assert axes == [0, 1], name
    for extra in ([], ["--model", "paper"]):
        nxt = tmp_path / "NEXT.json"
        argv = ["next-touch", str(csv_path), "--count", "2", "--resolution", "24", *extra]
        assert main([*argv, "--out", str(nxt)]) == 0
        doc = json.loads(nxt.read_text())
        assert len(doc["touches"]) == 2
        assert doc["model"] == (extra[-1] if extra else "thin-members")


def test_model_choices_are_gpis_presets() -> None:
    from heftkit.cli.shape import DEFAULT_MODEL, MODEL_CHOICES, model_config
    from heftkit.errors import ConfigError
    from heftkit.shape import GPIS_PRESETS, GPISConfig

    assert sorted(c.replace("-", "_") for c in MODEL_CHOICES) == sorted(GPIS_PRESETS)
    assert model_config(DEFAULT_MODEL) == GPISConfig.preset("thin_members")
    assert model_config("paper") == GPISConfig()
    with pytest.raises(ConfigError, match=r"thin-members, paper.*'blob'"):
        model_config("blob")


def test_symmetry_choices_are_gpisconfigs() -> None:
    from typing import get_args

    from heftkit.cli.shape import SYMMETRY_CHOICES
    from heftkit.shape._config import Symmetry

    assert SYMMETRY_CHOICES == get_args(Symmetry)


@pytest.mark.parametrize("command", ["shape", "next-touch"])
def test_free_segments_reach_the_fit(
    command: str,
    tmp_path: Path,
    probed_box: tuple[Path, trimesh.Trimesh],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """CONTACTS.csv's free_segment rows are the fit's free_rays_m, and SUMMARY.json /
    NEXT.json count them."""
    from heftkit.shape import GPIS

    csv_path, _ = probed_box
    data = read_contacts(csv_path)
    assert data.n_free_segments > 0  # simulate-probe writes them
    seen: list[np.ndarray | None] = []
    real_fit = GPIS.fit

    def spy(self: GPIS, *args: object, **kwargs: object) -> GPIS:
        seen.append(kwargs.get("free_rays_m"))  # type: ignore[arg-type]
        return real_fit(self, *args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(GPIS, "fit", spy)
    out = tmp_path / "OUT.json"
    extra = ["--out", str(tmp_path / "m.ply"), "--json", str(out)] if command == "shape" else []
    if command == "next-touch":
        extra = ["--out", str(out), "--count", "1"]
    assert main([command, str(csv_path), "--resolution", "16", *extra]) == 0
    assert seen and seen[0] is not None
    assert np.array_equal(seen[0], data.free_segments_m)
    assert json.loads(out.read_text())["n_free_segments"] == data.n_free_segments
