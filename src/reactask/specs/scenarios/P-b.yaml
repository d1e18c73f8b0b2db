# yaml-language-server: $schema=../schemas/scenario.schema.json
name: P-b
task: packing
paper: Sec. V.B.3 P-(b), Table IV
description: >-
  The person takes hold of the second segment while A1 carries it to the box, puts it in
  place and leaves.
steps:
  - when: {agent: A1, subtask: 2, phase: manipulate}
    actions:
      - wait: 0.3
      - enter
      - move: c2
      - grasp: c2
      - wait: 2.0
  - when: {agent: A1, subtask: 2, phase: leave}
    actions:
      - wait: 0.5
      - move: A1.2.target
      - release
      - exit
expect:
  # Both hold c2, which is not in the box yet: A1 opens its gripper and leaves.
  cut:
    - {agent: A1, subtask: 2, features: [1, 0, 0, 0], cut_phase: 3}
# The rows of Tables II-IV this case gives (reactask tables): the nth switch back to AM of an agent
# (on a subtask); nth < 0 counts from the end.
rows:
  "P-(b)-A1": {agent: A1, subtask: 2}
