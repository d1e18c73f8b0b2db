# A place and then a fix of the same part at the same target, the fix with no r̄ (tests/
# test_verify.py): once placed, the part is at the fix's target, so Eq. (8) (with N3's
# "pending") never activates the fix. Every phase of S2 is unreachable; the task completes.
name: silent-fix
description: >-
  One arm places a part, then "fixes" it with nothing that keeps the fix pending.
humans:
  H: {start: [0.0, 0.75, 0.25]}
objects:
  P: {position: [-0.2, 0.2, 0.02], handles: {top: [0.0, 0.0, 0.02]}}
robots:
  A1:
    home: [-0.3, -0.1, 0.3]
    subtasks:
      - {object: P, target: [0.0, 0.1, 0.02], label: place P}
      - {object: P, handle: top, pattern: fix, target: [0.0, 0.1, 0.02], label: fix P}
