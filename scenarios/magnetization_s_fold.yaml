# A programmed magnetization: the clamp half of the beam is magnetized along its axis, the tip
# half against it (m = -1). Under a transverse field (alpha = 90 deg) each half turns its own
# way, the first toward the field and the second away from it, so the beam folds into an S
# (two arcs of opposite curvature) along the branch from rest, R. Its shapes are drawn with the
# magnetization's direction along them. Two more branches, F1a (stable) and F1b, are born
# together in a fold near P* = 0.0051; the further ones (F2.., F3.., F4..) are traced too but
# only the first three are kept and drawn. Labels by birth: docs/physics.md.
schema: 1
analysis: branches
description: opposite halves fold into an S under a transverse field
beam:
  slenderness: 20.5
  magnetization:
    - {to: 0.5, magnitude: 1, angle_deg: 0}
    - {to: 1.0, magnitude: -1, angle_deg: 0}
field: {alpha_deg: 90, pstar: 0.04}
branches: [R, F1a, F1b]
output:
  plots: [theta_L, shapes]
