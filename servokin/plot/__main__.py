"""``python -m servokin.plot``: the plot process (see :mod:`servokin.plot.runner`)."""

import sys

from .runner import main

sys.exit(main())
