# Two arms whose start gates wait on each other (tests/test_verify.py): A1 starts only once A2's
# block is in place, A2 only once A1's is. Neither ever starts: a deadlock at the initial state,
# which the engine reports `blocked` (a start-gate wait refers to no finished subtask to redo).
name: gate-cycle
description: >-
  Two arms, each waiting at its start gate for the other's first subtask: a deadlock.
humans:
  H: {start: [0.0, 0.75, 0.25]}
objects:
  B: {position: [-0.2, 0.2, 0.02]}
  C: {position: [0.2, 0.2, 0.02]}
robots:
  A1:
    home: [-0.3, -0.1, 0.3]
    start: {until: "at_target(A2.1)"}
    subtasks:
      - {object: B, target: [-0.1, 0.0, 0.02], label: place B}
  A2:
    home: [0.3, -0.1, 0.3]
    start: {until: "at_target(A1.1)"}
    subtasks:
      - {object: C, target: [0.1, 0.0, 0.02], label: place C}
