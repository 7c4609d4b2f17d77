# The dynamic snap locus: where the beam really snaps from B3 to B2 when the field turns at a
# finite rate, against the static first fold (Fig. 8). L/h = 20.5; 14 field strengths P* over
# 0.0025-0.009 (between the first and second pitchfork at 180 deg, so B3 exists there) times
# three ramps: the field turns from 180 to 40 deg in 250, 1000 or 4000 tau, then holds for
# 150 tau. The slower the ramp, the closer the snap comes to the static fold.
# 42 cells; `hmdyn run scenarios/snap_locus.yaml` runs them on one worker process per core.
schema: 1
analysis: sweep
description: dynamic snap angle against P* for three ramp rates, over the static fold locus
base:
  analysis: dynamics
  beam: {slenderness: 20.5}
  field:
    program:
      - {tau: 0, alpha_deg: 180, pstar: 0.004}
      - {tau: 500, alpha_deg: 40, pstar: 0.004}     # the ramp (its duration is swept below)
      - {tau: 650, alpha_deg: 40, pstar: 0.004}     # 150 tau of ringdown on B2
  initial: {branch: B3}
  model:
    inertia: full
    damping: {viscous: 0.3, kelvin_voigt: 0.01}
  numerics: {integrator: cvode, accuracy: 1.0e-6}
  output: {every: 1.0}
sweep:
  grid:
    field.program[*].pstar: {from: 0.0025, to: 0.009, num: 14}
  zip:                                   # the ramp's duration and the hold after it
    field.program[1].tau: [250, 1000, 4000]
    field.program[2].tau: [400, 1150, 4150]
  map:
    x: field.program[*].pstar
    lines: field.program[1].tau
    value: [snap_alpha_deg, lag_deg]
    legend: "ramp 180 -> 40 deg in {value:g} tau"
    overlay: fold_locus
