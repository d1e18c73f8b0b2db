# yaml-language-server: $schema=../../src/reactask/specs/schemas/scenario.schema.json
# Kinematic Monte-Carlo, assembly draw 4 (seed 0): while A1 holds the bar for A2's push and A2
# goes for the bar's end, a person lifts YR off the bar and sets it down 19 cm beside it. A push
# cannot bring it back (N26): A2 places YR again first. With the start gate as the paper prints
# it ("A1's block on the bar and A1 home") that placement waited for A1, which held the bar for
# A2's push: blocked. The shipped gate also opens while A1 holds the bar (paper-notes N30).
name: yr-off-held
task: assembly
description: Lifts YR off the bar while A1 holds the bar, sets it down beside it, and leaves.
motion: minimum_jerk
speed: 0.52
steps:
  - when: {agent: A2, subtask: 3, phase: approach}
    actions:
      - {wait: 0.3}
      - enter
      - move: YR
      - grasp: YR
      - move: [0.04, 0.0, 0.07]
      - move: [0.11, 0.19, 0.07]
      - move: [0.11, 0.19, 0.0165]
      - release
      - exit
