# yaml-language-server: $schema=../../src/reactask/specs/schemas/scenario.schema.json
# Issue 12, Monte-Carlo draw 10 of assembly in MuJoCo (seed 0): a person holds YR out for A2,
# which is still at its start gate (it waits for A1's S2), and, nobody coming, puts YR on the bar
# themselves while A1 places YL. A2's start gate opens for the tick A1 passes its home; A2's
# first subtask is done, so it chooses S2, whose gate (S1's leave, "until A1 holds the bar") holds
# — and the next tick its start gate held again (A1 had left home): blocked for ever. A gate that
# has opened stays open (paper-notes N24).
name: yr-before-start
task: assembly
description: Puts YR on the bar for A2 before A2 has started, and leaves.
motion: minimum_jerk
speed: 1.2
steps:
  - when: {agent: A1, subtask: 2, phase: manipulate}
    actions:
      - enter
      - move: YR
      - grasp: YR
      - move: A2.1.target
      - release
      - exit
