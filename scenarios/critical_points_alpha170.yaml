# The first four critical points at alpha = 170 deg (L/h = 20.5): the folds of the families
# born in the pitchforks of Eq. 26 at 180 deg, followed along their fold loci to 170 deg. The
# first two are the folds of the paper's Fig. 6 (P* = 0.00205, where B2 and B3 are born, and
# 0.01564, B4 and B5); `hmdyn folds --alpha 170 --slenderness 20.5 --count 4` prints the same.
schema: 1
analysis: critical_points
description: first four critical points, alpha = 170 deg
beam: {slenderness: 20.5}
field: {alpha_deg: 170}
critical_points: {count: 4}
