"""Ground truth for logs and comparison plots only (never an input of a controller)."""

from __future__ import annotations

import numpy as np

from guide_diagram.world import terrain
from guide_diagram.world.terrain import TerrainParams


def true_slope_log(params: TerrainParams, p_B: np.ndarray) -> np.ndarray:
    """``phi_true``: the true slope of the terrain the front camera looks at, per log row.

    ``terrain.slope_ahead`` (the slope ``DEFAULT_LOOK_AHEAD`` m ahead of the base, in the
    heading direction) at each logged base pose (x, y, yaw), computed after the run from
    the logs, so no ground truth is evaluated inside the diagram.
    """
    p_B = np.asarray(p_B, dtype=float).reshape(-1, 3)
    return np.asarray(terrain.slope_ahead(params, p_B[:, 0], p_B[:, 1], p_B[:, 2]), dtype=float)
