# yaml-language-server: $schema=../schemas/task.schema.json
# Dual-arm packing (Sec. V.A.3, Fig. 5): n = 3, left arm A1, right arm A2, the human H.
# A long elastic object is packed into a compact box segment by segment. It springs back out if
# nobody presses it down, so the arms alternate: one places a segment and holds it until the
# other presses (fixes) it, then moves on.
#
#   A1: S1 pick-and-place c1, S2 pick-and-place c2, S3 fix c2, S4 fix c3
#   A2: S1 fix c1, S2 fix c2, S3 pick-and-place c3, S4 fix c3
#
# The collaboration vectors are those of Sec. V.A.3, as `until` conditions (the paper's reading,
# docs/paper-notes.md N4); c(o) is "touched by an agent other than the robot evaluating it".
name: packing
description: >-
  Dual-arm packing: place a long elastic object into a compact box, alternating pick-and-place
  and fixing so that the object never springs out.
humans:
  H: {start: [0.0, 0.80, 0.25]}
tolerances: {engage: 0.01, target: 0.01, home: 0.01, contact: 0.06}
reaction: {matrix: 3}
workspace:
  table: {center: [0.0, 0.1, -0.02], size: [1.2, 0.8, 0.04]}
  fixtures:
    box: {position: [0.0, 0.08, 0.015], size: [0.34, 0.18, 0.03], color: brown}
# The object goes into the box folded, one segment beside the other (c1 nearest the robots):
# A1 always works at the segments' left ends (x = -0.08) and A2 at their right ends
# (x = +0.08), so that the two arms, mounted side by side, never reach across each other. (Laid
# end to end along one line, with each arm pressing where the other had placed, the arms'
# links met in physics, and with arm-arm collision avoidance the two blocked each other.)
# A fix point is on top of the segment (2 cm above its axis): the closed fingertips press it
# down from above. c1 and c2 wait on A1's side, c3 on A2's side.
# "Never reach across" is written as a zone per arm (robots.*.zone): each side of the table beyond
# the box belongs to its arm, and the other arm is never sent into it or through it, whatever a
# person or a redo does to the order (paper-notes N22).
objects:
  c1: {position: [-0.34, 0.24, 0.01], size: [0.24, 0.02, 0.02], color: red, shape: cable,
       handles: {grip: [-0.08, 0.0, 0.0], fix: [0.08, 0.0, 0.02]}}
  c2: {position: [-0.34, 0.36, 0.01], size: [0.24, 0.02, 0.02], color: red, shape: cable,
       handles: {grip: [-0.08, 0.0, 0.0], fix1: [0.08, 0.0, 0.02], fix2: [-0.08, 0.0, 0.02]}}
  c3: {position: [0.34, 0.30, 0.01], size: [0.24, 0.02, 0.02], color: red, shape: cable,
       handles: {grip: [0.08, 0.0, 0.0], fix: [-0.08, 0.0, 0.02], end: [0.08, 0.0, 0.02]}}
robots:
  A1:
    base: [-0.40, -0.30, 0.0]
    home: [-0.25, -0.12, 0.30]
    speed: 0.3
    zone: {min: [-1.0, -1.0, -0.1], max: [-0.18, 1.0, 1.5]}
    subtasks:
      - object: c1
        handle: grip
        pattern: pick-and-place
        target: [0.0, 0.02, 0.01]
        label: place c1
        manipulate: {until: "c(A2, 1)"}
      - object: c2
        handle: grip
        pattern: pick-and-place
        target: [0.0, 0.08, 0.01]
        label: place c2
        manipulate: {until: "far(A2, A2.1) and c(A2, 2)"}
      - object: c2
        handle: fix2
        pattern: fix
        target: [0.0, 0.08, 0.01]
        label: fix c2
        manipulate: {until: "far(A2, A2.2) and c(A2, 3) and at_target(A2.3)"}
      - object: c3
        handle: fix
        pattern: fix
        target: [0.0, 0.14, 0.01]
        label: fix c3
        manipulate: {until: "far(A2, A2.3) and c(A2, 4) and at_target(A2.4)"}
  A2:
    base: [0.40, -0.30, 0.0]
    home: [0.25, -0.12, 0.30]
    speed: 0.3
    zone: {min: [0.18, -1.0, -0.1], max: [1.0, 1.0, 1.5]}
    start: {until: "at_target(A1.1) and c(A1, 1)"}
    subtasks:
      - object: c1
        handle: fix
        pattern: fix
        target: [0.0, 0.02, 0.01]
        label: fix c1
        manipulate: {until: "far(A1, A1.1) and c(A1, 2) and at_target(A1.2)"}
      - object: c2
        handle: fix1
        pattern: fix
        target: [0.0, 0.08, 0.01]
        label: fix c2
        manipulate: {until: "far(A1, A1.2) and c(A1, 3) and at_target(A1.3)"}
      - object: c3
        handle: grip
        pattern: pick-and-place
        target: [0.0, 0.14, 0.01]
        label: place c3
        manipulate: {until: "far(A1, A1.3) and c(A1, 4)"}
      - object: c3
        handle: end
        pattern: fix
        target: [0.0, 0.14, 0.01]
        label: fix c3
        manipulate: {until: "at_home(A1.4)"}
