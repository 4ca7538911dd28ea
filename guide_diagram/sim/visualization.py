"""Meshcat for a run: the scene, the reference path, and a server that stays on this host.

Drake's ``Meshcat()`` with default parameters listens on every network interface while it
prints a localhost URL; :func:`local_meshcat` binds 127.0.0.1 unless asked otherwise.
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry import (
    Meshcat,
    MeshcatParams,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    Rgba,
    SceneGraph,
)
from pydrake.systems.framework import DiagramBuilder

from guide_diagram.control.path import Path
from guide_diagram.sim.scenario import Scenario
from guide_diagram.world import terrain


def local_meshcat(host: str = "localhost", port: int | None = None) -> Meshcat:
    """A Meshcat server bound to ``host`` (127.0.0.1 by default; ``"*"`` opens it to all)."""
    params = MeshcatParams()
    params.host = host
    if port is not None:
        params.port = port
    return Meshcat(params)


def add_visualization(
    builder: DiagramBuilder, scene_graph: SceneGraph, meshcat: Meshcat, scenario: Scenario,
    path: Path,
) -> None:
    """Meshcat: the scene (illustration geometry) and the reference path drawn on the ground."""
    MeshcatVisualizer.AddToBuilder(
        builder, scene_graph, meshcat, MeshcatVisualizerParams(publish_period=1.0 / 30.0)
    )
    s = np.linspace(0.0, path.length, max(50, int(path.length * 10)))
    xy = np.array([path.pose_at(si)[:2] for si in s])
    z = np.asarray(terrain.height_at(scenario.terrain, xy[:, 0], xy[:, 1])) + 0.02
    meshcat.SetLine("path", np.vstack([xy.T, z]), line_width=3.0, rgba=Rgba(0.1, 0.4, 0.9, 1.0))
