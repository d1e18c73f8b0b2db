# yaml-language-server: $schema=../schemas/scenario.schema.json
name: S-g
task: stacking
paper: Sec. V.B.1 S-(g), Table II
description: >-
  The person adds O4 and O5, then holds O5 in place while A1 sets it down at its target.
steps:
  - when: {time: 0.5}
    actions:
      - enter
      - move: [0.30, 0.30, 0.10]
      - add: O4
      - move: [0.30, 0.26, 0.02]
      - release
      - move: [0.12, 0.32, 0.10]
      - add: O5
      - move: [0.12, 0.30, 0.02]
      - release
      - exit
  - when: {agent: A1, subtask: 5, phase: leave}
    actions:
      - enter
      - move: O5
      - wait: 2.0
      - exit
expect:
  # A1 at O5, O5 at its target, the person holding it: A1 resumes leaving.
  cut:
    - {agent: A1, subtask: 5, features: [0, 0, 0, 0], cut_phase: 3}
# The rows of Tables II-IV this case gives (reactask tables): the nth switch back to AM of an agent
# (on a subtask); nth < 0 counts from the end.
rows:
  "S-(g)": {agent: A1, subtask: 5}
