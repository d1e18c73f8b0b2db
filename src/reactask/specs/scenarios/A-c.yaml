name: A-c
task: assembly
paper: Sec. V.B.2 A-(c), Table III, Fig. 11
description: >-
  While A2 holds the bar's right end, the person slides the bar off its pose and YR away
  from its place, then leaves: A1 must grasp the bar again before A2 lets go and redoes its push.
steps:
  - when: {agent: A1, subtask: 3, phase: leave}
    actions:
      # long enough for A1 to be clear of the bar in physics too, where it first opens its
      # fingers at rest (about 0.3 s) before it rises
      - wait: 0.8
      - enter
      - move: bar
      - grasp: bar
      # slid 2 cm along its axis, through the arches (lifting it would lift them too, and put
      # YL off its place as well: a different case)
      - move: [0.02, 0.0, 0.01]
      - release
      - move: YR
      - grasp: YR
      - move: [0.10, 0.0, 0.035]
      - release
      - exit
expect:
  cut:
    # A1 is not at the bar, which is off its hold pose: approach (grasp it again).
    - {agent: A1, subtask: 3, features: [1, 1, 1, 0], cut_phase: 1}
    # A2 holds the bar, its earlier push is undone: carry the bar back, release, redo S2.
    - {agent: A2, subtask: 3, features: [1, 0, 1, 1], cut_phase: 1, next_subtask: 2}
# The rows of Tables II-IV this case gives (reactask tables): the nth switch back to AM of an agent
# (on a subtask); nth < 0 counts from the end.
rows:
  "A-(c)-A1": {agent: A1, subtask: 3}
  "A-(c)-A2": {agent: A2, subtask: 3}
