# yaml-language-server: $schema=../schemas/scenario.schema.json
name: S-f
task: stacking
paper: Sec. V.B.1 S-(f)-1 and S-(f)-2, Table II, Fig. 6
description: >-
  The person adds O4, later takes it over from A1 while A1 carries it (grasps it, and after a
  moment pulls it toward its target: A1 yields), and places it at its target at once.
steps:
  - when: {time: 0.5}
    actions:
      - enter
      - move: [0.30, 0.30, 0.10]
      - add: O4
      - move: [0.30, 0.26, 0.02]
      - release
      - exit
  - when: {agent: A1, subtask: 4, phase: manipulate}
    actions:
      - enter
      - move: O4
      - grasp: O4
      - wait: 2.0
      # (paper-notes N22: A1 opens when the person pulls, not when it sees a still hand by O4)
      - move: A1.4.target
      - release
      - wait: 2.0
      - exit
expect:
  cut:
    # S-(f)-1: both hold O4: the person has priority, A1 opens its gripper and leaves.
    - {agent: A1, subtask: 4, features: [1, 0, 0, 0], cut_phase: 3}
    # S-(f)-2: the person has placed O4 and still touches it: A1 resumes leaving.
    - {agent: A1, subtask: 4, features: [0, 1, 0, 0], cut_phase: 3}
# The rows of Tables II-IV this case gives (reactask tables): the nth switch back to AM of an agent
# (on a subtask); nth < 0 counts from the end.
rows:
  "S-(f)-1": {agent: A1, subtask: 4, nth: 1}
  "S-(f)-2": {agent: A1, subtask: 4, nth: 2}
