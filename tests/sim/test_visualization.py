"""Meshcat for a run (guide_diagram.sim.visualization): a server bound to this host, and the
scene with the reference path drawn."""

from __future__ import annotations

import socket
from urllib.parse import urlparse

import pytest
from pydrake.geometry import SceneGraph
from pydrake.systems.framework import DiagramBuilder

from guide_diagram.sim.scenario import load_scenario
from guide_diagram.sim.visualization import add_visualization, local_meshcat


@pytest.fixture(scope="module")
def meshcat():
    return local_meshcat()


def _outgoing_address() -> str | None:
    """This host's address on its default route (no packet is sent), if it has one."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.connect(("10.255.255.255", 1))
            return s.getsockname()[0]
        except OSError:
            return None


def test_local_meshcat_listens_on_localhost_only(meshcat):
    url = meshcat.web_url()
    host = urlparse(url).hostname
    assert host in ("localhost", "127.0.0.1"), url
    port = meshcat.port()
    assert urlparse(url).port == port
    with socket.create_connection(("127.0.0.1", port), timeout=2.0):
        pass  # reachable on the loopback interface
    other = _outgoing_address()
    if other is None or other.startswith("127."):
        return  # no other interface to try
    with pytest.raises(OSError), socket.create_connection((other, port), timeout=2.0):
        pass


def test_add_visualization_draws_the_path(meshcat):
    scenario = load_scenario("stop-force-ideal")
    builder = DiagramBuilder()
    scene_graph = builder.AddSystem(SceneGraph())
    meshcat.Delete("path")
    assert not meshcat.HasPath("path")
    add_visualization(builder, scene_graph, meshcat, scenario, scenario.path.build())
    assert meshcat.HasPath("path")
    names = {s.get_name() for s in builder.GetSystems()}
    assert any("meshcat" in n.lower() for n in names), names
