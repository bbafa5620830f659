name: push-high-1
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
  size: [0.073716, 0.057796, 0.041927]
  mass: 0.445519
  friction: 0.419837
  pose: [0.003456, -0.191784, 0.131081]
  target: true
gripper:
  pose: [0.003456, -0.343719, 0.0]
  opening: 0.05
  max_opening: 0.05
  palm: [0.07, 0.015, 0.02]
  finger: [0.008, 0.03, 0.02]
  mass: 1.0
meta: {generator: push-high, seed: 1}
