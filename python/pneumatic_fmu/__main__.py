"""``python -m pneumatic_fmu``: the ``pneumatic-fmu`` command."""

import sys

from pneumatic_fmu.cli import main

sys.exit(main())
