"""The studies (layer 2: imports core and masters; a study may use another study, never
systems, tuning or the command line above it).

* :mod:`~pneumatic_fmu.studies.reproduction` - every thesis case against what the thesis reports:
  the checks of the scenarios' ``[expect]`` tables, ``pneumatic-fmu run``, docs/reproduction.md
* :mod:`~pneumatic_fmu.studies.precision`    - scheme 3 against scheme 4 (docs/precision.md)
* :mod:`~pneumatic_fmu.studies.sensitivity`  - EXP12 with each undetermined plant default halved
  and doubled (docs/sensitivity.md)
* :mod:`~pneumatic_fmu.studies.step_scan`    - the largest safe communication step
* :mod:`~pneumatic_fmu.studies.sweep`        - many runs of a scenario on dask.distributed
  (``pneumatic-fmu sweep``)
* :mod:`~pneumatic_fmu.studies.maps`         - the stability and robustness maps (sweeps of EXP12)
* :mod:`~pneumatic_fmu.studies.calibration`  - the plant parameters the thesis never gives,
  against its statements (``pneumatic-fmu calibrate``)
* :mod:`~pneumatic_fmu.studies.docs`         - ``pneumatic-fmu docs``: every generated document
  from one command
"""
