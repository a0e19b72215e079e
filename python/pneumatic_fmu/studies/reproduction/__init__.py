"""The thesis's cases co-simulated and checked against what the thesis reports.

* :mod:`~pneumatic_fmu.studies.reproduction.checks` - a scenario's ``[expect]`` table judged on a run
* :mod:`~pneumatic_fmu.studies.reproduction.report` - docs/reproduction.md and its plots
* :mod:`~pneumatic_fmu.studies.reproduction.cli`    - ``pneumatic-fmu run`` (``scripts/run``)
"""
