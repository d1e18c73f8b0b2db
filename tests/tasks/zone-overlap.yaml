# Two arms whose zones overlap in a strip along x = 0 (tests/test_verify.py), and an object for
# each lying in that strip: each arm's grasp point is inside the other's zone, so each waits
# outside it (Engine._zoned) and neither can ever pick its object.
name: zone-overlap
description: >-
  Two arms with overlapping zones, each with its object in the overlap.
humans:
  H: {start: [0.0, 0.75, 0.25]}
objects:
  B: {position: [0.0, 0.15, 0.02]}
  C: {position: [0.0, 0.30, 0.02]}
robots:
  A1:
    home: [-0.3, -0.1, 0.3]
    zone: {min: [-1.0, -1.0, -0.1], max: [0.05, 1.0, 1.5]}
    subtasks:
      - {object: B, target: [-0.2, 0.0, 0.02], label: place B}
  A2:
    home: [0.3, -0.1, 0.3]
    zone: {min: [-0.05, -1.0, -0.1], max: [1.0, 1.0, 1.5]}
    subtasks:
      - {object: C, target: [0.2, 0.0, 0.02], label: place C}
