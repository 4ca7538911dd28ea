# The project's own primitive-shape ANYmal-class quadruped (models/guide_dog.sdf): the
# default robot and the fast path. Its numbers are mirrored by robot/model.py's constants
# (tests/robot/test_description.py checks they agree); masses come from the plant.
name: guide_dog
model: {package: "", file: guide_dog.sdf}
base_body: base
legs:
  - {name: LF, joints: [LF_HAA, LF_HFE, LF_KFE], foot_frame: LF_FOOT, stance_guess: [0.0, 0.6, -1.2]}
  - {name: RF, joints: [RF_HAA, RF_HFE, RF_KFE], foot_frame: RF_FOOT, stance_guess: [0.0, 0.6, -1.2]}
  - {name: LH, joints: [LH_HAA, LH_HFE, LH_KFE], foot_frame: LH_FOOT, stance_guess: [0.0, -0.6, 1.2]}
  - {name: RH, joints: [RH_HAA, RH_HFE, RH_KFE], foot_frame: RH_FOOT, stance_guess: [0.0, -0.6, 1.2]}
foot_radius: 0.03
foot_friction: 0.8
body_box: [0.96, 0.24, 0.18]
nominal_base_height: 0.55
fall_height: 0.25
handle: {in_model: true, body: handle, grip_frame: handle_grip}
camera: {frame: front_camera}
gait_period: 0.5
