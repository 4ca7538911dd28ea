"""Mesh visuals Drake and Meshcat both display: OBJ copies of a description's meshes.

Placeholder: only OBJ files are used as they are; other formats give None.
"""

from pathlib import Path


def obj_for(source: Path) -> Path | None:
    """An OBJ file showing the mesh ``source``, or None when it cannot be made."""
    if source.suffix.lower() == ".obj" and source.exists():
        return source
    return None
