"""The co-simulation core: what every master, study and tool builds on (layer 0: imports no
other part of the package).

* :mod:`~pneumatic_fmu.core.paths`     - where the FMUs, scenarios and outputs are; the FMU build step
* :mod:`~pneumatic_fmu.core.scenarios` - the thesis experiments and simulations (``scenarios/*.toml``)
* :mod:`~pneumatic_fmu.core.fmu_model` - model-description lookup (names -> value references, types)
  and the one per-type dispatch of FMU calls
* :mod:`~pneumatic_fmu.core.coupling`  - what is connected to what, the coupling order, the step,
  the ``--param`` routing to the plant or the controller
* :mod:`~pneumatic_fmu.core.results`   - the recorded time series of a run
* :mod:`~pneumatic_fmu.core.metrics`   - settle time, overshoot, final error, limit-cycle classification
* :mod:`~pneumatic_fmu.core.plot`      - the plot of one run
"""
