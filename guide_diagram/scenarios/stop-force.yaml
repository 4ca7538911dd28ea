# Paper Fig. 3: flat ground, 0.5 m/s, nominal policies, 50 N opposing the motion from
# t = 12 s, no user; the walking quadruped, the momentum observer and the depth camera in
# the loop. The force acts at the handle grip, along -x of the heading frame.
name: stop-force
locomotion: trot
duration: 30.0
terrain: {layout: flat}
path:
  speed: 0.5
  segments:
  - !Line {start: [0.0, 0.0], end: [30.0, 0.0]}
  - !Line {start: [30.0, 0.0], end: [32.0, 0.0]}
stiffness_policy: N
damping_policy: N
slope_source: camera
scripted_wrench:
- {start: 12.0, wrench_B: [-50.0, 0.0, 0.0]}
