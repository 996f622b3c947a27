"""``python -m suspension.cli``."""

import sys

from . import main

sys.exit(main())
