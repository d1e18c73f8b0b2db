# yaml-language-server: $schema=../schemas/scenario.schema.json
name: S-a
task: stacking
paper: Sec. V.B.1 S-(a), Table II
description: The person picks O1 while A1 approaches it and places it at its target.
steps:
  - when: {agent: A1, subtask: 1, phase: approach}
    actions:
      - enter
      - move: O1
      - grasp: O1
      - move: A1.1.target
      - release
      - exit
expect:
  # A1 leaves O1 (already done by the person) and goes on with S2.
  cut:
    - {agent: A1, subtask: 1, features: [0, 1, 1, 0], cut_phase: 3, next_subtask: 2}
# The rows of Tables II-IV this case gives (reactask tables): the nth switch back to AM of an agent
# (on a subtask); nth < 0 counts from the end.
rows:
  "S-(a)": {agent: A1, subtask: 1}
