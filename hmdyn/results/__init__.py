"""The results: HDF5 files, the set of files a run writes, figures and animations.

- :mod:`.io`: HDF5 trees written atomically and read back, with provenance (the only module
  that imports h5py);
- :mod:`.outputs`: the files of one run written as one set (:class:`~.outputs.ResultSet`), the
  rules of output names and paths, and the one-line text of an operating system's error;
- :mod:`.style`: what every figure shares (colours, labels, the scene's title line, saving);
- :mod:`.plots`: the static analyses' figures and the work-precision figure,
  :mod:`.plots_dynamic` a dynamic run's, :mod:`.plots_sweep` a sweep's map: each drawn from a
  result file's tree (never from the model);
- :mod:`.tables`: a sweep's table and a dynamic run's histories as pandas DataFrames;
- :mod:`.animate`: the animated GIF of a dynamic run, from its result file.
- :mod:`.beamart`: what the figures and the GIF draw on a beam: the branches' colours and a
  programmed magnetization's direction along the deformed beam.

May import: :mod:`hmdyn.model` (the grid and the geometry to draw a beam), the shared leaves
:mod:`hmdyn.errors`, :mod:`hmdyn.interrupts`, :mod:`hmdyn.registry` and :mod:`hmdyn.version`.
Must not import: the statics, the time integration, the scenario or anything above them: the
results know nothing of solvers, and the figures are drawn from files alone.

This ``__init__`` imports nothing (h5py, matplotlib and pandas load only where a file, a
figure or a table is made).
"""
