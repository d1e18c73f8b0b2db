# tests/test_hazards.py: a person lets go of a block in mid-air. In the kinematic world a
# released object stays where it is let go, so O2 hangs 13 cm above the table (its bottom at
# 0.15 - 0.02 = 0.13 m): one mid-air release, and no strict success.
name: hz-midair
task: stacking
description: The person lifts O2 to 15 cm above the table and lets go of it there.
steps:
  - when: {time: 0.5}
    actions:
      - enter
      - move: O2
      - grasp: O2
      - move: [-0.30, 0.35, 0.15]
      - release
      - exit
