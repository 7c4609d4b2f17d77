# The flagship: the snap from the third branch (B3) to the second (B2) emerging from the dynamics.
# L/h = 20.5, P* = 0.004 (between the first and second bifurcation at 180 deg). The beam sits on
# B3 at alpha = 180 deg (buckled downward), the field is rotated slowly to 110 deg and held. B3
# ends at its fold (about 125 deg at this P*, the Fig. 8 locus); the beam snaps to B2 on its own,
# rings down and settles. The summary prints the snap angle next to the static fold angle.
schema: 1
analysis: dynamics
description: B3 -> B2 snap under a slow field rotation 180 -> 110 deg at P* = 0.004
beam: {slenderness: 20.5, extensible: true}
field:
  program:
    - {tau: 0, alpha_deg: 180, pstar: 0.004}
    - {tau: 50, alpha_deg: 180, pstar: 0.004}
    - {tau: 550, alpha_deg: 110, pstar: 0.004}
    - {tau: 750, alpha_deg: 110, pstar: 0.004}
initial: {branch: B3, alpha_deg: 180, pstar: 0.004}
model:
  inertia: full
  damping: {viscous: 0.3, kelvin_voigt: 0.01}   # first-mode damping ratio 0.15 on B3
numerics: {integrator: cvode, accuracy: 1.0e-6}   # N and tolerances from the study (hmdyn bench)
output:
  every: 0.1                   # fine enough to draw the snap (the GIF) frame by frame
  plots: [tip, branches, energy, field]
