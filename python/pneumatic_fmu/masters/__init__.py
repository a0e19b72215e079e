"""The co-simulation masters (layer 1: imports only :mod:`pneumatic_fmu.core`).

* :mod:`~pneumatic_fmu.masters.base`     - the master interface (init / step / read / close),
  the one driver loop :func:`~pneumatic_fmu.masters.base.simulate` and the result builder
* :mod:`~pneumatic_fmu.masters.fmpy`     - that interface on fmpy's FMU2Slave (Jacobi or
  Gauss-Seidel, instances reset with fmi2Reset for the next run)
* :mod:`~pneumatic_fmu.masters.native`   - the fmpy master's instances and order, each whole run
  stepped by the compiled native-master library (the sweeps' default)
* :mod:`~pneumatic_fmu.masters.libcosim` - the same on libcosim's fixed-step algorithm (libcosimpy)
* :mod:`~pneumatic_fmu.masters.ecos`     - the same on ecos's fixed-step algorithm (ecospy)
* :mod:`~pneumatic_fmu.masters.openloop` - the plant alone with an open-loop valve schedule
* :mod:`~pneumatic_fmu.masters.registry` - ``MASTERS`` (name -> master), a closed loop on a named master
* :mod:`~pneumatic_fmu.masters.runner`   - one scenario (closed or open loop) on a named master,
  with its metrics
"""
