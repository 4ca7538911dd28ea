"""Writing a run's files: each under a temporary name in the same folder, then renamed.

A reader (or a run killed mid-write) therefore never sees a truncated ``log.npz`` or
``summary.json``: a file is either the previous complete one or the new complete one.
``summary.json`` is strict JSON (NaN and infinity are written as ``null``).
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from guide_diagram.evaluation import plots
from guide_diagram.log_format import LOG_FILE, SUMMARY_FILE


def _umask_mode(fd: int) -> None:
    """Give a mkstemp file (0600) the mode a plain open() would (0666 less the umask)."""
    umask = os.umask(0)
    os.umask(umask)
    os.fchmod(fd, 0o666 & ~umask)


def _atomic(path: Path, write: Callable[[Path], None]) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    _umask_mode(fd)
    os.close(fd)
    try:
        write(Path(tmp))
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text_atomic(path: Path, text: str) -> None:
    """``text`` to ``path`` under a temporary name, then renamed."""
    _atomic(path, lambda tmp: tmp.write_text(text))


def strict_json(obj: object) -> object:
    """``obj`` with every non-finite float replaced by None (JSON has no NaN)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: strict_json(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [strict_json(v) for v in obj]
    if isinstance(obj, np.generic):
        return strict_json(obj.item())
    return obj


def non_finite_notes(obj: object, prefix: str = "") -> list[str]:
    """One note per non-finite number in ``obj`` (which strict JSON writes as null)."""
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return [f"{prefix or 'value'} is {obj!r} (not computable from this run), written as null"]
    if isinstance(obj, dict):
        return [n for k, v in obj.items() for n in non_finite_notes(v, f"{prefix}{k}" if not
                prefix else f"{prefix}.{k}")]
    if isinstance(obj, (list, tuple)):
        return [n for i, v in enumerate(obj) for n in non_finite_notes(v, f"{prefix}[{i}]")]
    return []


def write_json_atomic(path: Path, obj: object) -> None:
    """Strict JSON (sorted keys, indented) to ``path``, atomically."""
    text = json.dumps(strict_json(obj), indent=2, sort_keys=True, allow_nan=False) + "\n"
    write_text_atomic(path, text)


def write_npz_atomic(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """A compressed ``.npz`` of ``arrays`` to ``path``, atomically."""

    def write(tmp: Path) -> None:
        with open(tmp, "wb") as f:
            np.savez_compressed(f, **arrays)

    _atomic(path, write)


def figure_path_writer(path: Path, draw: Callable[[Path], None]) -> None:
    """``draw(tmp)`` saves a figure; it is then renamed to ``path`` (same suffix kept)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    _umask_mode(fd)
    os.close(fd)
    try:
        draw(Path(tmp))
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _arrays(logs: dict) -> dict[str, np.ndarray]:
    return {k: v for k, v in logs.items() if isinstance(v, np.ndarray)}


def write_outputs(built, logs: dict[str, np.ndarray], summary: dict, out_dir: Path) -> None:
    """``log.npz``, ``summary.json`` and the scenario's figures in ``out_dir``."""
    out_dir = Path(out_dir)
    write_npz_atomic(out_dir / LOG_FILE, _arrays(logs))
    write_json_atomic(out_dir / SUMMARY_FILE, summary)
    plots.plot_run(built, logs, out_dir, writer=figure_path_writer)


def write_walk_outputs(logs: dict[str, np.ndarray], summary: dict, out_dir: Path) -> None:
    """The files of a ``walk-*`` run: log.npz, summary.json, walk.png."""
    out_dir = Path(out_dir)
    write_npz_atomic(out_dir / LOG_FILE, _arrays(logs))
    write_json_atomic(out_dir / SUMMARY_FILE, summary)
    figure_path_writer(out_dir / "walk.png", lambda tmp: plots.plot_walk(logs, tmp))
