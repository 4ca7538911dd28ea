# Paper Fig. 3 with the ideal base: flat, 0.5 m/s, nominal policies, 50 N opposing the
# motion from t = 12 s. The path is long enough that the robot is still on a
# constant-speed line when it stops (only the short final line decelerates).
name: stop-force-ideal
locomotion: ideal
duration: 30.0
path:
  speed: 0.5
  segments:
  - !Line {start: [0.0, 0.0], end: [30.0, 0.0]}
  - !Line {start: [30.0, 0.0], end: [32.0, 0.0]}
stiffness_policy: N
damping_policy: N
slope_source: profile
slope_profile:
- {s: 0.0, phi: 0.0}
scripted_wrench:
- {start: 12.0, wrench_B: [-50.0, 0.0, 0.0]}
