"""Grids and Monte Carlo samples of a scenario on dask.distributed.

* :mod:`~pneumatic_fmu.studies.sweep.engine` - a list of parameter sets in, one row per run out
  (:func:`~pneumatic_fmu.studies.sweep.engine.run_points`, the one to call from other studies)
* :mod:`~pneumatic_fmu.studies.sweep.points` - grids and samples as lists of parameter sets
* :mod:`~pneumatic_fmu.studies.sweep.table`  - the rows as CSV and Parquet, and back
* :mod:`~pneumatic_fmu.studies.sweep.plot`   - heat maps, curves and histograms of the rows
* :mod:`~pneumatic_fmu.studies.sweep.cli`    - ``pneumatic-fmu sweep`` (``scripts/sweep``)
"""
