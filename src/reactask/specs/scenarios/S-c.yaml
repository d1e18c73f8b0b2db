# yaml-language-server: $schema=../schemas/scenario.schema.json
name: S-c
task: stacking
paper: Sec. V.B.1 S-(c), Table II, Fig. 12
description: The person moves O2 off its target while A1 carries O3 onto O1 and O2.
steps:
  - when: {agent: A1, subtask: 3, phase: manipulate}
    actions:
      - wait: 0.1          # A1 has just lifted O3 (N22: out of the way of a hand going to O2)
      - enter
      - move: O2
      - grasp: O2
      - move: [-0.02, 0.20, 0.02]
      - release
      - exit
expect:
  # A1 carries O3 back to where it grasped it, releases it, redoes S2, then S3.
  cut:
    - {agent: A1, subtask: 3, features: [1, 0, 1, 1], cut_phase: 1, next_subtask: 2}
# The rows of Tables II-IV this case gives (reactask tables): the nth switch back to AM of an agent
# (on a subtask); nth < 0 counts from the end.
rows:
  "S-(c)": {agent: A1, subtask: 3}
