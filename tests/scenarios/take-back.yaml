# Issue 12, Monte-Carlo draw 31 of stacking (seed 0): a person takes O2 out of A1's gripper as
# it carries it, holds it, then means to put it at its target, where A1's gripper still is. A1
# comes back for O2 (its subtask is not done) and reaches it in the still hand: the hand-over
# exception covers the hand and the arm right behind it (HANDOVER_ARM), so the gripper may close
# on O2 at the contact speed; the person, seeing it closed around O2, lets go ("handed back").
# Before: the person waited 8 s, then walked into the still gripper (an unsafe contact).
# The draw held O2 1.48 s; since a still hand is seen still within trigger.settle (paper-notes
# N28), A1 leaves during so long a hold and the person puts O2 down themselves: 0.8 s here.
name: take-back
task: stacking
description: Takes O2 from A1 as it carries it, holds it, and gives it back when A1 comes for it.
motion: minimum_jerk
speed: 0.67
steps:
  - when: {sees: {carrying: O2}, reaction: 0.43}
    actions:
      - enter
      - move: O2
      - grasp: O2
      - wait: 0.8
  - actions:
      - move: A1.2.target
      - release
      - wait: 0.23
      - exit
