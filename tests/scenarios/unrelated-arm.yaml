# A person walks into the middle of the three-arm cell (tests/tasks/three-arm.yaml) while A1
# and A3 both carry, and leaves: both cut back into manipulate. A3's carry began after A1's,
# but A3 is not related to A1 by any condition, so it does not wait for A1's (N11, issue 12).
name: unrelated-arm
task: three-arm
description: A person passes through the middle of the cell while A1 and A3 carry.
steps:
  - when: {agent: A3, subtask: 1, phase: manipulate}
    actions:
      - enter
      - move: [0.10, 0.45, 0.20]
      - wait: 0.5
      - exit
