"""``python -m rotoropt``: the same command line as the ``rotoropt`` script."""

import sys

from rotoropt.cli import main

sys.exit(main())
