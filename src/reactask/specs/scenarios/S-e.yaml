# yaml-language-server: $schema=../schemas/scenario.schema.json
name: S-e
task: stacking
paper: Sec. V.B.1 S-(e)-1 and S-(e)-2, Table II
description: The person hands O3 over to A1, holds still until A1 has it, then leaves.
steps:
  - when: {agent: A1, subtask: 3, phase: approach}
    actions:
      - enter
      - move: O3
      - grasp: O3
      - move: [0.06, 0.12, 0.14]
  - when: {agent: A1, subtask: 3, phase: manipulate}
    actions:
      - release
      - exit
expect:
  cut:
    # S-(e)-1: the person holds O3 out, still: A1 approaches it in the hand.
    - {agent: A1, subtask: 3, features: [1, 1, 0, 0], cut_phase: 1}
    # S-(e)-2: the person leaves once A1 has it: A1 resumes manipulating O3.
    - {agent: A1, subtask: 3, features: [1, 0, 1, 0], cut_phase: 2}
# The rows of Tables II-IV this case gives (reactask tables): the nth switch back to AM of an agent
# (on a subtask); nth < 0 counts from the end.
rows:
  "S-(e)-1": {agent: A1, subtask: 3, nth: 1}
  "S-(e)-2": {agent: A1, subtask: 3, nth: 2}
