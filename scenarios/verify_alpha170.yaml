# Stability verified by perturbation along every branch of the alpha = 170 deg diagram
# (L/h = 20.5, P* up to 0.02): each sampled equilibrium is perturbed (two lowest modes of the
# second variation and a smooth random shape), integrated at the fixed field, and its verdict and
# rate compared with the linearised dynamics and the second variation. The figure is the branch
# diagram with the verified points; the stability table of docs/validation.md comes from `hmdyn verify`.
schema: 1
analysis: verify
description: stability by perturbation, alpha = 170 deg, all branches
beam: {slenderness: 20.5}
field: {alpha_deg: 170, pstar: 0.02}
verify: {samples: 3, amplitude: 1.0e-4}
output:
  plots: [verified]
