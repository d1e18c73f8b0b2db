# tests/test_hazards.py: the counterpart of hz-midair. The person lifts O2 the same way but
# puts it down on the table (its centre at z = 0.02: the 4 cm block's bottom on the top,
# z = 0) before letting go: no mid-air release.
name: hz-putdown
task: stacking
description: The person lifts O2, puts it down on the table, and only then lets go.
steps:
  - when: {time: 0.5}
    actions:
      - enter
      - move: O2
      - grasp: O2
      - move: [-0.30, 0.35, 0.15]
      - move: [-0.30, 0.35, 0.02]
      - release
      - exit
