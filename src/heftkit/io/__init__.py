"""File formats of the CLI and atomic writes: one import path for every reader and writer.

=====================================  ====================================================
LOG.csv (wrist F/T log)                :func:`read_wrench_log`, :func:`iter_wrench_log`,
                                       :func:`write_wrench_log` (docs/formats-log.md)
any recording (LOG.csv, streams, bag)  :func:`read_recording`, :class:`RecordingOptions`
CONTACTS.csv (touches, free points)    :func:`read_contacts`, :func:`write_contacts`,
                                       :class:`ContactSet` (docs/formats-contacts.md)
EST.json (``heftkit estimate``)        :func:`read_estimate_json` (the estimate),
                                       :func:`read_estimate_document` (with its gravity,
                                       frame and source)
URDF / gravity-compensation YAML       :func:`write_urdf`, :func:`write_yaml`
                                       (docs/formats-export.md)
atomic writes                          :func:`atomic_write_json`, :func:`atomic_write_text`,
                                       :func:`atomic_write_bytes`, :func:`atomic_path`
=====================================  ====================================================

Names load lazily (PEP 562): ``import heftkit.io`` does not pull in the bag reader.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from heftkit.io._atomic import (
        atomic_path,
        atomic_write_bytes,
        atomic_write_json,
        atomic_write_text,
    )
    from heftkit.io._contacts import ContactSet, read_contacts, write_contacts
    from heftkit.io._estimate import (
        EstimateDocument,
        read_estimate_document,
        read_estimate_json,
    )
    from heftkit.io._export import write_urdf, write_yaml
    from heftkit.io._recording import Recording, RecordingOptions, read_recording
    from heftkit.io._wrench_log import iter_wrench_log, read_wrench_log, write_wrench_log

_WHERE: dict[str, str] = {
    **dict.fromkeys(
        ["atomic_path", "atomic_write_bytes", "atomic_write_json", "atomic_write_text"],
        "heftkit.io._atomic",
    ),
    **dict.fromkeys(["ContactSet", "read_contacts", "write_contacts"], "heftkit.io._contacts"),
    **dict.fromkeys(
        ["EstimateDocument", "read_estimate_document", "read_estimate_json"],
        "heftkit.io._estimate",
    ),
    **dict.fromkeys(["write_urdf", "write_yaml"], "heftkit.io._export"),
    **dict.fromkeys(["Recording", "RecordingOptions", "read_recording"], "heftkit.io._recording"),
    **dict.fromkeys(
        ["iter_wrench_log", "read_wrench_log", "write_wrench_log"], "heftkit.io._wrench_log"
    ),
}

__all__ = [
    "ContactSet",
    "EstimateDocument",
    "Recording",
    "RecordingOptions",
    "atomic_path",
    "atomic_write_bytes",
    "atomic_write_json",
    "atomic_write_text",
    "iter_wrench_log",
    "read_contacts",
    "read_estimate_document",
    "read_estimate_json",
    "read_recording",
    "read_wrench_log",
    "write_contacts",
    "write_urdf",
    "write_wrench_log",
    "write_yaml",
]


def __getattr__(name: str) -> Any:
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module 'heftkit.io' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
