# yaml-language-server: $schema=../schemas/task.schema.json
# Dual-arm assembly (Sec. V.A.2, Fig. 4): n = 3, left arm A1, right arm A2, the human H.
# Two yellow blocks go on the table so that their purple patterns face each other, threaded on a
# green bar; the blocks are pushed tight against each other along the bar; then both arms carry
# the bar, with the blocks on it, to a frame. The blocks are arches (a tunnel along x, open at the
# bottom), so "threading" is done the way a real cell can: the bar is laid down first and each
# block is set down over it; lifting the bar lifts the blocks.
#
#   A1: S1 pick-and-place bar (lay it down), S2 pick-and-place YL over it, S3 hold bar,
#       S4 push YL, S5 pick-and-place bar (with A2)
#   A2: S1 pick-and-place YR, S2 push YR, S3 pick-and-place bar (with A1)
#
# The collaboration vectors are those of Sec. V.A.2, written as the condition under which the
# phase may end (`until`), which is how the paper prints them (docs/paper-notes.md, N4):
#   (A1's S1/S2 are the paper's S2/S1 here: docs/paper-notes.md N13)
#   r̄_1^2 = [0 0 1(o_2^1 at target) ∧ 1(A2 home)]    -> S2 leave until A2 finished S1
#   r̄_1^3 = [0 c(o_2^3) 0]                           -> hold until someone has the bar's right end
#                                                       (and YR is pushed: see S3 below)
#   r̄_1^5 = [c(o_2^3) 0 0]                           -> approach until A2 has the bar's right end
#   r̄_2^0 = [0 0 1(o_1^2 at target) ∧ 1(A1 home)]    -> start once A1's block is on the bar
#                                                       (or while A1 holds the bar: see start)
#   r̄_2^1 = [0 0 1(A1 at o_1^3) ∧ 1(o_1^3 at target)]-> S1 leave until A1 holds the bar
#   r̄_2^3 = [c(o_1^5) 0 0]                           -> approach until A1 has the bar's left end
# The blocks' targets are given in the bar's frame, so they stay met when the bar moves: placed
# where the bar lies (within its own tolerance), not where it was meant to lie, and the push
# along the bar has no sideways error left that it could not correct (issue 12).
# The arches are 3.3 cm tall, so that the roof is 1 mm over the bar when they stand on the
# table and rests on it when the bar is lifted: their place relative to the bar is the same.
name: assembly
description: >-
  Dual-arm assembly: place two yellow blocks, thread a green bar through them, push them
  together along the bar, then carry the bar with both arms to a frame.
humans:
  H: {start: [0.0, 0.80, 0.25]}
tolerances: {engage: 0.01, target: 0.01, home: 0.01, contact: 0.06}
reaction: {matrix: 3}
workspace:
  table: {center: [0.0, 0.1, -0.02], size: [1.2, 0.8, 0.04]}
  # The frame is two rests under the bar's ends: a rail under the whole bar would carry the
  # arches by their walls instead of the bar by their roofs.
  fixtures:
    frame_left: {position: [-0.205, 0.30, 0.14], size: [0.025, 0.04, 0.02], color: gray}
    frame_right: {position: [0.205, 0.30, 0.14], size: [0.025, 0.04, 0.02], color: gray}
objects:
  YL: {position: [-0.30, 0.18, 0.0165], size: [0.04, 0.06, 0.033], color: yellow, shape: arch,
       handles: {push: [-0.038, 0.0, 0.0125]}}
  YR: {position: [0.30, 0.18, 0.0165], size: [0.04, 0.06, 0.033], color: yellow, shape: arch,
       handles: {push: [0.038, 0.0, 0.0125]}}
  bar:
    position: [0.0, 0.16, 0.01]
    size: [0.44, 0.02, 0.02]
    color: green
    handles: {hold: [-0.20, 0.0, 0.0], left: [-0.16, 0.0, 0.0], right: [0.16, 0.0, 0.0]}
robots:
  A1:
    base: [-0.40, -0.30, 0.0]
    home: [-0.25, -0.12, 0.30]
    speed: 0.3
    subtasks:
      - object: bar
        handle: left
        pattern: pick-and-place
        target: [0.0, 0.0, 0.01]
        label: lay bar
      - object: YL
        pattern: pick-and-place
        relative_to: bar
        target: [-0.10, 0.0, 0.0065]
        label: place YL on the bar
        leave: {until: "at_target(A2.1) and at_home(A2.1)"}
      - object: bar
        handle: hold
        pattern: hold
        target: [0.0, 0.0, 0.01]
        label: hold bar
        # The paper's r̄_1^3 is c(o_2^3); "and at_target(A2.2)" keeps the hold while A2 redoes
        # a push that a person undid (A-(c), Fig. 11): A2 is still at the bar's end then.
        manipulate: {until: "at_target(A2.2) and c(A2, 3)"}
      - {object: YL, handle: push, pattern: push, relative_to: bar, target: [-0.03, 0.0, 0.0065],
         label: push YL}
      - object: bar
        handle: left
        pattern: pick-and-place
        target: [0.0, 0.30, 0.16]
        label: bar to frame
        approach: {until: "c(A2, 3)"}
  A2:
    base: [0.40, -0.30, 0.0]
    home: [0.25, -0.12, 0.30]
    speed: 0.3
    # The paper's r̄_2^0 is "A1's block on the bar and A1 home". "or A1 holds the bar" also
    # lets A2 place YR again while A1 holds the bar for A2's push (a person lifted YR off): as
    # printed, that placement waited for A1 at home and A1's hold for the push, a cycle
    # `reactask verify` finds (paper-notes N30). A1 is near the hold only from S3 on, which
    # waits for A2's S1, so the nominal run is the paper's.
    start: {until: "(at_target(A1.2) and at_home(A1.2)) or near(A1, bar.hold)"}
    subtasks:
      - object: YR
        pattern: pick-and-place
        relative_to: bar
        target: [0.10, 0.0, 0.0065]
        label: place YR
        leave: {until: "near(A1, A1.3) and at_target(A1.3)"}
      - {object: YR, handle: push, pattern: push, relative_to: bar, target: [0.03, 0.0, 0.0065],
         label: push YR}
      - object: bar
        handle: right
        pattern: pick-and-place
        target: [0.0, 0.30, 0.16]
        label: bar to frame
        approach: {until: "c(A1, 5)"}
