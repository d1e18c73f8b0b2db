# The ablations of Sec. V.F (reactask ablate), as data: each runs the method ("with") and the
# method without one of its parts ("without ...") on a case, in the same world. What an option
# means: reactask.core.engine.EngineOptions; `matrix` swaps the task's Ω_H for a built-in one.
# Scenarios are shipped names (S-c, P-c, ...) or files in this folder.
collaboration:
  paper: Sec. V.F.1, Fig. 11
  question: Does tracking task progress with the collaboration vectors r̄ matter?
  # P-(c): the person presses c1 for A2 while A1 places c2. Only r̄ says that A2's press, and
  # A1's hold, are still needed once the geometry is met (Fig. 11 makes the same point on the
  # assembly bar).
  scenario: P-c
  variants:
    with: {}
    without: {options: {collaboration: false}}
environmental-features:
  paper: Sec. V.F.2, Fig. 12
  question: Are the four environmental features needed, or do two (Ω_H^1) or three (Ω_H^2) do?
  scenario: S-c
  variants:
    with: {}
    without: {matrix: 1}
    without-f4: {matrix: 2}
mode-trigger:
  paper: Sec. V.F.3, Fig. 13-14
  question: Does the mode trigger h = h_s ∨ h_e balance safety and progress?
  scenario: P-c
  variants:
    with: {}
    # safety only: every robot stops while anybody is in the cell (Fig. 14's "without")
    without: {options: {trigger: presence}}
    # no trigger at all: the robots never stop for a person (Fig. 13's "without")
    with-fig13: {scenario: fig13.yaml}
    # (and without the separation monitoring of paper-notes N22, which would stop them)
    without-trigger: {scenario: fig13.yaml, options: {trigger: none, separation: false}}
