# yaml-language-server: $schema=../schemas/scenario.schema.json
name: S-d
task: stacking
paper: Sec. V.B.1 S-(d), Table II
description: >-
  The person adds a yellow brick O5 just as A1 has placed O2 at its target (the blue block O4
  that O5 rests on was added earlier).
steps:
  - when: {time: 0.5}
    actions:
      - enter
      - move: [0.30, 0.30, 0.10]
      - add: O4
      - move: [0.30, 0.26, 0.02]
      - release
      - exit
  - when: {agent: A1, subtask: 2, phase: leave}
    actions:
      - enter
      - move: [0.12, 0.32, 0.10]
      - add: O5
      - move: [0.12, 0.30, 0.02]
      - release
      - exit
expect:
  # A1 leaves O2; O5 is stacked later (S5).
  cut:
    - {agent: A1, subtask: 2, features: [0, 0, 1, 0], cut_phase: 3}
# The rows of Tables II-IV this case gives (reactask tables): the nth switch back to AM of an agent
# (on a subtask); nth < 0 counts from the end.
rows:
  "S-(d)": {agent: A1, subtask: 2}
