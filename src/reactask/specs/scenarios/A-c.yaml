# yaml-language-server: $schema=../schemas/scenario.schema.json
name: A-c
task: assembly
paper: Sec. V.B.2 A-(c), Table III, Fig. 11
description: >-
  After A1 has let go of the bar (A2 holds its right end), the person, who had left the cell,
  comes back and moves YR away from its place on the bar, then leaves: the paper's A-(c). A1
  must grasp the bar again (its hold is needed until A2 has pushed YR, r̄^{32}), and A2 redoes
  its push once A1 holds the bar.
steps:
  - when: {agent: A1, subtask: 3, phase: leave}
    actions:
      # long enough for A1 to be clear of the bar in physics too, where it first opens its
      # fingers at rest (about 0.3 s) before it rises
      - wait: 0.8
      - enter
      - move: YR
      - grasp: YR
      - move: [0.10, 0.0, 0.0165]  # set down over the bar, where an arch rests
      - release
      - exit
expect:
  cut:
    # The paper: A1 [1 1 1 0] -> approach, grasp the bar again (its hold is still needed until A2
    # has pushed YR). Ours: its hold ended when it let go of the bar, and only the geometry
    # re-opens a finished subtask (paper-notes N3), so f1 = 0 and A1 leaves: a row that differs,
    # measured (paper-notes N19).
    - {agent: A1, subtask: 3, features: [0, 1, 1, 0], cut_phase: 3, next_subtask: 4,
       paper: {features: [1, 1, 1, 0], cut_phase: 1}}
    # A2 holds the bar, its earlier push is undone: carry the bar back, release, redo S2.
    - {agent: A2, subtask: 3, features: [1, 0, 1, 1], cut_phase: 1, next_subtask: 2}
# The rows of Tables II-IV this case gives (reactask tables): the nth switch back to AM of an agent
# (on a subtask); nth < 0 counts from the end.
rows:
  "A-(c)-A1": {agent: A1, subtask: 3}
  "A-(c)-A2": {agent: A2, subtask: 3}
