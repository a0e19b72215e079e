#!/usr/bin/env python3
"""``pneumatic-fmu build-system`` for scripts/build-fmus.sh, which runs it with .venv's Python
(where python/pneumatic_fmu is installed editable): the FMUs of dist/ as an SSP package and
as one container FMU (:mod:`pneumatic_fmu.systems.cli`)."""

import sys

from pneumatic_fmu.systems.cli import main

sys.exit(main(prog="scripts/build-system.py"))
