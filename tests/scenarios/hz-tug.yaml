# tests/test_hazards.py: a tug. The person waits beside O2; once A1 carries it (subtask 2,
# manipulate) they catch it up (1.2 m/s; the arm moves at 0.3 m/s), grasp it and pull it away
# to the table's far corner, put it down there and leave. A robot that never stops for a
# person (--method no_trigger) keeps carrying O2 while the hand holds it: a tug.
name: hz-tug
task: stacking
description: >-
  The person grasps O2 while A1 carries it and pulls it away to the table's far corner.
steps:
  - when: {time: 0.5}
    actions:
      - enter
      - move: [-0.12, 0.32, 0.04]
  - when: {agent: A1, subtask: 2, phase: manipulate}
    actions:
      - {move: O2, speed: 1.2}
      - grasp: O2
      - move: [-0.35, 0.40, 0.02]
      - release
      - exit
