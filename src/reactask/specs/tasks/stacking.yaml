# yaml-language-server: $schema=../schemas/task.schema.json
# Single-arm stacking (Sec. V.A.1, Fig. 3): n = 2, the robot A1 and the human H.
# Blue blocks go in a straight line at the bottom; yellow bricks go on top, each spanning two
# adjacent blue blocks. The person may add a third blue block (O^4) and a second yellow brick
# (O^5) at run time: they are declared here with `present: false` and extend A1's sequence
# when they appear. A single arm needs no collaboration vector: r̄_1^i = 0 (Sec. V.A.1).
#
# Frame: the table top is z = 0, x to the robot's right, y away from the robot. Block poses
# are their centres; a grasp is taken at the centre (top-down).
name: stacking
description: >-
  Single-arm stacking: blue blocks in a line at the bottom, yellow bricks on top between
  adjacent blue blocks; a person may hand over, take over, move, hold and add blocks.
humans:
  H: {start: [0.0, 0.75, 0.25]}
tolerances: {engage: 0.01, target: 0.01, home: 0.01, contact: 0.06}
reaction: {matrix: 3}
workspace:
  table: {center: [0.0, 0.1, -0.02], size: [1.0, 0.8, 0.04]}
objects:
  O1: {position: [-0.22, 0.14, 0.02], size: [0.04, 0.04, 0.04], color: blue}
  O2: {position: [-0.12, 0.22, 0.02], size: [0.04, 0.04, 0.04], color: blue}
  O3: {position: [0.18, 0.16, 0.02], size: [0.08, 0.04, 0.04], color: yellow}
  O4: {position: [0.26, 0.24, 0.02], size: [0.04, 0.04, 0.04], color: blue, present: false}
  O5: {position: [0.10, 0.28, 0.02], size: [0.08, 0.04, 0.04], color: yellow, present: false}
robots:
  A1:
    base: [0.0, -0.30, 0.0]
    home: [0.0, -0.12, 0.30]
    speed: 0.3
    subtasks:
      - {object: O1, pattern: pick-and-place, target: [-0.08, 0.02, 0.02], label: blue 1}
      - {object: O2, pattern: pick-and-place, target: [0.0, 0.02, 0.02], label: blue 2}
      - {object: O3, pattern: pick-and-place, target: [-0.04, 0.02, 0.06], label: yellow 1}
      - {object: O4, pattern: pick-and-place, target: [0.08, 0.02, 0.02], label: blue 3}
      - {object: O5, pattern: pick-and-place, target: [0.04, 0.02, 0.06], label: yellow 2}
