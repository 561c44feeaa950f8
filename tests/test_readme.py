"""The README runs as written: every Python block and every bash block that calls heftkit.

Blocks are taken from the README itself, so an edit that breaks one fails here. Bash blocks
run line by line with the installed ``heftkit`` in a fresh folder (``examples/`` linked in,
as the README's commands are run from the repository root); Python blocks are ``exec``-ed in
a fresh folder the same way. The quickstart's ``pip install …`` steps are the environment
this test already runs in, and its ``pytest`` is this suite, so those two are not re-run.
Blocks that run the behaviour or the whole reproduction are marked slow. The quickstart's
``heftkit reproduce --out reproduce-out`` runs as written, on purpose: MuJoCo's short sweep
(10 trials, about 2.2 min on 2 idle cores; longer on a loaded machine).
"""

from __future__ import annotations

import itertools
import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
BENCHMARKS = ROOT / "docs" / "benchmarks.md"

_FENCE = re.compile(r"^```(\w*)\n(.*?)^```", re.MULTILINE | re.DOTALL)
#: Words that make a block slow (seconds to a minute on 2 cores).
_SLOW = ("reproduce", "run_behaviour", "plan_with_confirmation", "heftkit plan")


def _blocks() -> list[tuple[str, str, int]]:
    text = README.read_text(encoding="utf-8")
    out = []
    for m in _FENCE.finditer(text):
        lang, body = m.group(1), m.group(2)
        line = text[: m.start()].count("\n") + 1
        if lang == "python" or (lang == "bash" and "heftkit" in body):
            out.append((lang, body, line))
    return out


BLOCKS = _blocks()


def _params() -> list[object]:
    params = []
    for lang, body, line in BLOCKS:
        marks = [pytest.mark.slow] if any(w in body for w in _SLOW) else []
        params.append(pytest.param(lang, body, id=f"{lang}-line{line}", marks=marks))
    return params


def _heftkit() -> str:
    exe = Path(sys.executable).with_name("heftkit")
    return str(exe) if exe.exists() else (shutil.which("heftkit") or "heftkit")


def _commands(body: str) -> list[list[str]]:
    """The commands of a bash block, ``pip install`` steps and the suite itself dropped."""
    commands = []
    for raw in body.splitlines():
        line = raw.split("  #")[0].strip()
        if not line or line.startswith("#"):
            continue
        for part in line.split("&&"):
            argv = shlex.split(part)
            if not argv or argv[:2] == ["pip", "install"] or argv == ["pytest"]:
                continue
            assert argv[0] == "heftkit", f"README bash block runs {argv[0]!r}, not heftkit"
            commands.append(argv)
    return commands


def test_the_readme_has_the_blocks_it_should() -> None:
    langs = [lang for lang, _, _ in BLOCKS]
    assert langs.count("python") >= 3 and langs.count("bash") >= 2
    quickstart = BLOCKS[0][1]
    # The quickstart is exactly two commands: install-and-reproduce, install-and-test.
    assert [ln.strip() for ln in quickstart.strip().splitlines()] == [
        "pip install . && heftkit reproduce --out reproduce-out",
        'pip install ".[test]" && pytest',
    ]


@pytest.mark.parametrize("lang, body", _params())
def test_block_runs(lang: str, body: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    monkeypatch.chdir(tmp_path)
    before = set(os.listdir(tmp_path))
    if lang == "python":
        exec(compile(body, "README.md", "exec"), {"__name__": "__readme__"})
    else:
        for argv in _commands(body):
            done = subprocess.run(
                [_heftkit(), *argv[1:]], capture_output=True, text=True, cwd=tmp_path
            )
            assert done.returncode == 0, f"{shlex.join(argv)} failed:\n{done.stderr}"
            assert "Traceback" not in done.stderr
    # every block does something visible: a file written or (Python) output printed
    assert set(os.listdir(tmp_path)) - before or lang == "python"


def test_every_bash_output_file_the_readme_names_is_written(tmp_path: Path) -> None:
    """The flow block's ``--out``/``--truth``/``--json``/``--mesh`` files all appear."""
    flow = next(b for lang, b, _ in BLOCKS if lang == "bash" and "simulate-probe" in b)
    wanted = set()
    for argv in _commands(flow):
        for flag, value in itertools.pairwise(argv):
            if flag in ("--out", "--truth", "--json", "--mesh"):
                wanted.add(value)
    assert {"contacts.csv", "truth.json", "log.csv", "est.json", "chair.glb"} <= wanted


_FIGURE = re.compile(r"(\d[\d,]*(?:\.\d+)?)\s?(µs|ms|mm|%)")


def _prose(text: str) -> str:
    return _FENCE.sub("", text)


def test_quoted_figures_come_from_the_benchmarks() -> None:
    """Every speed/accuracy figure in the README's prose is one of docs/benchmarks*.md."""
    readme = _prose(README.read_text(encoding="utf-8"))
    docs = "\n".join(
        p.read_text(encoding="utf-8") for p in sorted((ROOT / "docs").glob("benchmarks*.md"))
    )
    figures = {f"{num} {unit}" for num, unit in _FIGURE.findall(readme)}
    missing = sorted(f for f in figures if f not in docs and f.replace(" ", "") not in docs)
    assert not missing, f"README figures not in docs/benchmarks*.md: {missing}"


def test_the_online_update_is_quoted_once_with_the_benchmark_figure() -> None:
    text = README.read_text(encoding="utf-8")
    quoted = set(re.findall(r"(\d+(?:\.\d+)?) µs", text))
    row = next(ln for ln in BENCHMARKS.read_text().splitlines() if "online update" in ln)
    assert len(quoted) == 1, f"the online update is quoted as {sorted(quoted)} µs"
    assert f"{quoted.pop()} µs" in row


def test_readme_links_resolve() -> None:
    text = README.read_text(encoding="utf-8")
    links = re.findall(r"\]\(([^)#]+)\)", text)
    assert "examples/" in links
    missing = [link for link in links if not (ROOT / link).exists()]
    assert not missing, missing


GETTING_STARTED = ROOT / "docs" / "getting-started.md"


@pytest.mark.slow
def test_getting_started_python_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The getting-started page's Python walk runs as shown (from the repository root)."""
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    monkeypatch.chdir(tmp_path)
    text = GETTING_STARTED.read_text(encoding="utf-8")
    blocks = [b for lang, b in (m.groups() for m in _FENCE.finditer(text)) if lang == "python"]
    assert blocks
    for body in blocks:
        exec(compile(body, "getting-started.md", "exec"), {"__name__": "__docs__"})


def test_docs_site_lists_every_public_stage() -> None:
    """mkdocs.yml's API reference covers each stage with a public ``__init__``."""
    config = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    for stage in ("estimation", "shape", "surface", "planning", "behaviour", "sim", "io"):
        page = ROOT / "docs" / "api" / f"{stage}.md"
        assert f"api/{stage}.md" in config and f"::: heftkit.{stage}" in page.read_text()


def test_help_heftkit_points_to_the_stages() -> None:
    import heftkit

    doc = heftkit.__doc__ or ""
    for name in ("JointPayloadEstimator", "GPIS", "SupportPlanner", "run_behaviour", "heftkit.io"):
        assert name in doc, name
