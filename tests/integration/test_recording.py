"""A ``--record`` HTML in headless Chromium: what the scene holds, and the robot on screen.

The recording of a short stop-force-ideal run with a user on the handle is loaded in
Debian's ``chromium`` (software GL); a script added to the page pauses the animation at
its start, renders one frame (the chase camera moves then), lists the scene tree and
projects the robot's base with the camera into normalised device coordinates, and reads
the canvas as PNG (start and end), saved in the test's tmp folder. Skipped, with the
command to run, where Chromium is not installed.
"""

from __future__ import annotations

import base64
import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = pytest.mark.skipif(
    CHROMIUM is None, reason="chromium not installed: apt-get install chromium"
)

#: Flags measured to render Meshcat's WebGL page headless on this machine.
FLAGS = ["--headless", "--no-sandbox", "--use-gl=swiftshader", "--enable-unsafe-swiftshader",
         "--disable-gpu", "--disable-background-networking", "--disable-component-update",
         "--disable-sync", "--no-first-run", "--virtual-time-budget=8000",
         "--window-size=1280,800"]

PROBE = """
<script>
setTimeout(function () {
  const out = {paths: [], base: null, ndc: null, images: [], ndc_at: []};
  try {
    function walk(node, prefix) {
      for (const name in node.children) {
        const path = prefix + "/" + name;
        out.paths.push(path);
        walk(node.children[name], path);
      }
    }
    walk(viewer.scene_tree, "");
    out.base = out.paths.find(p => /guide_dog\\/base$/.test(p)) || null;
    function base_ndc() {
      if (!out.base) { return null; }
      const obj = viewer.scene_tree.find(out.base.split("/").filter(s => s)).object;
      obj.updateWorldMatrix(true, false);
      const v = new MeshCat.THREE.Vector3();
      obj.getWorldPosition(v);
      viewer.camera.updateMatrixWorld(true);
      v.project(viewer.camera);
      return [v.x, v.y, v.z];
    }
    viewer.animator.pause();
    for (const t of [%(shots)s]) {
      viewer.animator.seek(t);
      viewer.render();
      viewer.render();  // the chase camera moves in the first render
      out.images.push(viewer.renderer.domElement.toDataURL("image/png"));
      out.ndc_at.push(base_ndc());
    }
    viewer.animator.seek(%(seek)s);
    viewer.render();
    viewer.render();
    out.ndc = base_ndc();
  } catch (e) { out.error = String(e); }
  const pre = document.createElement("pre");
  pre.id = "probe";
  pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
}, 4000);
</script>
"""


def _chromium(args: list[str], tmp_path: Path) -> subprocess.CompletedProcess:
    profile = tmp_path / "chromium-profile"
    return subprocess.run(
        [CHROMIUM, *FLAGS, f"--user-data-dir={profile}", *args],
        capture_output=True, text=True, timeout=180,
    )


def probe_recording(html: Path, tmp_path: Path, seek: float = 0.0,
                    shots: tuple[float, ...] = ()) -> dict:
    """The scene tree paths and the robot base's projection at ``seek`` s of the recording;
    ``images``: PNG data URLs of the canvas at the times ``shots``."""
    page = tmp_path / f"probe_{html.stem}.html"
    text = html.read_text()
    i = text.rfind("</body>")
    probe = PROBE % {"seek": seek, "shots": ", ".join(str(float(t)) for t in shots)}
    page.write_text(text[:i] + probe + text[i:])
    result = _chromium(["--dump-dom", page.as_uri()], tmp_path)
    found = re.search(r'<pre id="probe">(.*?)</pre>', result.stdout, re.S)
    assert found, f"no probe output; stderr: {result.stderr[-2000:]}"
    return json.loads(found.group(1).replace("&quot;", '"').replace("&amp;", "&"))


@pytest.fixture(scope="module")
def recording(tmp_path_factory) -> Path:
    from guide_diagram.sim.run import run
    from guide_diagram.sim.scenario import load_scenario

    tmp = tmp_path_factory.mktemp("recording")
    scenario = load_scenario("stop-force-ideal", overrides="human: {enabled: true}")
    html = tmp / "run.html"
    run(scenario, duration=3.0, out_dir=tmp / "out", record=html)
    return html


@pytest.fixture(scope="module")
def probe(recording) -> dict:
    """One Chromium run: the scene tree, the base's projection at t = 0, two screenshots."""
    out = probe_recording(recording, recording.parent, seek=0.0, shots=(0.0, 2.9))
    assert "error" not in out, out.get("error")
    return out


def test_the_scene_holds_robot_user_forces_reference_and_path(probe):
    paths = probe["paths"]
    assert probe["base"] is not None, "no robot base in the scene"
    for needed in ("/drake/user/figure", "/drake/user/handle", "/drake/force/true",
                   "/drake/force/estimate", "/drake/reference/p_R", "/drake/reference/p_C",
                   "/drake/path", "/drake/slope", "/drake/chase"):
        assert any(p == needed or p.startswith(needed + "/") for p in paths), needed


def test_the_robot_is_on_screen_at_the_start_and_the_camera_follows_it(probe):
    for ndc in (probe["ndc"], *probe["ndc_at"]):  # t = 0, then the shots (0 and 2.9 s)
        x, y, z = ndc
        assert -0.8 < x < 0.8 and -0.8 < y < 0.8 and -1.0 < z < 1.0, ndc


def test_screenshots(probe, tmp_path):
    """The canvas at the start and near the end, as PNG files in the test's tmp folder.

    Read from the page (``toDataURL`` after a render) rather than with ``chromium
    --screenshot``: on this loaded 2-core machine ``--screenshot`` of a Meshcat page
    sometimes never returns (seen with and without the chase camera script), while
    ``--dump-dom`` has returned every time.
    """
    for name, image in zip(("start", "end"), probe["images"], strict=True):
        data = base64.b64decode(image.split(",", 1)[1])
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
        (tmp_path / f"recording_{name}.png").write_bytes(data)
