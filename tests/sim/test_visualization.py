"""Meshcat for a run (guide_diagram.sim.visualization): a server bound to this host, and the
scene with the reference path drawn."""

from __future__ import annotations

import socket
from urllib.parse import urlparse

import numpy as np
import pytest
from pydrake.geometry import SceneGraph
from pydrake.systems.framework import DiagramBuilder

from guide_diagram.sim.scenario import load_scenario
from guide_diagram.sim.visualization import (
    CAMERA_OFFSET,
    add_visualization,
    chase_camera_html,
    local_meshcat,
    path_ribbon,
    recording_html,
    start_ground_point,
)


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


def test_local_meshcat_binds_localhost():
    meshcat = local_meshcat()
    assert "localhost" in meshcat.web_url() or "127.0.0.1" in meshcat.web_url()


def test_path_ribbon_is_a_band_of_the_width():
    xy = np.column_stack([np.linspace(0, 1, 5), np.zeros(5)])
    vertices, faces = path_ribbon(xy, np.zeros(5), width=0.2)
    assert vertices.shape == (3, 10) and faces.shape == (3, 8)
    np.testing.assert_allclose(vertices[1, 0::2], 0.1)
    np.testing.assert_allclose(vertices[1, 1::2], -0.1)
    assert faces.max() == 9


def test_chase_script_goes_before_the_body_end():
    html = chase_camera_html("<html><body><p>x</p></body></html>")
    assert html.index("chase camera") < html.index("</body>")
    assert chase_camera_html("no body").startswith("no body")


def test_recording_html_frames_the_start():
    scenario = load_scenario("stop-force-ideal")
    meshcat = local_meshcat()
    html = recording_html(meshcat, scenario)
    assert "render_callback" in html
    np.testing.assert_allclose(start_ground_point(scenario), [0.0, 0.0, 0.0])
    assert len(CAMERA_OFFSET) == 3
