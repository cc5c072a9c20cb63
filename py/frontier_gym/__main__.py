"""``python -m frontier_gym``: the ``frontier-gym`` command line."""

import sys

from frontier_gym.cli import main

sys.exit(main())
