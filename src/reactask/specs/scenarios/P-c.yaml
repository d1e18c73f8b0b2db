# yaml-language-server: $schema=../schemas/scenario.schema.json
name: P-c
task: packing
paper: Sec. V.B.3 P-(c)-1 and P-(c)-2, Table IV, Fig. 14
description: >-
  The person presses the first segment down in A2's place while A1 places the second one, then
  leaves.
steps:
  - when: {agent: A2, subtask: 1, phase: approach}
    actions:
      - enter
      - move: c1.fix
      - wait: 1.0
  - when: {agent: A1, subtask: 2, phase: manipulate}
    actions:
      - wait: 2.5
      # back toward the body first, low: A2's gripper stands just above the hand (it stopped
      # there, N22), and c2's right end, where A2 goes next, is on the straight way out
      - move: [0.08, 0.20, 0.05]
      - exit
expect:
  cut:
    # A2's first cut-point (the row P-(c)-1-A2, N20): the person holds still at c1, A2 goes back
    # to its fix; Table IV prints [0 1 0 0] -> 3, which is A2's reaction only after h_e.
    - {agent: A2, subtask: 1, features: [1, 1, 0, 0], cut_phase: 1,
       paper: {features: [0, 1, 0, 0], cut_phase: 3}}
    # P-(c)-1: the person presses c1 where A2 would: A1's hold of c1 is done, A1 leaves and
    # goes on with S2. (Table IV prints [0 1 1 0] for A1: in the paper A1 had already let go and
    # the person was not at A1's object; here A1 still holds c1 next to the person's hand.)
    - {agent: A1, subtask: 1, features: [0, 0, 0, 0], cut_phase: 3, next_subtask: 2}
    # A2 comes to press c1 too and stops short of the person's hand (speed and separation
    # monitoring, N22: a protective stop, HM "separation") while A1 works; once the person has
    # gone it goes on to its fix. (Before N22 it came to the hand, h_e held it, and both touching
    # c1 it left to reset, [1 0 0 0] -> 3; Table IV prints [0 1 0 0] -> 3 for P-(c)-1-A2.)
    - {agent: A2, subtask: 1, features: [1, 1, 1, 0], cut_phase: 1}
# The rows of Tables II-IV this case gives (reactask tables): the nth switch back to AM of an agent
# (on a subtask); nth < 0 counts from the end.
rows:
  "P-(c)-1-A1": {agent: A1, subtask: 1}
  # A2's first cut-point on c1 (it goes back to its fix as soon as the person holds still, then
  # stops short of their hand and goes on when they have left: `reactask tables` lists that
  # second switch beside it)
  "P-(c)-1-A2": {agent: A2, subtask: 1}
  # P-(c)-2 is the paper's second event (the person exits while A1 holds c2 at its target and A2
  # is at c1): the last cuts
  "P-(c)-2-A1": {agent: A1, subtask: 2, nth: -1}
  "P-(c)-2-A2": {agent: A2, nth: -1}
