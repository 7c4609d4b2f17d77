# The loop of magnetization_loop.yaml formed in time: the straight beam at rest, a transverse
# field (alpha = 90 deg) raised from 0 to P* = 0.06 over 200 tau and held for 100. The beam
# follows the branch from rest, R, into the loop without a snap; the GIF draws the
# magnetization along the beam (it ends aligned with the field everywhere but near the ends).
# N is set by hand: the accuracy presets (numerics.accuracy) were measured on the uniform beam.
schema: 1
analysis: dynamics
description: a 360 deg turning magnetization curls into a loop as a transverse field grows
beam:
  slenderness: 20.5
  magnetization:
    - {to: 1.0, magnitude: 1, angle_deg: [0, 360]}
field:
  program:
    - {tau: 0, alpha_deg: 90, pstar: 0}
    - {tau: 200, alpha_deg: 90, pstar: 0.06}
    - {tau: 300, alpha_deg: 90, pstar: 0.06}
initial: {imperfection: 0}
numerics: {N: 40, rtol: 1.0e-7, atol: 1.0e-9}
output:
  every: 0.5
  plots: [tip, tip_path]
