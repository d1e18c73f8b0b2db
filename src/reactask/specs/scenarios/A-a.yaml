# yaml-language-server: $schema=../schemas/scenario.schema.json
name: A-a
task: assembly
paper: Sec. V.B.2 A-(a), Table III
description: >-
  The person takes the bar over from A1 while A1 holds it, then lets it go and leaves.
steps:
  - when: {agent: A1, subtask: 3, phase: manipulate}
    actions:
      - wait: 0.5
      - enter
      - move: bar.left
      - grasp: bar
      - wait: 2.0
  - when: {agent: A1, subtask: 3, phase: leave}
    actions:
      - wait: 1.5
      - release
      - exit
expect:
  # Both hold the bar and the hold is still needed: the person has priority, A1 lets go.
  cut:
    - {agent: A1, subtask: 3, features: [1, 0, 0, 0], cut_phase: 3}
# The rows of Tables II-IV this case gives (reactask tables): the nth switch back to AM of an agent
# (on a subtask); nth < 0 counts from the end.
rows:
  "A-(a)-A1": {agent: A1, subtask: 3}
