# Three arms, written from the docs (issue 12, item 7): A1 and A2 build a stack together (A2
# puts its brick on A1's block only once A1's block is in place and A1 has gone), A3 sorts two
# blocks of its own at the far end of the table and reads no condition of the others. Cut-points
# are ordered among A1 and A2 only (paper-notes N11): A3 never waits for their phases.
name: three-arm
description: >-
  Two arms stacking together and a third, unrelated arm sorting its own blocks.
humans:
  H: {start: [0.0, 0.85, 0.25]}
tolerances: {engage: 0.01, target: 0.01, home: 0.01, contact: 0.06}
reaction: {matrix: 3}
workspace:
  table: {center: [0.0, 0.1, -0.02], size: [1.8, 0.8, 0.04]}
objects:
  O1: {position: [-0.62, 0.10, 0.02], size: [0.04, 0.04, 0.04], color: blue}
  O2: {position: [-0.20, 0.22, 0.02], size: [0.08, 0.04, 0.04], color: yellow}
  O3: {position: [0.52, 0.26, 0.02], size: [0.04, 0.04, 0.04], color: blue}
  O4: {position: [0.72, 0.26, 0.02], size: [0.04, 0.04, 0.04], color: green}
robots:
  A1:
    base: [-0.55, -0.30, 0.0]
    home: [-0.55, -0.12, 0.30]
    speed: 0.3
    subtasks:
      - {object: O1, pattern: pick-and-place, target: [-0.30, 0.30, 0.02], label: block}
  A2:
    base: [-0.15, -0.30, 0.0]
    home: [-0.15, -0.12, 0.30]
    speed: 0.3
    subtasks:
      - object: O2
        pattern: pick-and-place
        target: [-0.30, 0.30, 0.06]
        label: brick on block
        approach: {until: "at_target(A1.1) and far(A1, A1.1)"}
  A3:
    base: [0.60, -0.30, 0.0]
    home: [0.60, -0.12, 0.30]
    speed: 0.3
    subtasks:
      - {object: O3, pattern: pick-and-place, target: [0.52, 0.02, 0.02], label: sort 1}
      - {object: O4, pattern: pick-and-place, target: [0.72, 0.02, 0.02], label: sort 2}
