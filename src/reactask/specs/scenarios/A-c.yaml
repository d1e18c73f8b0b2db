name: A-c
task: assembly
paper: Sec. V.B.2 A-(c), Table III, Fig. 11
description: >-
  While A2 holds the bar's right end, the person lifts the bar off its pose and slides YR away
  from its place, then leaves: A1 must grasp the bar again before A2 lets go and redoes its push.
steps:
  - when: {agent: A1, subtask: 3, phase: leave}
    actions:
      - wait: 0.3
      - enter
      - move: bar
      - grasp: bar
      - move: [0.0, 0.0, 0.035]
      - release
      - move: YR
      - grasp: YR
      - move: [0.10, 0.0, 0.035]
      - release
      - exit
expect:
  cut:
    # A1 is not at the bar, which is off its hold pose: approach (grasp it again).
    - {agent: A1, subtask: 3, features: [1, 1, 1, 0], cut_phase: 1}
    # A2 holds the bar, its earlier push is undone: carry the bar back, release, redo S2.
    - {agent: A2, subtask: 3, features: [1, 0, 1, 1], cut_phase: 1, next_subtask: 2}
