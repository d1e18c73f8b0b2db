# Issue 12: a still hand beside a block A1 carries in mid-air. The hand comes to O3 as A1 lifts
# it and rests there without taking it: the cut-point sees a hand at the object (f3 = 0) and
# Ω_H^3 chooses leave. The paper's method opens the gripper there and O3 falls; the method
# holds O3 (reason "unsupported") until the hand has gone, then places it (paper-notes N22).
name: still-beside
task: stacking
description: A still hand rests beside O3 while A1 carries it, then leaves.
steps:
  - when: {agent: A1, subtask: 3, phase: manipulate}
    actions:
      - wait: 0.6
      - enter
      - move: O3
      - wait: 3.0
      - exit
