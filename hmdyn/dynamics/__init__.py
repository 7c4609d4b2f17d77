"""The time integration of Eq. 16b: the beam's motion under a field program, with SUNDIALS.

- :mod:`.field`: the field program (alpha and P* against tau) the integrators evaluate;
- :mod:`.solver_options`: the integrators' settings, the run's result
  (:class:`~.solver_options.DynamicResult`) and the failure that says where and what to try;
- :mod:`.integrate`: CVODE and IDA (scikit-sundae) from breakpoint to breakpoint, with
  progress, the ring-down schedule and holds at rest;
- :mod:`.step_policy`, :mod:`.step_budget`: the BDF order cap and the tolerances' schedule,
  the step and time budgets;
- :mod:`.dense`: the step-local Hermite interpolants between the solver's own steps;
- :mod:`.rest`: when a hold may end at rest on a stable equilibrium;
- :mod:`.events`: the snaps and settling, located on the solver's steps and interpolant;
- :mod:`.simulation`: what a run found (:class:`~.simulation.Simulation`): its events
  identified against the static branches, the dense windows through each snap, the error
  estimate;
- :mod:`.accuracy`: the presets behind ``numerics.accuracy`` (from the work-precision study);
- :mod:`.perturbation`: stability verified by perturbation: an equilibrium perturbed and
  integrated.

May import: :mod:`hmdyn.model`, :mod:`hmdyn.statics` (the events are identified against the
static branches), :mod:`hmdyn.errors` and :mod:`hmdyn.interrupts`. Must not import the
scenario, the results, the analyses or anything above them: the integrators take a
:class:`~hmdyn.model.beam_model.BeamModel`, a field program and options.

This ``__init__`` imports nothing (SUNDIALS loads only where a run integrates).
"""
