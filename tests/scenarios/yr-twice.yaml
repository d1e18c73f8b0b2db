# yaml-language-server: $schema=../../src/reactask/specs/schemas/scenario.schema.json
# Found by `reactask verify assembly --interventions 2`: a person undoes A2's push of YR while
# A1 holds the bar, and, once A2 has pushed it again (the stall's redo for A1's hold), undoes it
# a second time. The redo had been asked for once per wait, so the second time nothing was
# asked: A1 held the bar for ever, A2 waited at the bar's end (blocked). A redo is asked again
# when its object has been moved off its target since (paper-notes N23).
name: yr-twice
task: assembly
description: Undoes A2's push of YR twice while A1 holds the bar, leaving between.
steps:
  - when: {agent: A2, subtask: 3, phase: approach}
    actions: [{wait: 0.5}, enter, {move: YR}, {grasp: YR}, {move: [0.10, 0.0, 0.0165]}, release,
              exit]
  - when: {agent: A2, subtask: 2, phase: manipulate}
    actions: [{wait: 0.0}]
  - when: {agent: A2, subtask: 3, phase: approach}
    actions: [{wait: 0.5}, enter, {move: YR}, {grasp: YR}, {move: [0.10, 0.0, 0.0165]}, release,
              exit]
