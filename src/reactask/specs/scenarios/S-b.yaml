# yaml-language-server: $schema=../schemas/scenario.schema.json
name: S-b
task: stacking
paper: Sec. V.B.1 S-(b), Table II
description: The person adds a new blue block O4 while A1 holds O2.
steps:
  - when: {agent: A1, subtask: 2, phase: manipulate}
    actions:
      - enter
      - move: [0.30, 0.30, 0.10]
      - add: O4
      - move: [0.30, 0.26, 0.02]
      - release
      - exit
expect:
  # A1 resumes manipulating O2; O4 extends its sequence (S4).
  cut:
    - {agent: A1, subtask: 2, features: [1, 0, 1, 0], cut_phase: 2}
# The rows of Tables II-IV this case gives (reactask tables): the nth switch back to AM of an agent
# (on a subtask); nth < 0 counts from the end.
rows:
  "S-(b)": {agent: A1, subtask: 2}
