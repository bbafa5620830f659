name: push-high-2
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
  shape: cylinder
  size: [0.042757, 0.046001]
  mass: 0.637136
  friction: 0.27516
  pose: [0.001891, -0.205227, 0.0]
  target: true
gripper:
  pose: [0.001891, -0.332985, 0.0]
  opening: 0.05
  max_opening: 0.05
  palm: [0.07, 0.015, 0.02]
  finger: [0.008, 0.03, 0.02]
  mass: 1.0
meta: {generator: push-high, seed: 2}
