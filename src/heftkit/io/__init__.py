"""File formats of the CLI (CSV logs, JSON results, meshes) and atomic writes."""

from heftkit.io.atomic import atomic_path, atomic_write_bytes, atomic_write_json, atomic_write_text

__all__ = ["atomic_path", "atomic_write_bytes", "atomic_write_json", "atomic_write_text"]
