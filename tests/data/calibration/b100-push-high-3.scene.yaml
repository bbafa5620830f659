name: push-high-3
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
  size: [0.057465, 0.040941]
  mass: 0.459876
  friction: 0.391621
  pose: [0.020409, -0.225557, 0.0]
  target: true
gripper:
  pose: [0.020409, -0.368022, 0.0]
  opening: 0.05
  max_opening: 0.05
  palm: [0.07, 0.015, 0.02]
  finger: [0.008, 0.03, 0.02]
  mass: 1.0
meta: {generator: push-high, seed: 3}
