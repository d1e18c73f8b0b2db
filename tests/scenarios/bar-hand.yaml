# Issue 12: the person takes hold of the bar 7 cm left of its centre (no handle there; the left
# handle is 9 cm further out) while A1 holds it. f3 measured to the bar's box sees the hand;
# measured to its centre and handles, as before, it did not.
name: bar-hand
task: assembly
description: The person takes the bar 7 cm from its centre while A1 holds it, then leaves.
steps:
  - when: {agent: A1, subtask: 3, phase: manipulate}
    actions:
      - wait: 0.5
      - enter
      - move: [-0.07, 0.035, 0.02]
      - grasp: bar
      - wait: 2.0
  - when: {agent: A1, subtask: 3, phase: leave}
    actions:
      - wait: 1.5
      - release
      - exit
