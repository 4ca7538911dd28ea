"""The files a run writes, shared by the runner (which writes them) and by evaluation and
analysis (which read them): one definition of each name and of the sampling period.

Every file is written atomically: under a temporary name in the same folder, then renamed,
so a reader (or a run killed mid-write) sees the previous complete file or the new one,
never a truncated one; JSON is strict (NaN and infinity become ``null``).

A run's folder holds ``log.npz`` (arrays sampled every :data:`LOG_PERIOD`, keys in
:data:`CLOSED_LOOP_KEYS` for a guided run), ``summary.json`` (strict JSON) and figures.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

#: Sampling period of every logged signal [s]: log.npz is at 100 Hz.
LOG_PERIOD = 0.01
#: The arrays of a run.
LOG_FILE = "log.npz"
#: The run's identity, timing, parameters and metrics.
SUMMARY_FILE = "summary.json"

#: Keys of a guided (closed-loop) run's log.npz, each N samples (N x 3 for poses, twists,
#: wrenches): ``t``; poses ``p_B``, ``p_R``, ``p_C`` (x, y, yaw in F_W); ``dp_R``, ``ddp_R``
#: (the reference's velocity and acceleration), ``dp_C``;
#: ``v_B`` (base twist in the heading frame); ``u`` (the command, F_B); ``w_hat`` (the
#: filtered estimate, F_B); ``w_true`` (ground truth at the grip, F_B); ``phi_hat``,
#: ``phi_true``; ``c_k``, ``c_d``; ``tank``; ``storage``; ``s`` (arc length); ``fell``.
CLOSED_LOOP_KEYS: tuple[str, ...] = (
    "t", "p_B", "p_R", "p_C", "dp_R", "ddp_R", "dp_C", "v_B", "u", "w_hat", "w_true",
    "phi_hat",
    "phi_true", "c_k", "c_d", "tank", "storage", "s", "fell",
)


def _umask_mode(fd: int) -> None:
    """Give a mkstemp file (0600) the mode a plain open() would (0666 less the umask)."""
    umask = os.umask(0)
    os.umask(umask)
    os.fchmod(fd, 0o666 & ~umask)


def _atomic(path: Path, write: Callable[[Path], None], suffix: str = ".tmp") -> None:
    """``write(tmp)`` a temporary file beside ``path``, then rename it to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=path.parent)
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
    """``draw(tmp)`` saves a figure; it is then renamed to ``path`` (the temporary name keeps
    the suffix, which tells matplotlib the format)."""
    _atomic(path, draw, suffix=Path(path).suffix)
