# yaml-language-server: $schema=../schemas/scenario.schema.json
name: P-a
task: packing
paper: Sec. V.B.3 P-(a)-1 and P-(a)-2, Table IV
description: >-
  The person picks up the second segment and holds it out to A1; once A1 has it, the person
  leaves.
steps:
  - when: {agent: A1, subtask: 2, phase: approach}
    actions:
      - enter
      - move: c2
      - grasp: c2
      - move: [-0.08, 0.20, 0.12]
  - when: {agent: A1, subtask: 2, phase: manipulate}
    actions:
      - release
      - exit
expect:
  cut:
    # P-(a)-1: the person holds c2 out, still: A1 approaches to grasp it.
    - {agent: A1, subtask: 2, features: [1, 1, 0, 0], cut_phase: 1}
    # P-(a)-2: the person leaves once A1 has it: A1 resumes placing c2.
    - {agent: A1, subtask: 2, features: [1, 0, 1, 0], cut_phase: 2}
# The rows of Tables II-IV this case gives (reactask tables): the nth switch back to AM of an agent
# (on a subtask); nth < 0 counts from the end.
rows:
  "P-(a)-1-A1": {agent: A1, subtask: 2, nth: 1}
  "P-(a)-2-A1": {agent: A1, subtask: 2, nth: 2}
