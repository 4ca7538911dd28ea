"""The plant of a robot description: the project's SDF, or a published URDF made ready.

:func:`add_robot` puts the robot of a :class:`~guide_diagram.robot.description.RobotDescription`
into a MultibodyPlant. The project's own model (``package: ""``) goes through
:func:`guide_diagram.robot.model.add_guide_dog` unchanged, the default and fast path. A URDF
of ``example-robot-data`` (the optional ``robots`` extra) is read with Drake's parser and a
package map pointed at the package's share folder, after this preparation of its text:

- every ``<collision>`` is removed, and the robot gets the project's contact geometry
  instead: a sphere on each foot (``foot_radius``, ``foot_friction``) and one torso box
  (``body_box``), so that contact costs what it costs with the SDF;
- ``<transmission>`` and ``<gazebo>`` elements are removed; the twelve actuators are added
  in the project's order LF, RF, LH, RH (abduction, flexion, knee) with the URDF's effort
  limits, so the actuation vector is the project's 12-vector;
- mesh visuals are replaced by Wavefront OBJ copies (:mod:`.mesh_cache`: Drake's
  illustration and Meshcat read OBJ, not COLLADA); a mesh that cannot be converted is left
  out (the robot then shows its primitive shapes, feet and torso box);
- the 0.40 m handle body with its grip frame and, where the robot has none, the depth
  camera frame are added from the description.

The standing pose is solved on the plant (:func:`standing_joint_positions`): feet centred
below the hip-flexion axes at the nominal height, the knees bent the way the description's
``stance_guess`` starts them.
"""

import logging
import math
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
from pydrake.geometry import Box, Cylinder, ProximityProperties, Sphere
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import CoulombFriction, MultibodyPlant
from pydrake.multibody.tree import FixedOffsetFrame, ModelInstanceIndex, SpatialInertia

from guide_diagram.robot import mesh_cache
from guide_diagram.robot import model as own_model
from guide_diagram.robot.description import RobotDescription, get_description

#: The extra's install hint, in every message about a missing package.
EXTRA_HINT = "example-robot-data not installed: pip install '.[robots]'"
#: Torso-box friction (as the project's SDF).
BODY_FRICTION = 0.5
_GREY = np.array([0.15, 0.15, 0.15, 1.0])


def package_share(package: str) -> Path:
    """The share folder of ``package`` (``example-robot-data``), or ValueError with the hint."""
    for root in map(Path, sys.path):
        candidate = root / "cmeel.prefix" / "share" / package
        if (candidate / "robots").is_dir():
            return candidate
    raise ValueError(f"{package}: {EXTRA_HINT}")


def extra_available() -> bool:
    """Whether ``example-robot-data`` is installed."""
    try:
        package_share("example-robot-data")
    except ValueError:
        return False
    return True


def _prepared_urdf(description: RobotDescription, share: Path) -> tuple[str, dict[str, float]]:
    """(URDF text without collisions, transmissions, gazebo tags, with OBJ visuals; the
    effort limits of the description's joints from the URDF)."""
    path = share / description.model.file
    if not path.exists():
        raise ValueError(f"robot {description.name}: {path} does not exist ({EXTRA_HINT})")
    root = ET.parse(path).getroot()
    for tag in ("transmission", "gazebo"):
        for element in list(root.findall(tag)):
            root.remove(element)
    prefix = f"package://{description.model.package}/"
    for link in root.iter("link"):
        for element in list(link):
            if element.tag == "collision":
                link.remove(element)
            elif element.tag == "visual":
                mesh = element.find("geometry/mesh")
                if mesh is None:
                    continue
                name = mesh.get("filename", "")
                source = share / name[len(prefix):] if name.startswith(prefix) else None
                obj = mesh_cache.obj_for(source) if source is not None else None
                if obj is None:
                    link.remove(element)
                else:
                    mesh.set("filename", obj.resolve().as_uri())
    efforts = {}
    for joint in root.iter("joint"):
        limit = joint.find("limit")
        if limit is not None and limit.get("effort") is not None:
            efforts[joint.get("name")] = float(limit.get("effort"))
    return ET.tostring(root, encoding="unicode"), efforts


def _contact_properties(friction: float) -> ProximityProperties:
    props = ProximityProperties()
    props.AddProperty("material", "coulomb_friction", CoulombFriction(friction, friction))
    return props


def _add_handle(plant: MultibodyPlant, model: ModelInstanceIndex,
                description: RobotDescription) -> None:
    """The rigid handle bar, welded to the base, rising backwards; grip frame at its end
    with the axes of F_B (as the project's SDF)."""
    h = description.handle
    pitch = math.radians(h.pitch_deg)
    R_BH = RotationMatrix.MakeZRotation(math.pi) @ RotationMatrix.MakeYRotation(-pitch)
    inertia = SpatialInertia.ThinRodWithMassAboutEnd(h.mass, h.length, [1.0, 0.0, 0.0])
    body = plant.AddRigidBody(h.body, model, inertia)
    base = plant.GetBodyByName(description.base_body, model)
    plant.WeldFrames(base.body_frame(), body.body_frame(), RigidTransform(R_BH, h.mount))
    if plant.geometry_source_is_registered():
        X_HV = RigidTransform(RotationMatrix.MakeYRotation(math.pi / 2), [h.length / 2, 0, 0])
        plant.RegisterVisualGeometry(body, X_HV, Cylinder(0.012, h.length), f"{h.body}_bar",
                                     _GREY)
    plant.AddFrame(FixedOffsetFrame(h.grip_frame, body.body_frame(),
                                    RigidTransform(R_BH.inverse(), [h.length, 0.0, 0.0])))


def camera_rotation(pitch_deg: float) -> RotationMatrix:
    """R_BC of a camera looking along x_B pitched ``pitch_deg`` down (Drake's convention:
    +z optical axis, +x right, +y down)."""
    R0 = RotationMatrix(np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]]))
    return RotationMatrix.MakeYRotation(math.radians(pitch_deg)) @ R0


def _add_frames_and_geometry(plant: MultibodyPlant, model: ModelInstanceIndex,
                             description: RobotDescription) -> None:
    feet = _contact_properties(description.foot_friction)
    geometry = plant.geometry_source_is_registered()  # not on a plant without a SceneGraph
    for leg in description.legs:
        body = plant.GetBodyByName(leg.foot_body, model)
        X = RigidTransform(leg.foot_offset)
        plant.AddFrame(FixedOffsetFrame(leg.foot_frame, body.body_frame(), X))
        if not geometry:
            continue
        sphere = Sphere(description.foot_radius)
        plant.RegisterCollisionGeometry(body, X, sphere, f"{leg.name}_foot_collision", feet)
        plant.RegisterVisualGeometry(body, X, sphere, f"{leg.name}_foot_visual", _GREY)
    base = plant.GetBodyByName(description.base_body, model)
    if geometry:
        plant.RegisterCollisionGeometry(base, RigidTransform(description.body_box_offset),
                                        Box(*description.body_box), "torso_collision",
                                        _contact_properties(BODY_FRICTION))
    _add_handle(plant, model, description)
    cam = description.camera
    if cam.parent:
        parent = plant.GetBodyByName(cam.parent, model).body_frame()
        plant.AddFrame(FixedOffsetFrame(cam.frame, parent,
                                        RigidTransform(camera_rotation(cam.pitch_deg), cam.xyz)))


def _parse_urdf(plant: MultibodyPlant, description: RobotDescription) -> ModelInstanceIndex:
    share = package_share(description.model.package)
    text, efforts = _prepared_urdf(description, share)
    parser = Parser(plant)
    parser.package_map().Add(description.model.package, str(share))
    drake_log = logging.getLogger("drake")
    level = drake_log.level
    drake_log.setLevel(logging.ERROR)  # the published inertias warn (not physically tight)
    try:
        (model,) = parser.AddModelsFromString(text, "urdf")
    finally:
        drake_log.setLevel(level)
    for name in description.joint_names:
        if name not in efforts:
            raise ValueError(f"robot {description.name}: joint {name} has no effort limit "
                             f"in {description.model.file}")
        plant.AddJointActuator(name, plant.GetJointByName(name, model), efforts[name])
    _add_frames_and_geometry(plant, model, description)
    return model


def add_robot(plant: MultibodyPlant, description: RobotDescription | None = None,
              ) -> ModelInstanceIndex:
    """Adds the robot to ``plant`` (not finalized), default state standing at the origin."""
    description = description or get_description()
    if description.uses_own_model:
        return own_model.add_guide_dog(plant)
    model = _parse_urdf(plant, description)
    set_standing_pose(plant, model, description)
    return model


def set_standing_pose(plant: MultibodyPlant, model: ModelInstanceIndex,
                      description: RobotDescription | None = None, x: float = 0.0,
                      y: float = 0.0, yaw: float = 0.0, ground_z: float = 0.0) -> None:
    """The plant's default state: standing at (x, y, yaw) on ground of height ground_z."""
    description = description or get_description()
    if description.uses_own_model:
        own_model.set_default_standing_pose(plant, model, x=x, y=y, yaw=yaw, ground_z=ground_z)
        return
    base = plant.GetBodyByName(description.base_body, model)
    plant.SetDefaultFloatingBaseBodyPose(base, RigidTransform(
        RollPitchYaw(0.0, 0.0, yaw), [x, y, ground_z + description.nominal_base_height]))
    q = standing_joint_positions(description)
    for name, angle in zip(description.joint_names, q, strict=True):
        plant.GetJointByName(name, model).set_default_angle(float(angle))


_STANDING: dict[tuple, tuple[np.ndarray, ...]] = {}


def _standing(description: RobotDescription) -> tuple[np.ndarray, ...]:
    """(12 standing joint angles, 4 x 3 hip-flexion axis points in F_B, 4 x 3 foot centres
    in F_B at the standing pose), solved on a throwaway plant (module docstring); cached by
    the description's name, height and guesses."""
    key = (description.name, description.model.file, description.nominal_base_height,
           description.foot_radius, tuple(tuple(leg.stance_guess) for leg in description.legs))
    if key not in _STANDING:
        _STANDING[key] = _solve_standing(description)
    return _STANDING[key]


def _solve_standing(description: RobotDescription) -> tuple[np.ndarray, ...]:
    plant = MultibodyPlant(0.0)
    model = _parse_urdf(plant, description)
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    base = plant.GetBodyByName(description.base_body, model).body_frame()
    plant.SetFreeBodyPose(ctx, plant.GetBodyByName(description.base_body, model),
                          RigidTransform())
    depth = description.nominal_base_height - description.foot_radius
    q_all, hips, feet = [], [], []
    for leg in description.legs:
        joints = [plant.GetJointByName(n, model) for n in leg.joints]
        foot = plant.GetFrameByName(leg.foot_frame, model)
        hip = joints[1].frame_on_parent().CalcPose(ctx, base).translation()
        q = np.array(leg.stance_guess, float)

        def residual(q2: np.ndarray, joints=joints, foot=foot, q=q, hip=hip) -> np.ndarray:
            for joint, angle in zip(joints, [q[0], *q2], strict=True):
                joint.set_angle(ctx, float(angle))
            p = foot.CalcPose(ctx, base).translation()
            return np.array([p[0] - hip[0], p[2] + depth])

        q2 = q[1:].copy()
        for _ in range(50):
            r = residual(q2)
            if np.max(np.abs(r)) < 1e-10:
                break
            J = np.column_stack([(residual(q2 + d) - r) / 1e-7 for d in np.eye(2) * 1e-7])
            q2 = q2 - np.linalg.solve(J, r)
        if np.max(np.abs(residual(q2))) > 1e-6:
            raise ValueError(f"robot {description.name}: no standing pose for leg {leg.name} "
                             f"at nominal_base_height {description.nominal_base_height} m")
        q_all += [q[0], *q2]
        hips.append(hip)
        feet.append(foot.CalcPose(ctx, base).translation())
    return np.array(q_all), np.array(hips), np.array(feet)


def standing_joint_positions(description: RobotDescription | None = None) -> np.ndarray:
    """The 12 standing joint angles (rad, the project's order) of the description's robot."""
    description = description or get_description()
    if description.uses_own_model:
        return own_model.NOMINAL_JOINT_POSITIONS
    return _standing(description)[0].copy()


def hip_positions_B(description: RobotDescription | None = None) -> np.ndarray:
    """4 x 3 points of the hip-flexion axes in F_B (the nominal footholds' x)."""
    description = description or get_description()
    if description.uses_own_model:
        return own_model.P_B_HFE
    return _standing(description)[1].copy()


def stance_width(description: RobotDescription | None = None) -> float:
    """Lateral distance of the standing feet from the body axis [m]."""
    description = description or get_description()
    if description.uses_own_model:
        return abs(own_model.P_B_HFE[0, 1]) + own_model.KNEE_OUTBOARD
    return float(np.mean(np.abs(_standing(description)[2][:, 1])))
