# A hand resting on the table where A1 puts O1 down (its target), from the start, and still.
# With the mode trigger a still hand in the cell costs nothing (the paper's point); without
# one (--method no_trigger) the robot drives its block into the hand.
name: still-hand
task: stacking
description: A still hand rests on O1's target until the run ends.
steps:
  - when: {time: 0.0}
    actions:
      - enter
      - move: [-0.08, 0.02, 0.03]
      - wait: 25.0
      - exit
