name: push-high-0
task: push
table:
  rects:
  - center: [0.0, 0.0]
    size: [0.25, 0.6]
  thickness: 0.04
safe_margin: 0.05
goal:
  center: [0.0, 0.15]
  radius: 0.04
objects:
- name: object
  shape: box
  size: [0.050413, 0.070332, 0.048779]
  mass: 0.637698
  friction: 0.41745
  pose: [0.001257, -0.201321, 0.042654]
  target: true
gripper:
  pose: [0.001257, -0.358739, 0.0]
  opening: 0.05
  max_opening: 0.05
  palm: [0.07, 0.015, 0.02]
  finger: [0.008, 0.03, 0.02]
  mass: 1.0
meta: {generator: push-high, seed: 0}
