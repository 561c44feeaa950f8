"""File formats of the CLI (CSV logs, JSON results, meshes) and atomic writes."""

from heftkit.io.atomic import atomic_path, atomic_write_bytes, atomic_write_json, atomic_write_text
from heftkit.io.contacts import ContactSet, read_contacts, write_contacts

__all__ = [
    "ContactSet",
    "atomic_path",
    "atomic_write_bytes",
    "atomic_write_json",
    "atomic_write_text",
    "read_contacts",
    "write_contacts",
]
