"""``python -m rotoropt``: the same command line as the ``rotoropt`` script."""

import sys

from .cli import main

sys.exit(main())
