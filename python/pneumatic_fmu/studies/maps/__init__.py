"""Sweeps of EXP12 as documents (``pneumatic-fmu docs stability-map robustness-map``).

* :mod:`~pneumatic_fmu.studies.maps.stability`  - schemes 2 and 3 over (tau_c, K_p) beside the
  thesis's root-locus predictions (docs/stability-map.md)
* :mod:`~pneumatic_fmu.studies.maps.robustness` - Monte Carlo of the thesis gains over load,
  friction, supply pressure and valve delay (docs/robustness-map.md)
"""
