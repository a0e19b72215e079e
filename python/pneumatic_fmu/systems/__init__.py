"""The plant and the controller as one system (layer 2: imports core and masters).

* :mod:`~pneumatic_fmu.systems.ssp`       - the loop as an SSP 1.0 package; its runs in the SSP
  loaders of fmpy, libcosim and ecos
* :mod:`~pneumatic_fmu.systems.container` - the loop as one FMU (fmpy's container FMU)
* :mod:`~pneumatic_fmu.systems.cli`       - ``pneumatic-fmu build-system`` (``scripts/build-system.py``)
"""
