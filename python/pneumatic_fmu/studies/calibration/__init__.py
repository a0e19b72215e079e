"""The plant parameters the thesis never gives, calibrated against its statements.

* :mod:`~pneumatic_fmu.studies.calibration.study`  - parameters, statements, objective, the Sobol
  search, the Nelder-Mead refinement and the verification
* :mod:`~pneumatic_fmu.studies.calibration.report` - docs/calibration.md from the recorded data
* :mod:`~pneumatic_fmu.studies.calibration.cli`    - ``pneumatic-fmu calibrate`` (``scripts/calibrate``)
"""
