# A quick sweep in the shape of snap_locus.yaml: six cells in seconds (docs/sweeps.md). Three
# field strengths P* (given once for the whole program: field.pstar) times two ramps of the
# field angle, 128 -> 122 deg through the fold of B3 (125.18 deg at P* = 0.004) in 40 or in
# 160 tau, then a 20-tau hold; accuracy 1e-3. The 4x slower ramp snaps about 2.4x closer to
# the static fold.
schema: 1
analysis: sweep
description: a quick sweep, six cells in seconds, in the shape of snap_locus
base:
  analysis: dynamics
  beam: {slenderness: 20.5}
  field:
    pstar: 0.004
    program:
      - {tau: 0, alpha_deg: 128}
      - {tau: 40, alpha_deg: 122}
      - {tau: 60, alpha_deg: 122}
  initial: {branch: B3}
  numerics: {accuracy: 1.0e-3}
sweep:
  grid:
    field.pstar: [0.0039, 0.004, 0.0041]
  zip:                                  # the ramp's duration and the hold after it
    field.program[1].tau: [40, 160]
    field.program[2].tau: [60, 180]
  map:
    x: field.pstar
    lines: field.program[1].tau
    value: [snap_alpha_deg, lag_deg]
    legend: "ramp 128 -> 122 deg in {value:g} tau"
    overlay: fold_locus
