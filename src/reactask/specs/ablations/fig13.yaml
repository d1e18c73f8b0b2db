# yaml-language-server: $schema=../schemas/scenario.schema.json
name: fig13
task: packing
paper: Sec. V.F.3, Fig. 13
description: >-
  The person replaces A1 to put c2 in the box: they walk in while A1 goes for c2, take it from
  where A1 is reaching, lay it at its target, press it for A2, and leave.
steps:
  - when: {agent: A1, subtask: 2, phase: approach}
    actions:
      - wait: 1.0          # A1 is near c2 when the hand gets there
      - enter
      - move: c2.grip
      - grasp: c2
      - move: A1.2.target
      - release
      - wait: 1.0
      - exit
