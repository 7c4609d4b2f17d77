"""The model: the beam's physics in the paper's dimensionless form, and its Chebyshev
discretisation.

- :mod:`.physics`: the constitutive terms of Eqs. 15-18 (the magnetic torque, the extensibility
  correction, the energy density), the beam's parameters (:class:`~.physics.Beam`) and the
  default damping;
- :mod:`.magnetization`: a programmed magnetization (segments of magnitude and direction along
  the beam) and its coefficients at the nodes;
- :mod:`.labels`: the branch labels (the paper's B1..B9, and by birth for a programmed beam)
  and their order;
- :mod:`.scaling`: a physical beam (lengths, moduli, remanence, density) and its
  dimensionless numbers;
- :mod:`.cheb`: the Chebyshev grid on the beam (nodes, differentiation, Clenshaw-Curtis
  weights, interpolation), one grid or one per segment of a programmed magnetization;
- :mod:`.collocation`: the discrete Eq. 18b and its Jacobian, as a system for Newton and the
  continuation;
- :mod:`.newton`: Newton's method on such a system and the stability count of its Jacobian;
- :mod:`.geometry`: the centerline and the tip displacement from theta (Eq. 17);
- :mod:`.kernels`: the compiled (numba) right-hand side, residual and kinetic energy of the
  semi-discrete Eq. 16b;
- :mod:`.beam_model`: :class:`~.beam_model.BeamModel`, the semi-discrete Eq. 16b (mass
  operator, damping, right-hand side, residual, analytic Jacobians) that the integrators solve.

May import: numpy, scipy, numba and :mod:`hmdyn.errors` only. Must not import anything else
of hmdyn: the model knows nothing of scenarios, solvers, files or figures.

This ``__init__`` imports nothing, so that reading a scenario (which needs the physics) does not
compile the kernels.
"""
