"""The files a run writes, shared by the runner (which writes them) and by evaluation and
analysis (which read them): one definition of each name and of the sampling period.

A run's folder holds ``log.npz`` (arrays sampled every :data:`LOG_PERIOD`, keys in
:data:`CLOSED_LOOP_KEYS` for a guided run), ``summary.json`` (strict JSON) and figures.
"""

from __future__ import annotations

#: Sampling period of every logged signal [s]: log.npz is at 100 Hz.
LOG_PERIOD = 0.01
#: The arrays of a run.
LOG_FILE = "log.npz"
#: The run's identity, timing, parameters and metrics.
SUMMARY_FILE = "summary.json"

#: Keys of a guided (closed-loop) run's log.npz, each N samples (N x 3 for poses, twists,
#: wrenches): ``t``; poses ``p_B``, ``p_R``, ``p_C`` (x, y, yaw in F_W); ``dp_R``, ``dp_C``;
#: ``v_B`` (base twist in the heading frame); ``u`` (the command, F_B); ``w_hat`` (the
#: filtered estimate, F_B); ``w_true`` (ground truth at the grip, F_B); ``phi_hat``,
#: ``phi_true``; ``c_k``, ``c_d``; ``tank``; ``storage``; ``s`` (arc length); ``fell``.
CLOSED_LOOP_KEYS: tuple[str, ...] = (
    "t", "p_B", "p_R", "p_C", "dp_R", "dp_C", "v_B", "u", "w_hat", "w_true", "phi_hat",
    "phi_true", "c_k", "c_d", "tank", "storage", "s", "fell",
)
