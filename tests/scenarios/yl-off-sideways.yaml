# yaml-language-server: $schema=../../src/reactask/specs/schemas/scenario.schema.json
# Kinematic Monte-Carlo, assembly draw 75 (seed 0): as both arms take the bar to carry it, a
# person lifts YL off the bar and sets it down 12 cm beside it, about level with where A1's push
# leaves it. Eq. (8) chose A1's push again (the block was near the push's target), and a push,
# which presses only along the bar, chattered between approach and manipulate at the block for
# 100 s. A push that cannot bring its object back along its axis is preceded by the placement
# (paper-notes N30).
name: yl-off-sideways
task: assembly
description: Lifts YL off the bar as the arms take it, sets it down beside the bar, and leaves.
motion: minimum_jerk
speed: 1.35
steps:
  - when: {agent: A1, subtask: 5, phase: manipulate}
    actions:
      - enter
      - move: YL
      - grasp: YL
      - move: [-0.038, 0.03, 0.08]
      - move: [-0.043, 0.118, 0.068]
      - move: [-0.043, 0.118, 0.0165]
      - release
      - exit
