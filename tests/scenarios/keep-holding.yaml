# Issue 12: the person hands O3 over to A1 and keeps holding it after A1's gripper has closed on
# it. A1 must not pull (a tug): it stands still, gripping ("hand-on-object"), until the person
# lets go, then goes on. The person lets go after 4 s (as S-(e), but not at once).
name: keep-holding
task: stacking
description: The person hands O3 over and keeps holding it for 4 s after A1 has it.
steps:
  - when: {agent: A1, subtask: 3, phase: approach}
    actions:
      - enter
      - move: O3
      - grasp: O3
      - move: [0.06, 0.12, 0.14]
  - when: {sees: {gripper_on: O3}, reaction: 0.3}
    actions:
      - wait: 4.0
      - release
      - exit
