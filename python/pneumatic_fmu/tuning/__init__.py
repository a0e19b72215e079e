"""``pneumatic-fmu tune`` (``scripts/tune``): the design method of the thesis's chapter 4 as a tool.

Given any plant FMU with the coupling interface of :mod:`~pneumatic_fmu.tuning.interface`, it runs the
open-loop tests of section 4.3.1 and the held-piston test of section 4.3.2 through fmpy,
fits K_sw, the actuation delay, A_p/m and tau_s, applies the root-locus and phase-plane
rules of sections 4.3.2-4.3.3 for schemes 2 and 3, verifies the proposed gains in
closed-loop co-simulation with the DualModeController FMU, refines them with scipy if the
step is not near critically damped, and writes the gains (TOML) and a report.

* :mod:`~pneumatic_fmu.tuning.interface`   - every name the tool assumes (the coupling, the controller)
* :mod:`~pneumatic_fmu.tuning.plant`       - the plant alone on fmpy's FMU2Slave
* :mod:`~pneumatic_fmu.tuning.experiments` - the open-loop and held-piston tests
* :mod:`~pneumatic_fmu.tuning.identify`    - the fits;  :mod:`~pneumatic_fmu.tuning.identifiability` - what the records determine
* :mod:`~pneumatic_fmu.tuning.design`      - root locus (python-control), phase plane, gain rules
* :mod:`~pneumatic_fmu.tuning.closed_loop` - the adapter to the project's co-simulation masters
* :mod:`~pneumatic_fmu.tuning.verify`      - targets and the bounded refinement
* :mod:`~pneumatic_fmu.tuning.tune`        - the pipeline;  :mod:`~pneumatic_fmu.tuning.report` - TOML, figures, index.md
* :mod:`~pneumatic_fmu.tuning.cli`         - the command line

Layer 2: it imports :mod:`pneumatic_fmu.core` and :mod:`pneumatic_fmu.masters`, nothing of the
studies or the systems.
"""
