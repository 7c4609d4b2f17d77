# The dynamic snap threshold: the smallest oscillation of the field angle that snaps the beam
# from B3 onto B2, against the drive's frequency. L/h = 20.5, P* = 0.004, the mean angle 130 deg,
# 4.82 deg above the fold of B3 (125.18 deg); light viscous damping (c = 0.1: first-mode damping
# ratio 0.12 on B3 there) so that the resonance shows. Every cell oscillates alpha by A sin(2 pi
# f tau) about 130 deg, its envelope rising over 2 periods, for 20 periods in all; for every
# frequency the amplitude A is scanned (1, 4, 7, 10 deg) and bisected to 0.05 deg where the beam
# starts to snap (a cell snaps when it leaves B3 for another branch within those 20 periods).
# The map marks the quasi-static limit (the distance to the fold, from the statics) and the
# linear resonance of B3 at the mean field (its first natural frequency, from the second
# variation and the mass operator). `hmdyn run scenarios/snap_threshold.yaml` runs it on one
# worker process per core (docs/validation.md: what it found, and the checks).
schema: 1
analysis: sweep
description: smallest field-angle oscillation that snaps B3 onto B2, against the drive frequency
base:
  analysis: dynamics
  beam: {slenderness: 20.5}
  field:
    program:
      - {tau: 0, alpha_deg: 130, pstar: 0.004}
      - {tau: 40, alpha_deg: 130, pstar: 0.004}    # 20 drive periods (swept with the frequency)
    oscillation: {alpha_deg: 1.0, frequency: 0.5, ramp_periods: 2}
  initial: {branch: B3}
  model:
    inertia: full
    damping: {viscous: 0.1, kelvin_voigt: 0.01}
  numerics: {integrator: cvode, accuracy: 1.0e-5, error_estimate: false}
  output: {every: 0.1}                         # (swept with the frequency)
sweep:
  zip:                                   # the drive frequency (cycles per unit tau), 20 periods,
                                         # and at least 16 outputs a period
    field.oscillation.frequency: [0.005, 0.02, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.38, 0.41,
                                  0.44, 0.47, 0.5, 0.53, 0.56, 0.6, 0.7, 0.85, 1.0]
    field.program[1].tau: [4000, 1000, 400, 200, 133.34, 100, 80, 66.67, 57.15, 52.64, 48.79, 45.46,
                           42.56, 40, 37.74, 35.72, 33.34, 28.58, 23.53, 20]
    output.every: [1, 1, 1, 0.62, 0.41, 0.31, 0.25, 0.2, 0.17, 0.16, 0.15, 0.14, 0.13, 0.12, 0.11,
                   0.11, 0.1, 0.08, 0.07, 0.06]
  threshold:                             # per frequency: scan A, then bisect where it snaps
    key: field.oscillation.alpha_deg
    values: [1, 4, 7, 10]
    tol: 0.05
  map:
    x: field.oscillation.frequency
    overlay: snap_threshold
