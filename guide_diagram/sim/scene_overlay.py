"""What Meshcat shows besides the robot: the user, the handle forces, p_R and p_C, the
slope estimate, and a node the camera follows; a LeafSystem that publishes at 30 Hz.

Meshcat paths (under ``/drake``), so that a script can find them:

- ``user/figure`` a human figure standing at the hand p_H (the user's ``human_state``,
  planar, placed on the terrain), ``user/handle`` the link from the grip to the hand;
- ``force/true`` (ground truth, magenta) and ``force/estimate`` (the filtered estimate the
  admittance reads, blue): the planar force of the wrench at the base (both are expressed
  there, in F_B), drawn as arrows from :data:`FORCE_HEIGHT` above the base (clear of the
  handle and the user), side by side, :data:`FORCE_SCALE` m per N;
- ``reference/p_R`` and ``reference/p_C``: small frames at the reference and the compliant
  pose (on the terrain);
- ``slope/c<i>``: a plane patch :data:`PATCH_AHEAD` m ahead of the robot, tilted by the
  slope estimate phi_hat and coloured by c_k (one patch per colour bin, the others hidden);
  ``slope/invalid`` (grey) instead while the depth-camera estimator has no valid plane
  (it then holds its last phi);
- ``chase``: an empty node at the robot's ground point, which the recording's camera
  follows (:func:`guide_diagram.sim.visualization.recording_html`).

Everything is drawn with ``time_in_recording`` set, so it is shown live and also kept in
a recording. The sizes of the arrows and of the handle link are ``scale`` properties
(recorded as animation tracks), their poses transforms. Truth is only drawn: nothing here
is an output.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.geometry import Box, Cylinder, Meshcat, Rgba, Sphere
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.systems.framework import Context, EventStatus, LeafSystem

from guide_diagram.robot.grip import grip_offset_B
from guide_diagram.robot.model import NOMINAL_BASE_HEIGHT
from guide_diagram.sim.visualization import frame_robot
from guide_diagram.world import terrain
from guide_diagram.world.terrain import TerrainParams

#: Publish period of the overlay [s] (as the MeshcatVisualizer).
PUBLISH_PERIOD = 1.0 / 30.0
#: Length of a force arrow per newton [m/N] (50 N: 1 m).
FORCE_SCALE = 0.02
#: Height of the force arrows above the base's nominal height [m].
FORCE_HEIGHT = 0.3
#: Lateral offset of each force arrow from the base's centre line (+ true, - estimate) [m].
FORCE_SIDE = 0.07
#: Distance of the slope patch ahead of the base [m] (where the depth camera looks).
PATCH_AHEAD = 1.2
#: Upper edges of the c_k colour bins and their colours (blue: soft, red: stiff).
CK_BINS: tuple[tuple[float, tuple[float, float, float]], ...] = (
    (0.7, (0.15, 0.35, 0.95)),
    (0.9, (0.45, 0.7, 1.0)),
    (1.1, (0.3, 0.8, 0.3)),
    (1.5, (1.0, 0.65, 0.15)),
    (math.inf, (0.9, 0.15, 0.1)),
)
#: The live Meshcat's button that turns the chase camera off and on again.
FOLLOW_BUTTON = "Chase camera (on/off)"
#: Offset of the user's body centre from the hand, in the handle's heading frame [m].
BODY_BEHIND_HAND = 0.35
_TRUE_RGBA = Rgba(0.85, 0.1, 0.65, 1.0)
_ESTIMATE_RGBA = Rgba(0.05, 0.55, 0.95, 1.0)


def ck_bin(c_k: float) -> int:
    """Index of the colour bin of ``c_k`` in :data:`CK_BINS`."""
    for i, (edge, _) in enumerate(CK_BINS):
        if c_k < edge:
            return i
    return len(CK_BINS) - 1


def ground_z(params: TerrainParams, x: float, y: float) -> float:
    """Terrain height at (x, y) [m] (drawing only)."""
    return float(terrain.height_at(params, x, y))


def arrow_origin(params: TerrainParams, pose: np.ndarray, side: float) -> np.ndarray:
    """Tail of a force arrow: FORCE_HEIGHT above the base, ``side`` m to its left."""
    x, y, yaw = (float(v) for v in pose[:3])
    return np.array([x - side * math.sin(yaw), y + side * math.cos(yaw),
                     ground_z(params, x, y) + NOMINAL_BASE_HEIGHT + FORCE_HEIGHT])


def grip_position(params: TerrainParams, pose: np.ndarray) -> np.ndarray:
    """World position of the grip for a base at planar ``pose``, the base at its nominal
    height over the terrain (a drawing approximation: pitch and roll are ignored)."""
    x, y, yaw = (float(v) for v in pose[:3])
    r = grip_offset_B()
    c, s = math.cos(yaw), math.sin(yaw)
    gx, gy = x + c * r[0] - s * r[1], y + s * r[0] + c * r[1]
    return np.array([gx, gy, ground_z(params, x, y) + NOMINAL_BASE_HEIGHT + r[2]])


def segment_transform(start: np.ndarray, end: np.ndarray) -> tuple[RigidTransform, float]:
    """(X_WS, length): a frame at ``start`` whose z axis points at ``end``, and |end - start|.

    A zero-length segment keeps the identity rotation.
    """
    start, end = np.asarray(start, float), np.asarray(end, float)
    d = end - start
    length = float(np.linalg.norm(d))
    if length < 1e-9:
        return RigidTransform(start), 0.0
    z = d / length
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return RigidTransform(RotationMatrix(np.column_stack([x, y, z])), start), length


def force_in_world(wrench_B: np.ndarray, yaw: float) -> np.ndarray:
    """The planar force (f_x, f_y) of a wrench in F_B rotated into F_W (z = 0)."""
    c, s = math.cos(yaw), math.sin(yaw)
    fx, fy = float(wrench_B[0]), float(wrench_B[1])
    return np.array([c * fx - s * fy, s * fx + c * fy, 0.0])


def patch_pose(params: TerrainParams, pose: np.ndarray, phi_hat: float) -> RigidTransform:
    """Pose of the slope patch: PATCH_AHEAD ahead of the base, on the terrain, pitched so
    that it rises by phi_hat along the heading (positive uphill)."""
    x, y, yaw = (float(v) for v in pose[:3])
    px, py = x + PATCH_AHEAD * math.cos(yaw), y + PATCH_AHEAD * math.sin(yaw)
    R = RotationMatrix(RollPitchYaw(0.0, -float(phi_hat), yaw))
    return RigidTransform(R, [px, py, ground_z(params, px, py) + 0.08])


def _unit_arrow(meshcat: Meshcat, path: str, rgba: Rgba) -> None:
    """An arrow of length 1 along +z of ``path/arrow`` (scaled by its ``scale``)."""
    meshcat.SetObject(f"{path}/arrow/shaft", Cylinder(0.025, 0.85), rgba)
    meshcat.SetTransform(f"{path}/arrow/shaft", RigidTransform([0.0, 0.0, 0.425]))
    meshcat.SetObject(f"{path}/arrow/head", Box(0.09, 0.09, 0.15), rgba)
    meshcat.SetTransform(f"{path}/arrow/head", RigidTransform([0.0, 0.0, 0.925]))


def _triad(meshcat: Meshcat, path: str, size: float, opacity: float = 1.0) -> None:
    t = 0.02 * size / 0.25
    for axis, rgba in enumerate((Rgba(0.9, 0.1, 0.1, opacity), Rgba(0.1, 0.8, 0.1, opacity),
                                 Rgba(0.1, 0.2, 0.9, opacity))):
        dims = [t, t, t]
        dims[axis] = size
        offset = [0.0, 0.0, 0.0]
        offset[axis] = size / 2
        name = f"{path}/{'xyz'[axis]}"
        meshcat.SetObject(name, Box(*dims), rgba)
        meshcat.SetTransform(name, RigidTransform(offset))


def _human_figure(meshcat: Meshcat, path: str, hand_height: float) -> None:
    """A standing person in the frame of the hand (x along the handle, z up), feet at z = 0
    minus the hand height; the body stands BODY_BEHIND_HAND behind the hand."""
    skin, shirt, trousers = Rgba(0.95, 0.8, 0.65, 1), Rgba(0.2, 0.6, 0.55, 1), Rgba(0.2, 0.2,
                                                                                 0.3, 1)
    b = -BODY_BEHIND_HAND
    for name, shape, rgba, xyz in (
        ("legs", Box(0.18, 0.34, 0.85), trousers, (b, 0.0, 0.425)),
        ("torso", Cylinder(0.19, 0.6), shirt, (b, 0.0, 1.15)),
        ("head", Sphere(0.12), skin, (b, 0.0, 1.6)),
    ):
        meshcat.SetObject(f"{path}/{name}", shape, rgba)
        meshcat.SetTransform(f"{path}/{name}", RigidTransform(list(xyz)))
    shoulder = np.array([b + 0.05, 0.0, 1.38])
    hand = np.array([0.0, 0.0, hand_height])
    X, length = segment_transform(shoulder, hand)
    meshcat.SetObject(f"{path}/arm", Cylinder(0.045, length), shirt)
    meshcat.SetTransform(f"{path}/arm", X @ RigidTransform([0.0, 0.0, length / 2]))
    meshcat.SetObject(f"{path}/hand", Sphere(0.05), skin)
    meshcat.SetTransform(f"{path}/hand", RigidTransform(hand))


class SceneOverlay(LeafSystem):
    """Draws the user, the handle forces, p_R, p_C and the slope estimate in Meshcat.

    .. pydrake_system::

        name: SceneOverlay
        input_ports:
        - robot_pose
        - reference_pose
        - compliant_pose
        - wrench_true
        - wrench_estimate
        - slope
        - stiffness_scale
        - human_state (with a user only)
        - slope_valid (with the depth-camera estimator only)

    Poses are planar (x, y, yaw in F_W), wrenches (f_x, f_y, tau_z) in F_B, ``human_state``
    the user's position (x, y, z on the terrain) in F_W. A periodic publish at
    :data:`PUBLISH_PERIOD` (and one at initialization) sets the transforms; it has no
    outputs and no state.
    ``follow``: the live camera follows the robot (a chase view, re-aimed at each publish);
    the button :data:`FOLLOW_BUTTON` in Meshcat's controls turns it off (to orbit freely)
    and on again.
    """

    def __init__(self, meshcat: Meshcat, terrain_params: TerrainParams, has_user: bool,
                 period: float = PUBLISH_PERIOD, follow: bool = True,
                 has_validity: bool = False) -> None:
        super().__init__()
        self._meshcat = meshcat
        self._follow = follow
        self._terrain = terrain_params
        self._has_user = has_user
        self._ports = {name: self.DeclareVectorInputPort(name, size) for name, size in (
            ("robot_pose", 3), ("reference_pose", 3), ("compliant_pose", 3),
            ("wrench_true", 3), ("wrench_estimate", 3), ("slope", 1), ("stiffness_scale", 1),
        )}
        if has_user:
            self._ports["human_state"] = self.DeclareVectorInputPort("human_state", 3)
        if has_validity:
            self._ports["slope_valid"] = self.DeclareVectorInputPort("slope_valid", 1)
        self._shown_bin: list[int | None] = [None]
        if follow:
            meshcat.DeleteButton(FOLLOW_BUTTON, strict=False)
            meshcat.AddButton(FOLLOW_BUTTON)
        self.DeclarePeriodicPublishEvent(period, 0.0, self._publish)
        self.DeclareInitializationPublishEvent(self._initialize)
        self._draw_objects()

    def _draw_objects(self) -> None:
        m = self._meshcat
        for path in ("user", "force", "reference", "slope", "chase"):
            m.Delete(path)
        _unit_arrow(m, "force/true", _TRUE_RGBA)
        _unit_arrow(m, "force/estimate", _ESTIMATE_RGBA)
        _triad(m, "reference/p_R", 0.35)
        _triad(m, "reference/p_C", 0.25, opacity=0.6)
        for i, (_, rgb) in enumerate(CK_BINS):
            m.SetObject(f"slope/c{i}", Box(0.9, 0.7, 0.02), Rgba(*rgb, 1.0))
        m.SetObject("slope/invalid", Box(0.9, 0.7, 0.02), Rgba(0.55, 0.55, 0.55, 1.0))
        if self._has_user:
            hand_height = NOMINAL_BASE_HEIGHT + grip_offset_B()[2]
            _human_figure(m, "user/figure", hand_height)
            m.SetObject("user/handle/link/rod", Cylinder(0.015, 1.0), Rgba(0.95, 0.85, 0.1, 1))
            m.SetTransform("user/handle/link/rod", RigidTransform([0.0, 0.0, 0.5]))
        m.SetObject("chase/marker", Sphere(0.001), Rgba(0, 0, 0, 0))

    def _value(self, name: str, context: Context) -> np.ndarray:
        return self._ports[name].Eval(context)

    def _segment(self, path: str, start: np.ndarray, end: np.ndarray, t: float,
                 width: float = 1.0) -> None:
        X, length = segment_transform(start, end)
        self._meshcat.SetTransform(path, X, t)
        self._meshcat.SetProperty(f"{path}/arrow" if path.startswith("force") else
                                  f"{path}/link", "scale",
                                  [width, width, max(length, 1e-4)], t)

    def _planar_frame(self, path: str, pose: np.ndarray, t: float) -> None:
        x, y, yaw = (float(v) for v in pose[:3])
        X = RigidTransform(RollPitchYaw(0.0, 0.0, yaw), [x, y, ground_z(self._terrain, x, y)
                                                          + 0.07])
        self._meshcat.SetTransform(path, X, t)

    def _initialize(self, context: Context) -> EventStatus:
        self._shown_bin[0] = None  # a new run (or recording) sets every patch's visibility
        return self._publish(context)

    def _publish(self, context: Context) -> EventStatus:
        m, t = self._meshcat, context.get_time()
        pose = self._value("robot_pose", context)
        yaw = float(pose[2])
        grip = grip_position(self._terrain, pose)
        for name, port, side in (("true", "wrench_true", FORCE_SIDE),
                                 ("estimate", "wrench_estimate", -FORCE_SIDE)):
            force = force_in_world(self._value(port, context), yaw)
            tail = arrow_origin(self._terrain, pose, side)
            self._segment(f"force/{name}", tail, tail + FORCE_SCALE * force, t)
        self._planar_frame("reference/p_R", self._value("reference_pose", context), t)
        self._planar_frame("reference/p_C", self._value("compliant_pose", context), t)
        phi_hat = float(self._value("slope", context)[0])
        m.SetTransform("slope", patch_pose(self._terrain, pose, phi_hat), t)
        shown = ck_bin(float(self._value("stiffness_scale", context)[0]))
        if "slope_valid" in self._ports and self._value("slope_valid", context)[0] < 0.5:
            shown = len(CK_BINS)
        if shown != self._shown_bin[0]:
            for i in range(len(CK_BINS) + 1):
                name = f"slope/c{i}" if i < len(CK_BINS) else "slope/invalid"
                m.SetProperty(name, "visible", i == shown, t)
            self._shown_bin[0] = shown
        ground = np.array([pose[0], pose[1], ground_z(self._terrain, pose[0], pose[1])])
        m.SetTransform("chase", RigidTransform(ground), t)
        if self._follow and m.GetButtonClicks(FOLLOW_BUTTON) % 2 == 0:
            frame_robot(m, ground)
        if self._has_user:
            h = self._value("human_state", context)
            hand = np.array([h[0], h[1], grip[2]])
            feet = h[2]  # the user walks on the terrain: z is its height under them
            m.SetTransform("user/figure", RigidTransform(
                RollPitchYaw(0.0, 0.0, yaw), [hand[0], hand[1], feet]), t)
            self._segment("user/handle", grip, hand, t)
        return EventStatus.Succeeded()


def add_scene_overlay(builder, meshcat: Meshcat, terrain_params: TerrainParams,
                      ports: dict) -> SceneOverlay:
    """Adds a :class:`SceneOverlay` fed from ``ports`` (the diagram's log ports, keyed as in
    log.npz: p_B, p_R, p_C, w_true, w_hat, phi_hat, c_k and, where present, p_H and
    slope_valid)."""
    overlay = builder.AddNamedSystem(
        "scene_overlay", SceneOverlay(meshcat, terrain_params, has_user="p_H" in ports,
                                      has_validity="slope_valid" in ports)
    )
    for name, key in (("robot_pose", "p_B"), ("reference_pose", "p_R"),
                      ("compliant_pose", "p_C"), ("wrench_true", "w_true"),
                      ("wrench_estimate", "w_hat"), ("slope", "phi_hat"),
                      ("stiffness_scale", "c_k"), ("human_state", "p_H"),
                      ("slope_valid", "slope_valid")):
        if key in ports and overlay.HasInputPort(name):
            builder.Connect(ports[key], overlay.GetInputPort(name))
    return overlay
