"""Co-simulation master, scenarios, metrics and reports for the thesis reproduction.

The two FMUs (PneumaticActuator, DualModeController) are built from the Rust crates of
this repository into ``dist/``; this package only drives them:

* :mod:`cosim.scenarios`      - the thesis experiments/simulations as TOML data
* :mod:`cosim.fmu_model`      - model-description lookup (names -> value references, types)
                                and the one per-type dispatch of FMU calls
* :mod:`cosim.coupling`       - what is connected to what, the coupling order, the step
* :mod:`cosim.master`         - the master protocol (init / step / read), the driver loop and
                                the result builder
* :mod:`cosim.master_fmpy`    - that protocol on fmpy's FMU2Slave (Jacobi or Gauss-Seidel,
                                instances reset with fmi2Reset for the next run)
* :mod:`cosim.master_libcosim`- the same on libcosimpy's fixed-step algorithm
* :mod:`cosim.master_ecos`    - the same on ecospy's fixed-step algorithm
* :mod:`cosim.ssp`            - the loop as an SSP 1.0 package; its runs in the SSP loaders of
                                fmpy, libcosim and ecos
* :mod:`cosim.container`      - the loop as one FMU (fmpy's container FMU)
* :mod:`cosim.openloop`       - the plant alone with an open-loop valve schedule
* :mod:`cosim.metrics`        - settle time, overshoot, final error, limit-cycle classification
* :mod:`cosim.plot`, :mod:`cosim.report` - PNGs and docs/reproduction.md
* :mod:`cosim.sweep`          - many runs of a scenario on dask.distributed (a list of parameter
                                sets in, one row per run out); :mod:`cosim.sweep_cli` is
                                ``scripts/sweep``, :mod:`cosim.sweep_plot` its plots
* :mod:`cosim.stability_map`, :mod:`cosim.robustness_map` - docs/stability-map.md and
                                docs/robustness-map.md (``scripts/maps``)
"""

__all__ = ["__version__"]
__version__ = "0.1.0"
