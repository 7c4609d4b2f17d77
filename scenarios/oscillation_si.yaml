# A lab drive in lab units: a 20.5 mm strip of hard-magnetic elastomer (h = 1 mm, G = 300 kPa,
# remanence 0.1 T, 1100 kg/m^3: the paper's L/h = 20.5, time unit T0 = 0.0509 s) held by a
# 15 mT field at 120 deg (P* = 0.00398, on B2), the field angle oscillated by 0.5 deg at 18 Hz
# (0.93 of B2's first natural frequency there, 19.3 Hz), its envelope rising over 2 periods.
# The summary gives the tip's steady amplitude and phase at the drive frequency and whether the
# motion has become periodic; the result file holds every history in SI beside tau and P*, and
# the figures are drawn in s, mT and mm.
schema: 1
analysis: dynamics
description: a 0.5-deg, 18-Hz oscillation of a 15 mT field around B2, in SI units
beam:
  physical: {L: 0.0205, h: 0.001, G: 3.0e+5, Br: 0.1, rho: 1100}
field:
  program:                     # the mean field: 15 mT at 120 deg for 2 s
    - {t_s: 0, alpha_deg: 120, Ba_mT: 15}
    - {t_s: 2, alpha_deg: 120, Ba_mT: 15}
  oscillation: {alpha_deg: 0.5, frequency_hz: 18, ramp_periods: 2}
initial: {branch: B2}
model:
  inertia: full
  damping: {viscous: 0.3, kelvin_voigt: 0.01}
numerics: {integrator: cvode, accuracy: 1.0e-6}
output:
  every: 0.05                  # in tau: 22 outputs a drive period
  plots: [tip, field, tip_path]
  gif: {enabled: false}
