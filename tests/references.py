"""Reference values from methods independent of hmdyn's Chebyshev collocation, each with the
test that recomputes it (so a constant here cannot drift from its source).

L/h = 20.5 (S = 5043), extensible, P* = 0.004 unless stated.
"""

#: alpha (deg) of the B3 fold at P* = 0.004, where the main job's beam leaves B3: the paper's
#: method (RK4 shooting, Newton on theta'(1) = d theta'(1)/ds = 0 in (s, alpha)) gives
#: 125.1831631 (tests/test_shooting.py::test_main_job_fold_angle_by_shooting)
FOLD_ALPHA = 125.18316

#: P* of the second fold at alpha = 170 deg (B4/B5 born), by the same shooting fold in (s, P)
#: from a seed found by the shooting scan alone: 0.0156429411349
#: (tests/test_shooting.py::test_folds_at_170_by_shooting_alone)
FOLD2_PSTAR_170 = 0.0156429411349
