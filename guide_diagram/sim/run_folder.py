"""Output folders that cannot mislead: checked before a run, locked during it, a manifest after.

* :func:`check_output_dir` / :func:`check_output_file`: ``--out`` must be a folder (or
  not exist yet) under a writable parent, ``--record`` a file (not a folder) in one;
  checked before anything is simulated.
* A run's folder holds only that run's files. The tool keeps a manifest
  :data:`MANIFEST` (``.guide-dog.json``: the files it wrote there, and whether the
  writing finished). :func:`check_run_folder` refuses a non-empty folder without a
  manifest, or holding files the manifest does not list (the tool did not write them);
  :func:`start_writing` removes every file an earlier run of the tool left (old figures,
  ``passivity.json``, temporary files of an interrupted write) before the new files are
  written, and :func:`finish_writing` lists them. An interrupted write leaves the
  manifest with ``"complete": false``.
* :func:`locked` holds an ``fcntl.flock`` on :data:`LOCK_FILE` in the folder for a run
  (a simulation, a study): a second run into the same folder is refused (ValueError).

This module imports neither Drake nor the simulator.
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import re
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path

#: The manifest of the files the tool wrote in a folder.
MANIFEST = ".guide-dog.json"
#: The lock file a run holds in its folder.
LOCK_FILE = ".guide-dog.lock"
#: Where an internal error's traceback goes (the output folder, or the current one).
ERROR_LOG = "error.log"
#: Files of the tool's own bookkeeping, never listed nor removed.
BOOKKEEPING = frozenset({MANIFEST, LOCK_FILE})
#: Temporary files of an atomic write (``tempfile.mkstemp`` names of sim/outputs.py).
_TEMPORARY = re.compile(r"^\..+\.[A-Za-z0-9_]{8}\.[A-Za-z0-9]+$")


def _nearest_existing(path: Path) -> Path:
    path = path.absolute()
    while not path.exists() and path != path.parent:
        path = path.parent
    return path


def check_output_dir(path: str | Path, option: str = "--out") -> Path:
    """``path`` is a folder, or can be created: ValueError in one line otherwise."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ValueError(f"{option} {path}: exists and is not a folder")
    existing = _nearest_existing(path)
    if not existing.is_dir():
        raise ValueError(f"{option} {path}: {existing} is a file, not a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise ValueError(f"{option} {path}: {existing} is not writable")
    return path


def check_output_file(path: str | Path, option: str = "--record") -> Path:
    """``path`` names a file that can be written (not a folder, in a writable folder)."""
    path = Path(path)
    if path.is_dir() or str(path).endswith(os.sep):
        raise ValueError(f"{option} {path}: is a folder; give a file name (e.g. run.html)")
    if path.exists() and not os.access(path, os.W_OK):
        raise ValueError(f"{option} {path}: exists and is not writable")
    check_output_dir(path.parent, f"{option} {path}: folder")
    return path


def read_manifest(folder: str | Path) -> dict | None:
    """The manifest of ``folder`` (None when it has none or it is not a manifest)."""
    path = Path(folder) / MANIFEST
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or not isinstance(data.get("files"), list):
        return None
    return data


def _write_manifest(folder: Path, files: Iterable[str], complete: bool) -> None:
    data = {"tool": "guide-dog", "complete": complete, "files": sorted(set(files))}
    tmp = folder / f".{MANIFEST}.{os.getpid()}.tmp"
    tmp.write_text(json.dumps(data, indent=2) + "\n")
    os.replace(tmp, folder / MANIFEST)


def _entries(folder: Path) -> set[str]:
    return {p.name for p in folder.iterdir()} - BOOKKEEPING


def foreign_files(folder: str | Path) -> list[str]:
    """Entries of ``folder`` the tool did not write (by its manifest)."""
    folder = Path(folder)
    if not folder.is_dir():
        return []
    entries = _entries(folder)
    manifest = read_manifest(folder)
    if manifest is None:
        return sorted(entries)
    if not manifest.get("complete", True):
        return []  # written while the tool held the folder's lock, interrupted
    ours = set(manifest["files"])
    return sorted(e for e in entries if e not in ours and not _TEMPORARY.match(e))


def check_run_folder(path: str | Path, option: str = "--out") -> Path:
    """``path`` can take a run: a folder (or none yet) holding only files the tool wrote."""
    path = check_output_dir(path, option)
    foreign = foreign_files(path)
    if foreign:
        shown = ", ".join(foreign[:5]) + (", ..." if len(foreign) > 5 else "")
        raise ValueError(
            f"{option} {path}: the folder holds files guide-dog did not write ({shown}); "
            "use an empty or new folder"
        )
    return path


def start_writing(folder: str | Path) -> Path:
    """Remove what earlier runs of the tool left in ``folder``; mark it being written."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    manifest = read_manifest(folder)
    old = set(manifest["files"]) if manifest else set()
    if manifest is not None and not manifest.get("complete", True):
        old |= _entries(folder)
    for entry in _entries(folder):
        if entry in old or _TEMPORARY.match(entry):
            target = folder / entry
            if target.is_file() or target.is_symlink():
                target.unlink()
    _write_manifest(folder, [], complete=False)
    return folder


def finish_writing(folder: str | Path) -> list[str]:
    """List every file now in ``folder`` (all written by this run) in its manifest."""
    folder = Path(folder)
    files = sorted(e for e in _entries(folder) if not _TEMPORARY.match(e))
    _write_manifest(folder, files, complete=True)
    return files


def add_to_manifest(folder: str | Path, names: Iterable[str]) -> None:
    """Add files the tool wrote in ``folder`` to its manifest (created when missing)."""
    folder = Path(folder)
    manifest = read_manifest(folder) or {"files": [], "complete": True}
    _write_manifest(folder, [*manifest["files"], *names], bool(manifest.get("complete", True)))


@contextmanager
def locked(folder: str | Path, what: str = "run") -> Iterator[Path]:
    """Hold an exclusive ``flock`` on ``folder/.guide-dog.lock`` (the folder is created).

    Raises ValueError at once when another process holds it.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / LOCK_FILE
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as e:
        os.close(fd)
        if e.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            raise ValueError(
                f"{folder} is in use by another guide-dog {what} (it holds {path}); wait for "
                "it to finish or use another folder"
            ) from None
        raise
    try:
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        yield folder
    finally:
        fcntl.flock(fd, fcntl.LOCK_UN)
        os.close(fd)
