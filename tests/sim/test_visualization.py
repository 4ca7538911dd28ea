"""Meshcat helpers: a local server, the path ribbon, the chase camera in the recording."""

from __future__ import annotations

import numpy as np

from guide_diagram.sim.scenario import load_scenario
from guide_diagram.sim.visualization import (
    CAMERA_OFFSET,
    chase_camera_html,
    local_meshcat,
    path_ribbon,
    recording_html,
    start_ground_point,
)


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
