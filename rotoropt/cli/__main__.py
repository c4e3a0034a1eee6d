"""``python -m rotoropt.cli``: the same command line as the ``rotoropt`` script."""

import sys

from rotoropt.cli import main

sys.exit(main())
