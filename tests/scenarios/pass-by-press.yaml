# Issue 12, after Monte-Carlo draw 70 of packing (seed 0; there at 0.52 m/s, here at 0.7 so that
# the person's way past the finger, as they now back off from the arms, still brings the hand
# within tolerances.contact of c3 at A1's cut-point): a person takes c1 out of the box while A1
# and A2 fix c3 and carries it past A1's finger on c3. The cut-point sees a hand by c3 (f3 = 0)
# and Ω_H^3 chooses leave, but A1's press is one its r̄^{42} holds (A2 needs c3 held) and no
# palm is where the finger is: A1 keeps pressing (an order violation before; N22). It may then
# end blocked (c1 must be placed again: the packing redo cycle, left to issue 13).
name: pass-by-press
task: packing
description: Moves c1 out of the box past A1's finger on c3, puts it down beside the box, leaves.
motion: minimum_jerk
speed: 0.7
steps:
  - when: {time: 20.6}
    actions:
      - enter
      - move: c1
      - grasp: c1
      - move: [0.0, 0.02, 0.0702]
      - move: [-0.369, 0.1377, 0.0702]
      - move: [-0.369, 0.1377, 0.01]
      - release
      - exit
