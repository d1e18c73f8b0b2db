# yaml-language-server: $schema=../schemas/scenario.schema.json
name: A-b
task: assembly
paper: Sec. V.B.2 A-(b), Table III
description: >-
  The person pushes YL to its place on the bar (A1's S4) just as A1 lets go of its hold.
steps:
  - when: {agent: A1, subtask: 3, phase: leave}
    actions:
      - enter
      - move: YL.push
      - grasp: YL
      - move: A1.4.target
      - release
      - move: [-0.05, 0.25, 0.20]
      - wait: 2.0
      - exit
expect:
  # A1 leaves S3, skips S4 (done by the person) and goes on with S5.
  cut:
    - {agent: A1, subtask: 3, features: [0, 0, 1, 0], cut_phase: 3}
# The rows of Tables II-IV this case gives (reactask tables): the nth switch back to AM of an agent
# (on a subtask); nth < 0 counts from the end.
rows:
  "A-(b)-A1": {agent: A1, subtask: 3}
