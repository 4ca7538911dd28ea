# slope-tank with the energy tank disabled: every stiffness change the U policy requests
# passes, so the stiffness rise at the foot of the uphill, met by the user pulling back,
# injects energy into the admittance (the paper's Fig. 4 argument for the tank).
name: tank-off
locomotion: trot
duration: 200.0
start_pose: [0.0, 0.0, 0.0]
terrain: {layout: playground}
path:
  speed: 0.5
  segments:
  - !Line {start: [0.0, 0.0], end: [62.0, 0.0]}
  - !Line {start: [62.0, 0.0], end: [64.0, 0.0]}
stiffness_policy: U
damping_policy: D
slope_source: camera
human:
  enabled: true
  events:
  - {kind: pull_back, start: 7.0, duration: 3.0, factor: 0.5}
tank: {enabled: false}
