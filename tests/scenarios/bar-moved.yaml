# yaml-language-server: $schema=../../src/reactask/specs/schemas/scenario.schema.json
# Issue 12/13, Monte-Carlo draw 32 of assembly (seed 0), found by `reactask verify assembly`: a
# person moves the bar A1 has just laid down while A1 goes for YL. A1's cut-point (f4 = 1: the
# bar's subtask is active again) gives S2 up with a leave, whose r̄ waits "until A2 has finished
# S1", while A2's start gate waits for A1's S2: blocked for ever. A leave that gives its subtask
# up waits on nobody (paper-notes N23): A1 goes home, lays the bar again, places YL, and the
# task goes on in its order.
name: bar-moved
task: assembly
description: Moves the bar A1 has laid down while A1 goes for YL, and leaves.
motion: minimum_jerk
speed: 1.9
steps:
  - when: {agent: A1, subtask: 2, phase: approach}
    actions:
      - wait: 1.4
      - enter
      - move: bar
      - grasp: bar
      - move: [0.0, 0.01, 0.06]
      - move: [0.0157, 0.2226, 0.06]
      - move: [0.0157, 0.2226, 0.01]
      - release
      - exit
