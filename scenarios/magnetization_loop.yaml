# A programmed magnetization whose direction turns by a full 360 deg from the clamp to the tip.
# Each cross-section turns until its magnetization (at theta + phi in the deformed beam) points
# along the field: under a transverse field (alpha = 90 deg) the beam curls clockwise into a
# loop along the branch from rest, R, stable all the way (theta_L near -4 rad at P* = 0.06).
# F1a, born in a fold near P* = 0.0058, is the other stable shape. The dynamic run of the same
# beam is magnetization_loop_ramp.yaml.
schema: 1
analysis: branches
description: a magnetization turning by 360 deg curls the beam into a loop
beam:
  slenderness: 20.5
  magnetization:
    - {to: 1.0, magnitude: 1, angle_deg: [0, 360]}
field: {alpha_deg: 90, pstar: 0.06}
branches: [R, F1a]
output:
  plots: [theta_L, shapes]
