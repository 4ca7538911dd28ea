# ANYbotics ANYmal C, from example-robot-data (anymal_c_simple_description, BSD-3).
# Joints already follow the project's names and order; HFE/KFE bend as in the project's
# SDF (front knees back of the hip: KFE < 0 in front, > 0 behind). The foot link's origin
# is 22.5 mm below the centre of its 30 mm foot sphere. The depth camera is the robot's own
# front depth-camera optical frame (a RealSense D435 in the front face, 30 deg down).
# The 40 cm handle is welded where the project's SDF has it (rear top of the torso); the
# robot's own carrying handle keeps its name "handle", so this one is "guide_handle".
name: anymal_c
model: {package: example-robot-data, file: robots/anymal_c_simple_description/urdf/anymal.urdf}
base_body: base
legs:
  - {name: LF, joints: [LF_HAA, LF_HFE, LF_KFE], foot_frame: LF_foot_centre, foot_body: LF_FOOT, foot_offset: [0.0, 0.0, 0.0225], stance_guess: [0.0, 0.6, -1.2]}
  - {name: RF, joints: [RF_HAA, RF_HFE, RF_KFE], foot_frame: RF_foot_centre, foot_body: RF_FOOT, foot_offset: [0.0, 0.0, 0.0225], stance_guess: [0.0, 0.6, -1.2]}
  - {name: LH, joints: [LH_HAA, LH_HFE, LH_KFE], foot_frame: LH_foot_centre, foot_body: LH_FOOT, foot_offset: [0.0, 0.0, 0.0225], stance_guess: [0.0, -0.6, 1.2]}
  - {name: RH, joints: [RH_HAA, RH_HFE, RH_KFE], foot_frame: RH_foot_centre, foot_body: RH_FOOT, foot_offset: [0.0, 0.0, 0.0225], stance_guess: [0.0, -0.6, 1.2]}
foot_radius: 0.03
foot_friction: 0.8
body_box: [0.93, 0.24, 0.18]   # the description's torso box and end faces (0.58 + 2 x 0.175)
nominal_base_height: 0.53
fall_height: 0.25
handle: {body: guide_handle, grip_frame: handle_grip, mount: [-0.25, 0.0, 0.09], pitch_deg: 35.0, length: 0.40, mass: 0.5}
camera: {frame: depth_camera_front_depth_optical_frame}
gait_period: 0.5
# Swing PD scaled to the leg: the guide dog's 700 N/m, 20 N s/m times the ratio of the swing
# foot's operational-space mass, 1.59 kg against 0.50 kg (robot_plant.swing_foot_mass; ANYmal
# carries its knee drive at the knee), so the swing keeps the guide dog's natural frequency
# and damping. With the guide dog's gains the feet lagged the swing, were still 4-7 cm up
# when the schedule switched them to stance and were driven into the ground at 3.5 m/s.
trot: {swing_kp: 2240.0, swing_kd: 64.0}
# The observer counts an unscheduled swing leg's force only with the foot within 1 cm of the
# footholds' plane (the swing target's touchdown depth): the drives' 0.02 rad/s velocity
# noise differentiated at 400 Hz through these legs' inertia passed the 10 N threshold of
# "fused" for feet in mid-air (median 5.9 cm up, +0.48 N on w_hat_x); the early touch-downs
# it is for were all within 6.8 mm.
contact_height_max: 0.01
tick: 0.0025   # plant, trot controller and observer at 400 Hz (ANYmal's rate; it falls on the slope at 5 ms)
