"""heftkit.planning's public names: the documented set, each with exactly one import path."""

from __future__ import annotations

import importlib
import pkgutil
import re
from pathlib import Path

import heftkit.planning as planning

DOC = Path(__file__).resolve().parents[2] / "docs" / "formats-plan.md"


def _documented() -> set[str]:
    text = DOC.read_text(encoding="utf-8")
    block = re.search(r"<!-- planning-public-api -->(.*?)<!-- /planning-public-api -->", text, re.S)
    assert block is not None, "docs/formats-plan.md lost its public-API block"
    return set(re.findall(r"`(\w+)`", block.group(1)))


def test_all_is_the_documented_set_and_every_name_resolves() -> None:
    assert set(planning.__all__) == _documented()
    assert len(planning.__all__) == len(set(planning.__all__))
    for name in planning.__all__:
        obj = getattr(planning, name)
        # Defined in a private implementation module: no public second path.
        assert obj.__module__.startswith("heftkit.planning._"), (name, obj.__module__)


def test_every_submodule_is_private() -> None:
    names = [m.name for m in pkgutil.iter_modules(planning.__path__)]
    assert names, "no submodules found"
    assert all(n.startswith("_") for n in names), names


def test_no_public_name_is_re_exported_by_another_public_module() -> None:
    # The only public module of the stage is the package itself; the top-level package
    # does not re-export planning names either.
    heftkit = importlib.import_module("heftkit")
    assert not set(planning.__all__) & set(heftkit.__all__)
