"""``python -m frontier_gym.cli``: the ``frontier-gym`` command."""

import sys

from frontier_gym.cli import main

sys.exit(main())
